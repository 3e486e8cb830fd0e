/* SpinningTetherOrbit: orbit and attitude of a spinning electrodynamic tether (README.md).
 *
 * States: r, v (centre of mass, inertial, SI), iB, h, kref (the attitude, as SpinningTether).
 * FMU time is tau = omega_0 t (omega_0 = initial mean motion):
 *     dr/dtau = v/omega_0,   dv/dtau = (-mu r/r^3 + a_J2 + F/m)/omega_0,
 *     F = L I (n x B),   I = I0 + c . n + I2c cos 2phi + I2s sin 2phi,
 *     d iB/dtau = h x iB,   dh/dtau = M_g + M_e   (spinning_attitude.h),
 * with n = iB/|iB|, B = (mu_m/r^3) b, b = u_m - 3 (u_m . u_r) u_r, and the torques of
 * SpinningTether with a/r replaced by a0/r of the propagated position. */
#include "model_api.h"
#include "spinning_common.h"      /* shared module fmu_src/shared/spinning/ */
#include "spinning_attitude.h"

/* Below these, the node (sin i) or the perigee (e) is undefined: RAAN = 0 (node on i_I),
 * arg_perigee = 0 (true anomaly = argument of latitude), g_raan = 0. */
#define ORBIT_EQUATORIAL 1e-8
#define ORBIT_CIRCULAR 1e-8
/* grid of spin phases on which the current peak is bracketed before Newton's refinement */
#define PEAK_GRID 36
#define PEAK_NEWTON 4

typedef struct State {
    real_t r[3], v[3], iB[3], h[3], kref[3];
    real_t n[3];            /* iB/|iB| */
    real_t rn, u[3];        /* |r|, zenith u_r */
    real_t ar3;             /* (a0/r)^3 */
    real_t b[3], B[3];      /* field direction (B = mu_m/r^3 b) and field [T] */
    real_t kB[3], Omega;    /* spin-plane normal, signed spin rate */
    real_t theta, beta, e1[3], e2[3];   /* node frame of the spin plane */
    real_t cphi, sphi;      /* cos phi = n . e1, sin phi = n . e2 */
    real_t current;         /* instantaneous mean current I [A] */
    real_t F[3];            /* Lorentz force [N] */
    real_t Mg[3], Me[3];    /* dimensionless torques */
} State;

static void vec3(const real_t *v, int vr, real_t *out)
{
    out[0] = v[vr];
    out[1] = v[vr + 1];
    out[2] = v[vr + 2];
}

/* guard: refuse an altitude below reentry_altitude (the event indicator, which the solver
 * also evaluates at interpolated points past the guard, does not) */
