/* SpinningTether: full attitude dynamics of a spinning electrodynamic tether (README.md).
 *
 * States: iB (tether direction), h = H/(I_c omega_O) (angular momentum), nu (true anomaly),
 * kref (reference normal that only picks the sign of Omega). FMU time is tau = omega_O t.
 *     d iB/dtau = h x iB,   dh/dtau = M_g + M_e,   dnu/dtau = (1 + e cos nu)^2/(1 - e^2)^1.5
 * Torques use n = iB/|iB|: the direction n then evolves exactly as dn/dtau = h x n whatever
 * the numerical drift of |iB|, and M . n = 0 keeps h . n = 0 in the exact flow. Terms along
 * iB pull the numerical drift back to |iB| = 1, h . n = 0 (CONSTRAINT_RATE). */
#include "model_api.h"
#include "spinning_common.h"

/* kref relaxes towards +-h/|h| at rate KREF_RATE |h| (see README.md, "Sign of Omega") */
#define KREF_RATE 3.0
/* rate at which the constraints |iB| = 1 and h . iB = 0 (first integrals of the exact
 * flow) attract their numerical drift; the added terms are along iB, so they change
 * neither the direction iB/|iB| nor h_perp (README.md, "Constraints") */
#define CONSTRAINT_RATE 1.0

typedef struct Torques {
    real_t n[3];      /* iB/|iB| */
    real_t u[3];      /* i_O = u_r, zenith */
    real_t kO[3];     /* orbit normal */
    real_t ar;        /* a/r */
    real_t K;         /* 3 (a/r)^3 */
    real_t Mg[3], Me[3];
} Torques;

static void torques(double tau, const real_t *v, Torques *t)
{
    const real_t iB[3] = {v[VR_iB_x], v[VR_iB_y], v[VR_iB_z]};
    const real_t inv = 1.0 / sqrt(dot3(iB, iB));
    for (int k = 0; k < 3; k++) t->n[k] = iB[k] * inv;

    orbit_frame(v[VR_nu], v[VR_inclination], v[VR_eccentricity], t->u, t->kO, &t->ar);
    const real_t ar3 = t->ar * t->ar * t->ar;
    t->K = 3.0 * ar3;

    /* gravity gradient: K (n.u)(n x u) */
    real_t nxu[3];
    cross3(t->n, t->u, nxu);
    const real_t nu_ = dot3(t->n, t->u);
    for (int k = 0; k < 3; k++) t->Mg[k] = t->K * nu_ * nxu[k];

    /* electrodynamic: epsilon (a/r)^3 ((n.b) n - b), b = u_m - 3 (u_m.u) u */
    real_t um[3], b[3];
    dipole_axis(tau * v[VR_earth_rotation_ratio] + v[VR_dipole_ra0], v[VR_dipole_tilt], um);
    dipole_field(um, t->u, b);
    const real_t eps = v[VR_eps_per_ampere] * v[VR_current];
    const real_t nb = dot3(t->n, b);
    for (int k = 0; k < 3; k++) t->Me[k] = eps * ar3 * (nb * t->n[k] - b[k]);
}

