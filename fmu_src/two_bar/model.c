/* TwoBarTether: two rigid bars OT, TB articulated at T with an end mass at B, on a circular
 * inclined orbit in a non-tilted dipole field (Pelaez et al.). The equations of motion
 * M(q) q'' = f(q, q') + Q_ed + Q_damp are derived in derive.py and generated into
 * two_bar_generated.h; see README.md for the model and its conventions. */
#include "model_api.h"
#include "linalg.h"
#include "two_bar_generated.h"

/* |cos(phi_k)| below this: the theta_k coordinate is singular (the bar along +-y). */
static const double COS_PHI_MIN = 1e-6;
/* pivot threshold of the mass-matrix LU, relative to its largest entry */
static const double MASS_PIVOT_TINY = 1e-14;

typedef struct TwoBarPoint {
    real_t q[4], qd[4];
    real_t S_i, C_i, S_nu, C_nu;
    real_t eps1, eps2;          /* after the current modulation */
} TwoBarPoint;

/* The states' domain: the coordinates are regular (what the Taylor coefficients check
 * too, without the rest of a point's evaluation). */
static int two_bar_domain(const real_t *v, ModelDiag *diag)
{
    static const char *const names[2] = {"phi1", "phi2"};
    const real_t phi[2] = {v[VR_phi1], v[VR_phi2]};
    for (int k = 0; k < 2; k++) {
        const double c = RE(cos(phi[k]));
        if (c < COS_PHI_MIN && c > -COS_PHI_MIN)
            return model_fail(diag, MODEL_DISCARD, "%s = %.17g reached the coordinate "
                              "singularity cos(%s) = 0 (bar along the orbit normal)",
                              names[k], RE(phi[k]), names[k]);
    }
    return MODEL_OK;
}

static int two_bar_point(double time, const real_t *v, TwoBarPoint *p, ModelDiag *diag)
{
    p->q[0] = v[VR_theta1];
    p->q[1] = v[VR_phi1];
    p->q[2] = v[VR_theta2];
    p->q[3] = v[VR_phi2];
    p->qd[0] = v[VR_theta1_rate];
    p->qd[1] = v[VR_phi1_rate];
    p->qd[2] = v[VR_theta2_rate];
    p->qd[3] = v[VR_phi2_rate];
    const int st = two_bar_domain(v, diag);
    if (st != MODEL_OK) return st;
    p->S_i = sin(v[VR_inclination]);
    p->C_i = cos(v[VR_inclination]);
    p->S_nu = sin((real_t)time);
    p->C_nu = cos((real_t)time);
    /* current modulated at twice the orbital frequency (paper: plasma density) */
    const real_t modulation = v[VR_current_modulation] == 0.0 ? 1.0 : 1.0
        + v[VR_current_modulation] * cos(2.0 * (time - v[VR_current_modulation_peak]));
    p->eps1 = v[VR_eps1] * modulation;
    p->eps2 = v[VR_eps2] * modulation;
    return MODEL_OK;
}