static int evaluate(double tau, const real_t *v, State *s, int guard, ModelDiag *diag)
{
    vec3(v, VR_r_x, s->r);
    vec3(v, VR_v_x, s->v);
    vec3(v, VR_iB_x, s->iB);
    vec3(v, VR_h_x, s->h);
    vec3(v, VR_kref_x, s->kref);
    int status = attitude_check(s->iB, diag);
    if (status != MODEL_OK) return status;
    s->rn = sqrt(dot3(s->r, s->r));
    const double altitude = RE(s->rn) - RE(v[VR_earth_radius]);
    if (guard && !(altitude > RE(v[VR_reentry_altitude])))
        return model_fail(diag, MODEL_DISCARD, "altitude = %g km is below reentry_altitude = "
                          "%g km: the tether has re-entered", altitude / 1e3,
                          RE(v[VR_reentry_altitude]) / 1e3);
    for (int k = 0; k < 3; k++) s->u[k] = s->r[k] / s->rn;
    attitude_direction(s->iB, s->n);
    const real_t ar = v[VR_semi_major_axis0] / s->rn;
    s->ar3 = ar * ar * ar;

    real_t um[3];
    dipole_axis(tau * v[VR_earth_rotation_ratio] + v[VR_dipole_ra0], v[VR_dipole_tilt], um);
    dipole_field(um, s->u, s->b);
    const real_t field = v[VR_dipole_moment] / (s->rn * s->rn * s->rn);
    for (int k = 0; k < 3; k++) s->B[k] = field * s->b[k];

    /* the current: its phase phi is measured from the node e1 of the spin plane */
    spin_axis(s->h, s->n, s->kref, s->kB, &s->Omega);
    euler_of_normal(s->kB, &s->theta, &s->beta, s->e1, s->e2);
    s->cphi = dot3(s->n, s->e1);
    s->sphi = dot3(s->n, s->e2);
    const real_t c[3] = {v[VR_current_c_x], v[VR_current_c_y], v[VR_current_c_z]};
    s->current = v[VR_current] + dot3(c, s->n)
               + v[VR_current_cos2phi] * (s->cphi * s->cphi - s->sphi * s->sphi)
               + v[VR_current_sin2phi] * 2.0 * s->cphi * s->sphi;

    real_t nxB[3];
    cross3(s->n, s->B, nxB);
    for (int k = 0; k < 3; k++) s->F[k] = v[VR_length] * s->current * nxB[k];

    /* torques of SpinningTether with (a/r)^3 -> (a0/r)^3 */
    real_t nxu[3];
    cross3(s->n, s->u, nxu);
    const real_t K = 3.0 * s->ar3, nu_ = dot3(s->n, s->u);
    const real_t eps = v[VR_eps_per_ampere] * s->current, nb = dot3(s->n, s->b);
    for (int k = 0; k < 3; k++) {
        s->Mg[k] = K * nu_ * nxu[k];
        s->Me[k] = eps * s->ar3 * (nb * s->n[k] - s->b[k]);
    }
    return MODEL_OK;
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    State s;
    const int status = evaluate(time, v, &s, 1, diag);
    if (status != MODEL_OK) return status;
    const real_t w0 = v[VR_mean_motion];
    /* point-mass gravity and J2: -(3/2) J2 mu R^2/r^4 ((1 - 5 zeta^2) u + 2 zeta k_I) */
    const real_t g = MU_EARTH / (s.rn * s.rn);
    const real_t R_r = v[VR_earth_radius] / s.rn, zeta = s.u[2];
    const real_t j2 = 1.5 * v[VR_j2] * g * R_r * R_r;
    real_t acc[3];
    for (int k = 0; k < 3; k++)
        acc[k] = -g * s.u[k] - j2 * (1.0 - 5.0 * zeta * zeta) * s.u[k]
               + s.F[k] / v[VR_mass_total];
    acc[2] -= j2 * 2.0 * zeta;
    for (int k = 0; k < 3; k++) {
        v[VR_der_r_x + k] = s.v[k] / w0;
        v[VR_der_v_x + k] = acc[k] / w0;
    }
    real_t M[3], diB[3], dh[3], dkref[3];
    for (int k = 0; k < 3; k++) M[k] = s.Mg[k] + s.Me[k];
    attitude_rates(s.iB, s.h, s.kref, s.n, M, diB, dh, dkref);
    for (int k = 0; k < 3; k++) {
        v[VR_der_iB_x + k] = diB[k];
        v[VR_der_h_x + k] = dh[k];
        v[VR_der_kref_x + k] = dkref[k];
    }
    return MODEL_OK;
}

/* max over phi of |I0 + A cos phi + B sin phi + C cos 2phi + D sin 2phi|: the best of a grid,
 * refined by Newton's method on dI/dphi = 0 (the derivative of the peak with respect to
 * the harmonics is then that of |I| at the maximizing phase) */
static real_t current_peak(real_t I0, real_t A, real_t B, real_t C, real_t D)
{
    double best = -1.0, phi_best = 0.0;
    for (int j = 0; j < PEAK_GRID; j++) {
        const double p = 2.0 * SPIN_PI * j / PEAK_GRID;
        const double f = fabs(RE(I0) + RE(A) * cos(p) + RE(B) * sin(p) + RE(C) * cos(2 * p)
                              + RE(D) * sin(2 * p));
        if (f > best) { best = f; phi_best = p; }
    }
    real_t phi = phi_best;
    for (int it = 0; it < PEAK_NEWTON; it++) {
        const real_t c1 = cos(phi), s1 = sin(phi), c2 = cos(2.0 * phi), s2 = sin(2.0 * phi);
        const real_t f = I0 + A * c1 + B * s1 + C * c2 + D * s2;
        const real_t d1 = -A * s1 + B * c1 - 2.0 * C * s2 + 2.0 * D * c2;
        const real_t d2 = -A * c1 - B * s1 - 4.0 * C * c2 - 4.0 * D * s2;
        /* an extremum of the sign of f: f'' of the other sign */
        if (!(RE(f) * RE(d2) < 0.0)) break;
        const real_t step = d1 / d2;
        if (!(RE(abs_s(step)) < 2.0 * SPIN_PI / PEAK_GRID)) break;
        phi = phi - step;
    }
    const real_t f = I0 + A * cos(phi) + B * sin(phi) + C * cos(2.0 * phi) + D * sin(2.0 * phi);
    /* at zero current |f| has a kink: its symmetric derivative 0 (as central differences) */
    return RE(f) == 0.0 ? (real_t)0.0 : abs_s(f);
}

