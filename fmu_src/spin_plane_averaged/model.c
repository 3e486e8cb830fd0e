/* SpinPlaneAveraged: the spinning tether's attitude averaged over the spin phase (README.md).
 *
 * FMU time is the true anomaly nu. States: k (spin-plane normal, |k| = 1 in the exact flow)
 * and Omega. With T = <M> dtau/dnu the spin-averaged torque per unit nu and n = k/|k|:
 *     dOmega/dnu = n . T,    dk/dnu = k x (T x n)/Omega   (= |k| (T - (n.T) n)/Omega)
 * so n evolves exactly as dn/dnu = (T - (n.T) n)/Omega whatever the drift of |k|; a term
 * along k, (1 - |k|^2) k, pulls that drift back to |k| = 1. The equations are written once,
 * in derive.py, and generated into spin_plane_averaged_generated.h (their Taylor
 * coefficients into spin_plane_averaged_taylor.h). */
#include "model_api.h"
#include "spinning_common.h"
#include "spin_plane_averaged_generated.h"

typedef struct Averaged {
    real_t n[3];            /* k/|k| */
    real_t u[3], kO[3];     /* zenith i_O, orbit normal k_O */
    real_t K;               /* 3 (a/r)^3 */
    real_t Kt;              /* K dtau/dnu = 3 (1 + e cos nu)/(1 - e^2)^1.5 */
    real_t theta, beta, e1[3], e2[3];   /* Euler angles and axes of the spin plane */
    real_t Tg[3], Te[3];    /* averaged torques per unit nu */
} Averaged;

/* The derivatives (into v) and the averaged torques, from the generated equations; the
 * geometry the outputs use. */
static void averaged_torques(double nu, real_t *v, Averaged *t)
{
    const real_t k[3] = {v[VR_k_x], v[VR_k_y], v[VR_k_z]};
    const real_t inv = 1.0 / sqrt(dot3(k, k));
    for (int j = 0; j < 3; j++) t->n[j] = k[j] * inv;
    const real_t e = v[VR_eccentricity];
    real_t ar;
    orbit_frame(nu, v[VR_inclination], e, t->u, t->kO, &ar);
    t->K = 3.0 * ar * ar * ar;
    t->Kt = 3.0 * ar / sqrt(1.0 - e * e);
    /* the node e1 of the spin plane: theta = 0 at beta = 0, pi (euler_of_normal) */
    euler_of_normal(t->n, &t->theta, &t->beta, t->e1, t->e2);
    real_t S_alpha = 0.0, C_alpha = 1.0;       /* the non-tilted dipole needs no trig */
    const real_t tilt = v[VR_dipole_tilt];
    if (!(RE(tilt) == 0.0 && IM(tilt) == 0.0)) {
        const real_t alpha = tau_of_true_anomaly(nu, e) * v[VR_earth_rotation_ratio]
                             + v[VR_dipole_ra0];
        S_alpha = sin(alpha);
        C_alpha = cos(alpha);
    }
    spin_plane_averaged_equations(v, nu, S_alpha, C_alpha, t->e1[0], t->e1[1], t->Tg, t->Te);
}

static int check_state(const real_t *v, ModelDiag *diag)
{
    const real_t k[3] = {v[VR_k_x], v[VR_k_y], v[VR_k_z]};
    const double n2 = RE(dot3(k, k));
    /* outside the domain (a trial step too long): discarded, the step is retried shorter */
    if (!(n2 > 0.25 && n2 < 4.0))
        return model_fail(diag, MODEL_DISCARD, "|k| = %g: the spin-plane normal k_x, k_y, k_z "
                          "must be a unit vector", sqrt(n2));
    /* the averaged equations divide by Omega: they need a spinning tether (|Omega| >> 1) */
    if (!(RE(abs_s(v[VR_spin_rate])) > 1e-6))
        return model_fail(diag, MODEL_DISCARD, "spin_rate = %g: the averaged model needs a "
                          "spinning tether (|spin_rate| >> 1); use SpinningTether",
                          RE(v[VR_spin_rate]));
    return MODEL_OK;
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    const int status = check_state(v, diag);
    if (status != MODEL_OK) return status;
    Averaged t;
    averaged_torques(time, v, &t);
    return MODEL_OK;
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    const int status = check_state(v, diag);
    if (status != MODEL_OK) return status;
    Averaged t;
    averaged_torques(time, v, &t);
    v[VR_theta] = t.theta;
    v[VR_beta] = t.beta;
    v[VR_kB_x] = t.n[0];
    v[VR_kB_y] = t.n[1];
    v[VR_kB_z] = t.n[2];
    real_t jO[3];
    cross3(t.kO, t.u, jO);
    const real_t nu_ = dot3(t.n, t.u);
    v[VR_kB_O_x] = nu_;
    v[VR_kB_O_y] = dot3(t.n, jO);
    v[VR_kB_O_z] = dot3(t.n, t.kO);
    v[VR_true_anomaly] = wrap_2pi_s((real_t)time);
    v[VR_tau] = tau_of_true_anomaly((real_t)time, v[VR_eccentricity]);
    /* torques per unit tau (as the full model's outputs): T dnu/dtau = T K/Kt */
    const real_t to_tau = t.K / t.Kt;
    v[VR_torque_gg_x] = t.Tg[0] * to_tau;
    v[VR_torque_gg_y] = t.Tg[1] * to_tau;
    v[VR_torque_gg_z] = t.Tg[2] * to_tau;
    v[VR_torque_ed_x] = t.Te[0] * to_tau;
    v[VR_torque_ed_y] = t.Te[1] * to_tau;
    v[VR_torque_ed_z] = t.Te[2] * to_tau;
    const real_t Omega = v[VR_spin_rate];
    v[VR_jacobi] = 0.5 * Omega * Omega - Omega * dot3(t.kO, t.n) - 0.75 * (1.0 - nu_ * nu_);
    v[VR_fast_spin_ratio] = Omega * Omega / t.K;
    const real_t k[3] = {v[VR_k_x], v[VR_k_y], v[VR_k_z]};
    v[VR_k_norm_error] = sqrt(dot3(k, k)) - 1.0;
    return MODEL_OK;
}

#if MODEL_REAL_ONLY
int model_initialize(double time, double *v, ModelDiag *diag)
{
    (void)time;
    const int status = set_system_constants(v, v[VR_semi_major_axis], diag);
    if (status != MODEL_OK) return status;
    if (!(fabs(v[VR_spin_rate0]) > 1e-6))
        return model_fail(diag, MODEL_ERROR, "spin_rate0 = %g: the averaged model needs a "
                          "spinning tether, |spin_rate0| >> 1 (use SpinningTether for a tether "
                          "at rest)", v[VR_spin_rate0]);
    const double th = v[VR_theta0], be = v[VR_beta0];
    v[VR_k_x] = sin(th) * sin(be);
    v[VR_k_y] = -cos(th) * sin(be);
    v[VR_k_z] = cos(be);
    v[VR_spin_rate] = v[VR_spin_rate0];
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)v; (void)z; (void)diag;
    return MODEL_OK;
}

/* Taylor coefficients for cs_integrator = taylor (generated by derive.py), after the same
 * state check as derivatives(). */
#include "spin_plane_averaged_taylor.h"

const int model_taylor_nodes = SPIN_PLANE_AVERAGED_TAYLOR_NODES;

int model_taylor(double time, const double *v, int order, double *jet, double *work,
                 ModelDiag *diag)
{
    const int status = check_state(v, diag);
    if (status != MODEL_OK) return status;
    return spin_plane_averaged_taylor(time, v, order, jet, work);
}
#endif