static void two_bar_forces(const TwoBarPoint *p, const real_t *v, real_t M[16], real_t f[4],
                           real_t Q_ed[4], real_t Q_damp[4])
{
    two_bar_equations(p->q, p->qd, v[VR_Lambda], v[VR_delta1], v[VR_delta2], v[VR_fe2],
                      v[VR_hinge_damping], p->S_i, p->C_i, p->S_nu, p->C_nu, p->eps1,
                      p->eps2, M, f, Q_ed, Q_damp);
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    TwoBarPoint p;
    const int st = two_bar_point(time, v, &p, diag);
    if (st != MODEL_OK) return st;
    real_t M[16], f[4], Q_ed[4], Q_damp[4], acc[4];
    two_bar_forces(&p, v, M, f, Q_ed, Q_damp);
    for (int k = 0; k < 4; k++) acc[k] = f[k] + Q_ed[k] + Q_damp[k];
    if (lu_solve_s(4, M, acc, MASS_PIVOT_TINY) != 0)
        return model_fail(diag, MODEL_DISCARD, "mass matrix singular at theta1 = %g, "
                          "phi1 = %g, theta2 = %g, phi2 = %g", RE(p.q[0]), RE(p.q[1]),
                          RE(p.q[2]), RE(p.q[3]));
    v[VR_der_theta1] = p.qd[0];
    v[VR_der_phi1] = p.qd[1];
    v[VR_der_theta2] = p.qd[2];
    v[VR_der_phi2] = p.qd[3];
    v[VR_der_theta1_rate] = acc[0];
    v[VR_der_phi1_rate] = acc[1];
    v[VR_der_theta2_rate] = acc[2];
    v[VR_der_phi2_rate] = acc[3];
    return MODEL_OK;
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    TwoBarPoint p;
    const int st = two_bar_point(time, v, &p, diag);
    if (st != MODEL_OK) return st;
    real_t M[16], f[4], Q_ed[4], Q_damp[4];
    two_bar_forces(&p, v, M, f, Q_ed, Q_damp);
    real_t jacobi, dissipation;
    two_bar_energy(p.q, p.qd, v[VR_Lambda], v[VR_delta1], v[VR_delta2], v[VR_hinge_damping],
                   &jacobi, &dissipation);
    v[VR_jacobi] = jacobi;
    v[VR_power_dissipated] = dissipation;
    v[VR_power_electrodynamic] = Q_ed[0] * p.qd[0] + Q_ed[1] * p.qd[1] + Q_ed[2] * p.qd[2]
                                 + Q_ed[3] * p.qd[3];
    v[VR_Q_theta1] = Q_ed[0];
    v[VR_Q_phi1] = Q_ed[1];
    v[VR_Q_theta2] = Q_ed[2];
    v[VR_Q_phi2] = Q_ed[3];
    v[VR_eps1_effective] = p.eps1;
    v[VR_eps2_effective] = p.eps2;

    /* bar directions u = (c phi c theta, -s phi, c phi s theta) */
    real_t u[2][3];
    for (int k = 0; k < 2; k++) {
        const real_t th = p.q[2 * k], ph = p.q[2 * k + 1];
        u[k][0] = cos(ph) * cos(th);
        u[k][1] = -sin(ph);
        u[k][2] = cos(ph) * sin(th);
    }
    const real_t Lambda = v[VR_Lambda];
    real_t T[3], B[3];
    for (int j = 0; j < 3; j++) {
        T[j] = Lambda * u[0][j];
        B[j] = T[j] + (1.0 - Lambda) * u[1][j];
    }
    v[VR_T_x] = T[0];
    v[VR_T_y] = T[1];
    v[VR_T_z] = T[2];
    v[VR_B_x] = B[0];
    v[VR_B_y] = B[1];
    v[VR_B_z] = B[2];
    /* |OB| >= |Lambda - (1 - Lambda)| > 0 unless Lambda = 1/2 and the tether folds back */
    const real_t OB = sqrt(B[0] * B[0] + B[1] * B[1] + B[2] * B[2]);
    if (RE(OB) < 1e-12)
        return model_fail(diag, MODEL_DISCARD, "the tether is folded back onto O (|OB| = %g):"
                          " theta_tip, phi_tip undefined", RE(OB));
    v[VR_theta_tip] = atan2_s(B[2], B[0]);
    v[VR_phi_tip] = asin_s(-B[1] / OB);
    const real_t cx = u[0][1] * u[1][2] - u[0][2] * u[1][1];
    const real_t cy = u[0][2] * u[1][0] - u[0][0] * u[1][2];
    const real_t cz = u[0][0] * u[1][1] - u[0][1] * u[1][0];
    const real_t dot = u[0][0] * u[1][0] + u[0][1] * u[1][1] + u[0][2] * u[1][2];
    v[VR_bend_angle] = atan2_s(sqrt(cx * cx + cy * cy + cz * cz), dot);
    return MODEL_OK;
}

#if MODEL_REAL_ONLY
int model_initialize(double time, double *v, ModelDiag *diag)
{
    (void)time;
    /* the mass matrix at the vertical has determinant proportional to
     * (12 delta1 + 12 delta2 + 4 delta1 delta2 + 3 delta2^2)^2 (derive.py) */
    if (!(v[VR_delta1] + v[VR_delta2] > 0.0))
        return model_fail(diag, MODEL_ERROR, "delta1 = %g and delta2 = %g: a massless tether "
                          "(delta1 + delta2 = 0) has a singular mass matrix; need "
                          "delta1 + delta2 > 0", v[VR_delta1], v[VR_delta2]);
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)v; (void)z; (void)diag;
    return MODEL_OK;
}

/* Taylor coefficients for cs_integrator = taylor (generated by derive.py), after the same
 * domain check as derivatives() (the check alone: the recurrences compute their own sines
 * and cosines). */
#include "two_bar_taylor.h"

const int model_taylor_nodes = TWO_BAR_TAYLOR_NODES;

int model_taylor(double time, const double *v, int order, double *jet, double *work,
                 ModelDiag *diag)
{
    const int st = two_bar_domain(v, diag);
    if (st != MODEL_OK) return st;
    return two_bar_taylor(time, v, order, jet, work);
}
#endif