static int check_state(const real_t *v, ModelDiag *diag)
{
    const real_t iB[3] = {v[VR_iB_x], v[VR_iB_y], v[VR_iB_z]};
    const double n2 = RE(dot3(iB, iB));
    /* |iB| = 1 is a first integral; a state far from it was set from outside */
    if (!(n2 > 0.25 && n2 < 4.0))
        return model_fail(diag, MODEL_ERROR, "|iB| = %g: the tether direction iB_x, iB_y, "
                          "iB_z must be a unit vector", sqrt(n2));
    return MODEL_OK;
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    const int status = check_state(v, diag);
    if (status != MODEL_OK) return status;
    Torques t;
    torques(time, v, &t);

    const real_t iB[3] = {v[VR_iB_x], v[VR_iB_y], v[VR_iB_z]};
    const real_t h[3] = {v[VR_h_x], v[VR_h_y], v[VR_h_z]};
    real_t diB[3];
    cross3(h, iB, diB);
    const real_t radial = CONSTRAINT_RATE * (1.0 - dot3(iB, iB));   /* |iB| -> 1 */
    const real_t axial = CONSTRAINT_RATE * dot3(h, t.n);            /* h . n -> 0 */
    v[VR_der_iB_x] = diB[0] + radial * iB[0];
    v[VR_der_iB_y] = diB[1] + radial * iB[1];
    v[VR_der_iB_z] = diB[2] + radial * iB[2];
    v[VR_der_h_x] = t.Mg[0] + t.Me[0] - axial * t.n[0];
    v[VR_der_h_y] = t.Mg[1] + t.Me[1] - axial * t.n[1];
    v[VR_der_h_z] = t.Mg[2] + t.Me[2] - axial * t.n[2];
    /* dnu/dtau = (1 + e cos nu)^2/(1 - e^2)^1.5 = (a/r)^2 sqrt(1 - e^2) */
    const real_t e = v[VR_eccentricity];
    v[VR_der_nu] = t.ar * t.ar * sqrt(1.0 - e * e);

    /* kref' = rate (s h - |h| kref), s = sign(kref . h): kref -> s h/|h|, frozen when h = 0 */
    const real_t q[3] = {v[VR_kref_x], v[VR_kref_y], v[VR_kref_z]};
    const double s = RE(dot3(q, h)) >= 0.0 ? 1.0 : -1.0;
    const real_t hn = sqrt(dot3(h, h));
    v[VR_der_kref_x] = KREF_RATE * (s * h[0] - hn * q[0]);
    v[VR_der_kref_y] = KREF_RATE * (s * h[1] - hn * q[1]);
    v[VR_der_kref_z] = KREF_RATE * (s * h[2] - hn * q[2]);
    return MODEL_OK;
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    const int status = check_state(v, diag);
    if (status != MODEL_OK) return status;
    Torques t;
    torques(time, v, &t);
    const real_t h[3] = {v[VR_h_x], v[VR_h_y], v[VR_h_z]};
    const real_t q[3] = {v[VR_kref_x], v[VR_kref_y], v[VR_kref_z]};

    /* spin-plane normal: kB = s h_perp/|h_perp|, s from kref; at h_perp = 0 (no spin) the
     * normal is undefined: use kref projected on the plane normal to iB */
    const real_t ha = dot3(h, t.n);
    real_t hp[3], kB[3], Omega;
    for (int k = 0; k < 3; k++) hp[k] = h[k] - ha * t.n[k];
    const real_t hp2 = dot3(hp, hp);
    if (RE(hp2) > 1e-24) {
        const double s = RE(dot3(q, hp)) >= 0.0 ? 1.0 : -1.0;
        const real_t hpn = sqrt(hp2);
        for (int k = 0; k < 3; k++) kB[k] = s * hp[k] / hpn;
        Omega = s * hpn;
    } else {
        real_t qp[3];
        const real_t qa = dot3(q, t.n);
        for (int k = 0; k < 3; k++) qp[k] = q[k] - qa * t.n[k];
        if (!(RE(dot3(qp, qp)) > 1e-24))   /* kref along the tether: any normal will do */
            perpendicular_unit(t.n, qp);
        const real_t qpn = sqrt(dot3(qp, qp));
        for (int k = 0; k < 3; k++) kB[k] = qp[k] / qpn;
        Omega = dot3(hp, kB);
    }

    real_t theta, beta, e1[3], e2[3];
    euler_of_normal(kB, &theta, &beta, e1, e2);
    v[VR_theta] = theta;
    v[VR_beta] = beta;
    v[VR_phi] = wrap_2pi_s(atan2_s(dot3(t.n, e2), dot3(t.n, e1)));
    v[VR_spin_rate] = Omega;
    v[VR_kB_x] = kB[0];
    v[VR_kB_y] = kB[1];
    v[VR_kB_z] = kB[2];
    real_t jO[3];
    cross3(t.kO, t.u, jO);
    v[VR_kB_O_x] = dot3(kB, t.u);
    v[VR_kB_O_y] = dot3(kB, jO);
    v[VR_kB_O_z] = dot3(kB, t.kO);
    v[VR_true_anomaly] = wrap_2pi_s(v[VR_nu]);
    v[VR_torque_gg_x] = t.Mg[0];
    v[VR_torque_gg_y] = t.Mg[1];
    v[VR_torque_gg_z] = t.Mg[2];
    v[VR_torque_ed_x] = t.Me[0];
    v[VR_torque_ed_y] = t.Me[1];
    v[VR_torque_ed_z] = t.Me[2];
    const real_t nu_ = dot3(t.n, t.u);
    v[VR_jacobi] = 0.5 * dot3(h, h) - dot3(t.kO, h) - 1.5 * nu_ * nu_;
    v[VR_fast_spin_ratio] = Omega * Omega / t.K;

    const real_t iB[3] = {v[VR_iB_x], v[VR_iB_y], v[VR_iB_z]};
    v[VR_iB_norm_error] = sqrt(dot3(iB, iB)) - 1.0;
    v[VR_h_axial] = ha;
    return MODEL_OK;
}

#if MODEL_REAL_ONLY
int model_initialize(double time, double *v, ModelDiag *diag)
{
    SystemConstants c = {0.0, 0.0, 0.0, 0.0, 0.0};
    const int status = system_constants(v[VR_mass_S], v[VR_mass_B], v[VR_mass_tether],
                                        v[VR_length], v[VR_semi_major_axis],
                                        v[VR_dipole_moment], v[VR_current_gradient],
                                        v[VR_earth_rotation_rate], &c, diag);
    if (status != MODEL_OK) return status;
    v[VR_eps_per_ampere] = c.eps_per_ampere;
    v[VR_inertia_c] = c.inertia_c;
    v[VR_mean_motion] = c.mean_motion;
    v[VR_torque_scale] = c.torque_scale;
    v[VR_earth_rotation_ratio] = c.earth_rotation_ratio;

    /* attitude from the 3-1-3 angles: iB = R e_x, kB = R e_z, R = Rz(theta) Rx(beta) Rz(phi) */
    const double th = v[VR_theta0], be = v[VR_beta0], ph = v[VR_phi0];
    const double ct = cos(th), st = sin(th), cb = cos(be), sb = sin(be);
    const double cp = cos(ph), sp = sin(ph);
    const double kB[3] = {st * sb, -ct * sb, cb};
    v[VR_iB_x] = ct * cp - st * cb * sp;
    v[VR_iB_y] = st * cp + ct * cb * sp;
    v[VR_iB_z] = sb * sp;
    v[VR_h_x] = v[VR_spin_rate0] * kB[0];
    v[VR_h_y] = v[VR_spin_rate0] * kB[1];
    v[VR_h_z] = v[VR_spin_rate0] * kB[2];
    /* kref = kB: spin_rate = sign(kref . h) |h| starts at spin_rate0, of either sign */
    v[VR_kref_x] = kB[0];
    v[VR_kref_y] = kB[1];
    v[VR_kref_z] = kB[2];
    v[VR_nu] = true_anomaly_at(time, v[VR_eccentricity]);
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)v; (void)z; (void)diag;
    return MODEL_OK;
}
#endif
