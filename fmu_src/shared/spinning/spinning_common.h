/* Orbit, geomagnetic field, inertia and Euler-angle helpers shared by SpinningTether and
 * SpinPlaneAveraged (the shared module fmu_src/shared/spinning/: the build copies it into
 * the sources of every model that includes "spinning"). Everything here is generic over
 * real_t except the MODEL_REAL_ONLY part. */
#ifndef SPINNING_COMMON_H
#define SPINNING_COMMON_H

#include "model_api.h"
#include "vec3.h"

#define SPIN_PI 3.141592653589793238462643

/* Zenith u = i_O = (cos nu, cos i sin nu, sin i sin nu), orbit normal k_O = (0, -sin i, cos i)
 * (node and perigee on i_I), and a/r = (1 + e cos nu)/(1 - e^2). */
static inline void orbit_frame(real_t nu, real_t inc, real_t e, real_t *u, real_t *kO,
                               real_t *a_over_r)
{
    const real_t c = cos(nu), s = sin(nu), ci = cos(inc), si = sin(inc);
    u[0] = c;
    u[1] = ci * s;
    u[2] = si * s;
    kO[0] = 0.0;
    kO[1] = -si;
    kO[2] = ci;
    *a_over_r = (1.0 + e * c) / (1.0 - e * e);
}

/* Dipole axis u_m at right ascension alpha, tilted by `tilt` from k_I (tilt 0: k_I). */
static inline void dipole_axis(real_t alpha, real_t tilt, real_t *um)
{
    if (RE(tilt) == 0.0 && IM(tilt) == 0.0) {   /* the spec's non-tilted dipole: no trig */
        um[0] = 0.0;
        um[1] = 0.0;
        um[2] = 1.0;
        return;
    }
    const real_t st = sin(tilt);
    um[0] = st * cos(alpha);
    um[1] = st * sin(alpha);
    um[2] = cos(tilt);
}

/* Field direction b = u_m - 3 (u_m . u) u, so that B = (mu_m/r^3) b. */
static inline void dipole_field(const real_t *um, const real_t *u, real_t *b)
{
    const real_t c = 3.0 * dot3(um, u);
    for (int k = 0; k < 3; k++) b[k] = um[k] - c * u[k];
}

/* A unit vector normal to the unit vector n. */
static inline void perpendicular_unit(const real_t *n, real_t *out)
{
    real_t axis[3] = {0.0, 0.0, 0.0};
    const double ax = RE(abs_s(n[0])), ay = RE(abs_s(n[1])), az = RE(abs_s(n[2]));
    axis[(ax <= ay && ax <= az) ? 0 : (ay <= az ? 1 : 2)] = 1.0;
    cross3(n, axis, out);
    const real_t inv = 1.0 / sqrt(dot3(out, out));
    for (int k = 0; k < 3; k++) out[k] *= inv;
}

/* 3-1-3 angles of a unit spin-plane normal kB = (sin th sin be, -cos th sin be, cos be):
 * beta in [0, pi], theta in (-pi, pi] (0 when kB is along +-k_I), and the spin-plane axes
 * e1 = node (cos th, sin th, 0), e2 = kB x e1, so that iB = cos phi e1 + sin phi e2. */
static inline void euler_of_normal(const real_t *kB, real_t *theta, real_t *beta,
                                   real_t *e1, real_t *e2)
{
    const real_t sb = sqrt(kB[0] * kB[0] + kB[1] * kB[1]);
    *beta = atan2_s(sb, kB[2]);
    /* + 0.0 turns -0.0 into +0.0, so that theta = 0 (not pi) on the k_I axis */
    *theta = wrap_pi_s(atan2_s(kB[0], -kB[1] + 0.0));
    e1[0] = cos(*theta);
    e1[1] = sin(*theta);
    e1[2] = 0.0;
    cross3(kB, e1, e2);
}

/* Mean anomaly (tau since perigee) of the accumulated true anomaly nu, in closed form. */
static inline real_t tau_of_true_anomaly(real_t nu, real_t e)
{
    const double turns = floor((RE(nu) + SPIN_PI) / (2.0 * SPIN_PI));
    const real_t nr = nu - 2.0 * SPIN_PI * turns;                    /* in [-pi, pi) */
    const real_t E = 2.0 * atan2_s(sqrt(1.0 - e) * sin(0.5 * nr), sqrt(1.0 + e) * cos(0.5 * nr));
    return E - e * sin(E) + 2.0 * SPIN_PI * turns;
}

