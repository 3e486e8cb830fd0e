/* OneBarTether: rigid dumbbell electrodynamic tether (Pelaez et al. 2000) on a circular
 * inclined orbit in a non-tilted dipole field. Equations derived in derive.py and generated
 * into one_bar_generated.h; see README.md. */
#include "model_api.h"
#include "linalg.h"
#include "one_bar_generated.h"

/* |cos(phi)| below this: the theta coordinate is singular (tether along the orbit normal) */
static const double COS_PHI_MIN = 1e-6;

typedef struct OneBarPoint {
    real_t q[2], qd[2];
    real_t S_i, C_i, S_nu, C_nu, eps;
} OneBarPoint;

/* The states' domain: the coordinates are regular (what the Taylor coefficients check
 * too, without the rest of a point's evaluation). */
static int one_bar_domain(const real_t *v, ModelDiag *diag)
{
    const double c = RE(cos(v[VR_phi]));
    if (c < COS_PHI_MIN && c > -COS_PHI_MIN)
        return model_fail(diag, MODEL_DISCARD, "phi = %.17g reached the coordinate "
                          "singularity cos(phi) = 0 (tether along the orbit normal)",
                          RE(v[VR_phi]));
    return MODEL_OK;
}

static int one_bar_point(double time, const real_t *v, OneBarPoint *p, ModelDiag *diag)
{
    p->q[0] = v[VR_theta];
    p->q[1] = v[VR_phi];
    p->qd[0] = v[VR_theta_rate];
    p->qd[1] = v[VR_phi_rate];
    const int st = one_bar_domain(v, diag);
    if (st != MODEL_OK) return st;
    p->S_i = sin(v[VR_inclination]);
    p->C_i = cos(v[VR_inclination]);
    p->S_nu = sin((real_t)time);
    p->C_nu = cos((real_t)time);
    p->eps = v[VR_eps] * (1.0 + v[VR_current_modulation]
                          * cos(2.0 * (time - v[VR_current_modulation_peak])));
    return MODEL_OK;
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    OneBarPoint p;
    const int st = one_bar_point(time, v, &p, diag);
    if (st != MODEL_OK) return st;
    real_t M[4], f[2], Q[2], acc[2];
    one_bar_equations(p.q, p.qd, p.S_i, p.C_i, p.S_nu, p.C_nu, p.eps, M, f, Q);
    acc[0] = f[0] + Q[0];
    acc[1] = f[1] + Q[1];
    if (lu_solve_s(2, M, acc, 1e-14) != 0)
        return model_fail(diag, MODEL_DISCARD, "mass matrix singular at theta = %g, phi = %g",
                          RE(p.q[0]), RE(p.q[1]));
    v[VR_der_theta] = p.qd[0];
    v[VR_der_phi] = p.qd[1];
    v[VR_der_theta_rate] = acc[0];
    v[VR_der_phi_rate] = acc[1];
    return MODEL_OK;
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    OneBarPoint p;
    const int st = one_bar_point(time, v, &p, diag);
    if (st != MODEL_OK) return st;
    real_t M[4], f[2], Q[2];
    one_bar_equations(p.q, p.qd, p.S_i, p.C_i, p.S_nu, p.C_nu, p.eps, M, f, Q);
    v[VR_jacobi] = one_bar_jacobi(p.q, p.qd);
    v[VR_power_electrodynamic] = Q[0] * p.qd[0] + Q[1] * p.qd[1];
    v[VR_Q_theta] = Q[0];
    v[VR_Q_phi] = Q[1];
    v[VR_eps_effective] = p.eps;
    /* tip B = L u, u = (c phi c theta, -s phi, c phi s theta) */
    v[VR_B_x] = cos(p.q[1]) * cos(p.q[0]);
    v[VR_B_y] = -sin(p.q[1]);
    v[VR_B_z] = cos(p.q[1]) * sin(p.q[0]);
    return MODEL_OK;
}

#if MODEL_REAL_ONLY
int model_initialize(double time, double *v, ModelDiag *diag)
{
    (void)time; (void)v; (void)diag;
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)v; (void)z; (void)diag;
    return MODEL_OK;
}

/* Taylor coefficients for cs_integrator = taylor (generated from derive.py's equations),
 * after the same domain check as derivatives() (the check alone: the point's sines and
 * cosines were a sixth of a step's time, and the recurrences compute their own). */
#include "one_bar_taylor.h"

const int model_taylor_nodes = ONE_BAR_TAYLOR_NODES;

int model_taylor(double time, const double *v, int order, double *jet, double *work,
                 ModelDiag *diag)
{
    const int st = one_bar_domain(v, diag);
    if (st != MODEL_OK) return st;
    return one_bar_taylor(time, v, order, jet, work);
}
#endif