static real_t peak_of(const real_t *v, const State *s)
{
    const real_t c[3] = {v[VR_current_c_x], v[VR_current_c_y], v[VR_current_c_z]};
    return current_peak(v[VR_current], dot3(c, s->e1), dot3(c, s->e2), v[VR_current_cos2phi],
                        v[VR_current_sin2phi]);
}

/* Osculating elements and Gauss vectors of (r, v). */
static int elements(real_t *v, const State *s, ModelDiag *diag)
{
    const real_t mu = MU_EARTH;
    real_t H[3];
    cross3(s->r, s->v, H);
    const real_t Hn = sqrt(dot3(H, H));
    const real_t energy_kepler = 0.5 * dot3(s->v, s->v) - mu / s->rn;
    if (!(RE(energy_kepler) < 0.0) || !(RE(Hn) > 0.0))
        return model_fail(diag, MODEL_DISCARD, "v = %g m/s at r = %g km: the orbit is no "
                          "longer bound (or is rectilinear)", sqrt(RE(dot3(s->v, s->v))),
                          RE(s->rn) / 1e3);
    const real_t a = -mu / (2.0 * energy_kepler);
    real_t hh[3], vxH[3], ev[3];
    for (int k = 0; k < 3; k++) hh[k] = H[k] / Hn;
    cross3(s->v, H, vxH);
    for (int k = 0; k < 3; k++) ev[k] = vxH[k] / mu - s->u[k];
    const real_t e = sqrt(dot3(ev, ev));
    const real_t sin_i = sqrt(hh[0] * hh[0] + hh[1] * hh[1]);
    /* node line N (i_I for an equatorial orbit) and M = h x N, 90 deg ahead in the plane */
    real_t N[3] = {1.0, 0.0, 0.0}, Mv[3];
    real_t raan = 0.0;
    if (RE(sin_i) > ORBIT_EQUATORIAL) {
        N[0] = -hh[1] / sin_i;
        N[1] = hh[0] / sin_i;
        raan = wrap_2pi_s(atan2_s(hh[0], -hh[1]));
    }
    cross3(hh, N, Mv);
    const real_t u_lat = wrap_2pi_s(atan2_s(dot3(Mv, s->r), dot3(N, s->r)));
    real_t argp = 0.0, nu = u_lat;
    if (RE(e) > ORBIT_CIRCULAR) {
        argp = wrap_2pi_s(atan2_s(dot3(Mv, ev), dot3(N, ev)));
        real_t exu[3];
        cross3(ev, s->u, exu);
        nu = wrap_2pi_s(atan2_s(dot3(hh, exu), dot3(ev, s->u)));
    }
    v[VR_semi_major_axis] = a;
    v[VR_eccentricity] = e;
    v[VR_inclination] = atan2_s(sin_i, hh[2]);
    v[VR_raan] = raan;
    v[VR_arg_perigee] = argp;
    v[VR_true_anomaly] = nu;
    v[VR_argument_of_latitude] = u_lat;
    /* Gauss: g_a = 2 a^2 v/mu; g_i = (r cos u/H) h; g_raan = (r sin u/(H sin i)) h */
    const real_t ga = 2.0 * a * a / mu, gi = dot3(N, s->r) / Hn;
    const real_t gr = RE(sin_i) > ORBIT_EQUATORIAL ? dot3(Mv, s->r) / (Hn * sin_i) : 0.0;
    for (int k = 0; k < 3; k++) {
        v[VR_gauss_a_x + k] = ga * s->v[k];
        v[VR_gauss_i_x + k] = gi * hh[k];
        v[VR_gauss_raan_x + k] = gr * hh[k];
    }
    /* orbital frame of the spin-plane normal */
    real_t jO[3];
    cross3(hh, s->u, jO);
    v[VR_kB_O_x] = dot3(s->kB, s->u);
    v[VR_kB_O_y] = dot3(s->kB, jO);
    v[VR_kB_O_z] = dot3(s->kB, hh);
    return MODEL_OK;
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    State s;
    int status = evaluate(time, v, &s, 1, diag);
    if (status != MODEL_OK) return status;
    status = elements(v, &s, diag);
    if (status != MODEL_OK) return status;
    const real_t R_r = v[VR_earth_radius] / s.rn, zeta = s.u[2];
    v[VR_altitude] = s.rn - v[VR_earth_radius];
    v[VR_specific_energy] = 0.5 * dot3(s.v, s.v) - MU_EARTH / s.rn
        + 0.5 * MU_EARTH / s.rn * v[VR_j2] * R_r * R_r * (3.0 * zeta * zeta - 1.0);
    for (int k = 0; k < 3; k++) {
        v[VR_field_x + k] = s.B[k];
        v[VR_lorentz_force_x + k] = s.F[k];
        v[VR_kB_x + k] = s.kB[k];
        v[VR_torque_gg_x + k] = s.Mg[k];
        v[VR_torque_ed_x + k] = s.Me[k];
    }
    v[VR_lorentz_power] = dot3(s.F, s.v);
    v[VR_theta] = s.theta;
    v[VR_beta] = s.beta;
    v[VR_phi] = wrap_2pi_s(atan2_s(s.sphi, s.cphi));
    v[VR_spin_rate] = s.Omega;
    v[VR_fast_spin_ratio] = s.Omega * s.Omega / (3.0 * s.ar3);
    v[VR_tether_current] = s.current;
    const real_t peak = peak_of(v, &s);
    v[VR_current_peak] = peak;
    v[VR_current_over_limit] = RE(peak) > RE(v[VR_current_limit]) ? 1.0 : 0.0;
    v[VR_iB_norm_error] = sqrt(dot3(s.iB, s.iB)) - 1.0;
    v[VR_h_axial] = dot3(s.h, s.n);
    return MODEL_OK;
}

