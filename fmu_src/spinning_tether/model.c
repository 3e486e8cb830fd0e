/* SpinningTether: full attitude dynamics of a spinning electrodynamic tether (README.md).
 *
 * States: iB (tether direction), h = H/(I_c omega_O) (angular momentum), nu (true anomaly),
 * kref (reference normal that only picks the sign of Omega). FMU time is tau = omega_O t.
 *     d iB/dtau = h x iB,   dh/dtau = M_g + M_e,   dnu/dtau = (1 + e cos nu)^2/(1 - e^2)^1.5
 * Torques use n = iB/|iB|: the direction n then evolves exactly as dn/dtau = h x n whatever
 * the numerical drift of |iB|, and M . n = 0 keeps h . n = 0 in the exact flow. Terms along
 * iB pull the numerical drift back to |iB| = 1, h . n = 0; kref picks the sign of Omega
 * (README.md, "Constraints", "Sign of Omega"): the attitude code shared with
 * SpinningTetherOrbit, spinning_attitude.h. */
#include "model_api.h"
#include "spinning_common.h"
#include "spinning_attitude.h"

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
    attitude_direction(iB, t->n);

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
    return attitude_check(iB, diag);
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    const int status = check_state(v, diag);
    if (status != MODEL_OK) return status;
    Torques t;
    torques(time, v, &t);

    const real_t iB[3] = {v[VR_iB_x], v[VR_iB_y], v[VR_iB_z]};
    const real_t h[3] = {v[VR_h_x], v[VR_h_y], v[VR_h_z]};
    const real_t q[3] = {v[VR_kref_x], v[VR_kref_y], v[VR_kref_z]};
    real_t M[3], diB[3], dh[3], dq[3];
    for (int k = 0; k < 3; k++) M[k] = t.Mg[k] + t.Me[k];
    attitude_rates(iB, h, q, t.n, M, diB, dh, dq);
    for (int k = 0; k < 3; k++) {
        v[VR_der_iB_x + k] = diB[k];
        v[VR_der_h_x + k] = dh[k];
        v[VR_der_kref_x + k] = dq[k];
    }
    /* dnu/dtau = (1 + e cos nu)^2/(1 - e^2)^1.5 = (a/r)^2 sqrt(1 - e^2) */
    const real_t e = v[VR_eccentricity];
    v[VR_der_nu] = t.ar * t.ar * sqrt(1.0 - e * e);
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

    /* spin-plane normal kB and signed Omega (kref picks the sign; at h_perp = 0, kref) */
    const real_t ha = dot3(h, t.n);
    real_t kB[3], Omega;
    spin_axis(h, t.n, q, kB, &Omega);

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
    const int status = set_system_constants(v, v[VR_semi_major_axis], diag);
    if (status != MODEL_OK) return status;

    /* attitude from the 3-1-3 angles; kref = kB: spin_rate = sign(kref . h) |h| starts at
     * spin_rate0, of either sign */
    attitude_from_euler(v[VR_theta0], v[VR_beta0], v[VR_phi0], v[VR_spin_rate0],
                        &v[VR_iB_x], &v[VR_h_x], &v[VR_kref_x]);
    v[VR_nu] = true_anomaly_at(time, v[VR_eccentricity]);
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)v; (void)z; (void)diag;
    return MODEL_OK;
}
#endif