#if MODEL_REAL_ONLY
/* Accumulated true anomaly at tau (Kepler's equation, Newton's method kept in its bracket). */
static inline double true_anomaly_at(double tau, double e)
{
    const double turns = floor((tau + SPIN_PI) / (2.0 * SPIN_PI));
    const double M = tau - 2.0 * SPIN_PI * turns;                    /* in [-pi, pi) */
    double lo = -SPIN_PI, hi = SPIN_PI, E = e < 0.8 ? M : (M >= 0.0 ? SPIN_PI : -SPIN_PI);
    for (int it = 0; it < 100; it++) {
        const double f = E - e * sin(E) - M;   /* increasing in E */
        if (f > 0.0) hi = E; else lo = E;
        double next = E - f / (1.0 - e * cos(E));
        if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
        if (fabs(next - E) < 1e-15) { E = next; break; }
        E = next;
    }
    return 2.0 * atan2(sqrt(1.0 + e) * sin(0.5 * E), sqrt(1.0 - e) * cos(0.5 * E))
           + 2.0 * SPIN_PI * turns;
}

typedef struct SystemConstants {
    double inertia_c, eps_per_ampere, mean_motion, torque_scale, earth_rotation_ratio;
} SystemConstants;

/* The calculated parameters; fails (naming the variables) when I_c = 0. */
static inline int system_constants(double mS, double mB, double mt, double L, double a,
                                   double mu_m, double kappa, double omega_E,
                                   SystemConstants *c, ModelDiag *diag)
{
    const double m = mS + mB + mt;
    if (!(m > 0.0))
        return model_fail(diag, MODEL_ERROR, "mass_S + mass_B + mass_tether = %g: the "
                          "total mass must be > 0", m);
    const double xG = (mB + 0.5 * mt) / m;          /* centre of mass s_G/L from S */
    const double ic = L * L * (mS * xG * xG + mB * (1.0 - xG) * (1.0 - xG)
                               + mt * (1.0 / 12.0 + (0.5 - xG) * (0.5 - xG)));
    if (!(ic > 1e-12 * m * L * L))
        return model_fail(diag, MODEL_ERROR, "mass_S = %g, mass_B = %g, mass_tether = %g kg:"
                          " all the mass is at one end, the inertia I_c is zero", mS, mB, mt);
    /* C_I per ampere: int_0^L (s - s_G) I(s) ds with I(s) = 1 + kappa (s/L - 1/2) */
    const double ci = L * L * ((mS - mB) / (2.0 * m) + kappa / 12.0);
    c->inertia_c = ic;
    c->eps_per_ampere = ci * mu_m / (ic * MU_EARTH);
    c->mean_motion = sqrt(MU_EARTH / (a * a * a));
    c->torque_scale = c->mean_motion * c->mean_motion * ic;
    c->earth_rotation_ratio = omega_E / c->mean_motion;
    return MODEL_OK;
}

/* The calculated parameters of the spinning fragment, and earth_rotation_ratio (which every
 * spinning model declares), from the semi-major axis a that sets the model's time unit. */
static inline int set_system_constants(double *v, double a, ModelDiag *diag)
{
    SystemConstants c = {0.0, 0.0, 0.0, 0.0, 0.0};
    const int status = system_constants(v[VR_mass_S], v[VR_mass_B], v[VR_mass_tether],
                                        v[VR_length], a, v[VR_dipole_moment],
                                        v[VR_current_gradient], v[VR_earth_rotation_rate], &c,
                                        diag);
    if (status != MODEL_OK) return status;
    v[VR_eps_per_ampere] = c.eps_per_ampere;
    v[VR_inertia_c] = c.inertia_c;
    v[VR_mean_motion] = c.mean_motion;
    v[VR_torque_scale] = c.torque_scale;
    v[VR_earth_rotation_ratio] = c.earth_rotation_ratio;
    return MODEL_OK;
}
#endif

#endif