#if MODEL_REAL_ONLY
int model_initialize(double time, double *v, ModelDiag *diag)
{
    (void)time;
    const int status = set_system_constants(v, v[VR_semi_major_axis0], diag);
    if (status != MODEL_OK) return status;
    v[VR_mass_total] = v[VR_mass_S] + v[VR_mass_B] + v[VR_mass_tether];

    /* r, v of the initial elements: perifocal, then Rz(raan) Rx(i) Rz(argp) */
    const double a = v[VR_semi_major_axis0], e = v[VR_eccentricity0];
    const double p = a * (1.0 - e * e), nu = v[VR_true_anomaly0];
    const double rn = p / (1.0 + e * cos(nu)), vp = sqrt(MU_EARTH / p);
    const double rp[2] = {rn * cos(nu), rn * sin(nu)};
    const double vpf[2] = {-vp * sin(nu), vp * (e + cos(nu))};
    const double cO = cos(v[VR_raan0]), sO = sin(v[VR_raan0]);
    const double ci = cos(v[VR_inclination0]), si = sin(v[VR_inclination0]);
    const double cw = cos(v[VR_arg_perigee0]), sw = sin(v[VR_arg_perigee0]);
    const double P[3] = {cO * cw - sO * sw * ci, sO * cw + cO * sw * ci, sw * si};
    const double Q[3] = {-cO * sw - sO * cw * ci, -sO * sw + cO * cw * ci, cw * si};
    for (int k = 0; k < 3; k++) {
        v[VR_r_x + k] = rp[0] * P[k] + rp[1] * Q[k];
        v[VR_v_x + k] = vpf[0] * P[k] + vpf[1] * Q[k];
    }
    if (!(rn - v[VR_earth_radius] > v[VR_reentry_altitude]))
        return model_fail(diag, MODEL_ERROR, "semi_major_axis0 = %g km, eccentricity0 = %g, "
                          "true_anomaly0 = %g rad: the initial altitude %g km is below "
                          "reentry_altitude = %g km", a / 1e3, e, nu,
                          (rn - v[VR_earth_radius]) / 1e3, v[VR_reentry_altitude] / 1e3);
    attitude_from_euler(v[VR_theta0], v[VR_beta0], v[VR_phi0], v[VR_spin_rate0],
                        &v[VR_iB_x], &v[VR_h_x], &v[VR_kref_x]);
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    State s;
    const int status = evaluate(time, v, &s, 0, diag);
    if (status != MODEL_OK) return status;
    z[0] = v[VR_current_limit] - peak_of(v, &s);
    return MODEL_OK;
}
#endif
