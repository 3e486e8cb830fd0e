/* TetheredFormation: three satellites and two end bodies (point masses) joined by nine
 * tension-only tethers, in inverse-square gravity on a circular orbit (see README.md).
 *
 * States are positions and velocities relative to the reference orbit point R = -r c3, in
 * the reference orbit frame (c1 along-track, c2 = -orbit normal, c3 = nadir) that rotates
 * at orbit_rate w about -c2. Relative coordinates keep km-scale motion at full precision;
 * gravity enters as the exact difference g(R + rho) - g(R).
 *
 * Every equation of the model is here: forces, tethers, derivatives, outputs, the
 * rigid-body theory of the calculated parameters. The solver that places the formation at
 * its initial state, from these forces, is initial_state.c. */
#include "formation.h"
#include "vec3.h"

/* the loops below rely on consecutive value references */
_Static_assert(VR_r_s3_3 == VR_r_e1_1 + 14, "positions are declared e1, e2, s1, s2, s3");
_Static_assert(VR_v_e1_1 == VR_r_e1_1 + 15 && VR_v_s3_3 == VR_v_e1_1 + 14,
               "velocities follow the positions");
_Static_assert(VR_der_v_s3_3 == VR_der_r_e1_1 + 29, "derivatives in state order");
_Static_assert(VR_tension_e2_s3 == VR_tension_s1_s2 + 8, "tensions in TETHER order");

/* Unstretched length: the nominal distance of the tether's ends. */
static real_t rest_length(const real_t *v, int k)
{
    const real_t L = v[VR_length_L], D = v[VR_side_D];
    return k < 3 ? D : sqrt(L * L / 4.0 + D * D / 3.0);
}

static void load_states(const real_t *v, real_t rho[N_BODIES][3], real_t vel[N_BODIES][3])
{
    for (int i = 0; i < N_BODIES; i++)
        for (int c = 0; c < 3; c++) {
            rho[i][c] = v[VR_r_e1_1 + 3 * i + c];
            vel[i][c] = v[VR_v_e1_1 + 3 * i + c];
        }
}

/* Exact gravity difference g(R + rho) - g(R) with R = -r c3, without cancellation:
 * |R + rho|^2 = r^2 (1 + q), g diff = -mu/|R + rho|^3 (rho - f(q) R),
 * f(q) = (1 + q)^(3/2) - 1 = q (3 + 3q + q^2) / (1 + (1 + q)^(3/2)). */
static int gravity_difference(const real_t rho[3], real_t r, real_t out[3], real_t *q_out)
{
    const real_t q = (rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2] - 2.0 * r * rho[2])
                     / (r * r);
    if (!(RE(q) > -0.99)) return MODEL_DISCARD;      /* at the Earth's centre */
    const real_t s3 = (1.0 + q) * sqrt(1.0 + q);
    const real_t f = q * (3.0 + 3.0 * q + q * q) / (1.0 + s3);
    const real_t g = MU_EARTH / (r * r * r * s3);
    out[0] = -g * rho[0];
    out[1] = -g * rho[1];
    out[2] = -g * (rho[2] + f * r);
    if (q_out) *q_out = q;
    return MODEL_OK;
}

/* Acceleration of a free body relative to the rotating frame: gravity difference,
 * centrifugal, Coriolis, and (w^2 - omega_c^2) R because the frame rate w is not exactly
 * the Keplerian rate of R. */
static int free_acceleration(const real_t *v, const real_t rho[3], const real_t vel[3],
                             real_t acc[3])
{
    const real_t w = v[VR_orbit_rate], wc = v[VR_omega_c], r = v[VR_orbit_radius];
    real_t g[3];
    if (gravity_difference(rho, r, g, NULL) != MODEL_OK) return MODEL_DISCARD;
    acc[0] = g[0] + w * w * rho[0] + 2.0 * w * vel[2];
    acc[1] = g[1];
    acc[2] = g[2] + w * w * rho[2] - 2.0 * w * vel[0] - (w - wc) * (w + wc) * r;
    return MODEL_OK;
}

/* Tension (>= 0), unit vector from the first end to the second, and stretch l - l0. */
static int tethers(const real_t *v, real_t rho[N_BODIES][3],
                   real_t vel[N_BODIES][3], real_t T[N_TETHERS],
                   real_t e[N_TETHERS][3], real_t stretch[N_TETHERS], ModelDiag *diag)
{
    const real_t E = v[VR_stiffness], c = v[VR_damping];
    const real_t rest[2] = {rest_length(v, 0), rest_length(v, 3)};   /* side, end */
    for (int k = 0; k < N_TETHERS; k++) {
        const int i = TETHER[k][0], j = TETHER[k][1];
        const real_t l0 = rest[k < 3 ? 0 : 1];
        real_t d[3], dv[3];
        for (int a = 0; a < 3; a++) {
            d[a] = rho[j][a] - rho[i][a];
            dv[a] = vel[j][a] - vel[i][a];
        }
        const real_t len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (!(RE(len) > 1e-9 * RE(l0)))
            return model_fail(diag, MODEL_DISCARD, "bodies %s and %s coincide",
                              BODY_NAME[i], BODY_NAME[j]);
        const real_t inv = 1.0 / len;
        for (int a = 0; a < 3; a++) e[k][a] = d[a] * inv;
        stretch[k] = len - l0;
        T[k] = 0.0;
        if (RE(stretch[k]) > 0.0) {           /* taut: spring plus taut-only dashpot */
            const real_t rate = e[k][0] * dv[0] + e[k][1] * dv[1] + e[k][2] * dv[2];
            T[k] = E * stretch[k] + c * rate;
            if (RE(T[k]) < 0.0) T[k] = 0.0;   /* a tether cannot push */
        }
    }
    return MODEL_OK;
}

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    (void)time;
    real_t rho[N_BODIES][3], vel[N_BODIES][3], acc[N_BODIES][3];
    real_t T[N_TETHERS], e[N_TETHERS][3], stretch[N_TETHERS];
    load_states(v, rho, vel);
    for (int i = 0; i < N_BODIES; i++)
        if (free_acceleration(v, rho[i], vel[i], acc[i]) != MODEL_OK)
            return model_fail(diag, MODEL_DISCARD, "body %s reached the Earth's centre",
                              BODY_NAME[i]);
    const int st = tethers(v, rho, vel, T, e, stretch, diag);
    if (st != MODEL_OK) return st;
    const real_t inv_mass[2] = {1.0 / v[VR_mass_end], 1.0 / v[VR_mass_sat]};
    for (int k = 0; k < N_TETHERS; k++) {
        const int i = TETHER[k][0], j = TETHER[k][1];
        const real_t ai = T[k] * inv_mass[i <= E2 ? 0 : 1], aj = T[k] * inv_mass[j <= E2 ? 0 : 1];
        for (int a = 0; a < 3; a++) {
            acc[i][a] += ai * e[k][a];
            acc[j][a] -= aj * e[k][a];
        }
    }
    for (int i = 0; i < N_BODIES; i++)
        for (int a = 0; a < 3; a++) {
            v[VR_der_r_e1_1 + 3 * i + a] = vel[i][a];
            v[VR_der_v_e1_1 + 3 * i + a] = acc[i][a];
        }
    return MODEL_OK;
}

/* angle between two unit vectors, accurate near 0 and pi */
static real_t angle_between(const real_t a[3], const real_t b[3])
{
    real_t c[3];
    cross3(a, b, c);
    return atan2_s(sqrt(dot3(c, c)), dot3(a, b));
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    real_t rho[N_BODIES][3], vel[N_BODIES][3];
    real_t T[N_TETHERS], e[N_TETHERS][3], stretch[N_TETHERS];
    load_states(v, rho, vel);
    const int st = tethers(v, rho, vel, T, e, stretch, diag);
    if (st != MODEL_OK) return st;
    const real_t w = v[VR_orbit_rate], r = v[VR_orbit_radius], E = v[VR_stiffness];

    /* the centre of mass's own orbit frame, from its inertial position and velocity */
    real_t M = 0.0, p[3] = {0.0, 0.0, 0.0}, pd[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < N_BODIES; i++) {
        const real_t m = mass_of(v, i);
        M += m;
        for (int a = 0; a < 3; a++) {
            p[a] += m * rho[i][a];
            pd[a] += m * vel[i][a];
        }
    }
    for (int a = 0; a < 3; a++) {
        p[a] /= M;
        pd[a] /= M;
    }
    const real_t r_cm[3] = {p[0], p[1], p[2] - r};
    const real_t v_cm[3] = {pd[0] - w * r_cm[2], pd[1], pd[2] + w * r_cm[0]};
    real_t c1[3], c2[3], c3[3] = {-r_cm[0], -r_cm[1], -r_cm[2]};
    normalize3(c3);
    cross3(r_cm, v_cm, c2);
    for (int a = 0; a < 3; a++) c2[a] = -c2[a];
    normalize3(c2);
    cross3(c2, c3, c1);

    const real_t phi = v[VR_half_cone_angle];
    real_t lp[3];
    for (int a = 0; a < 3; a++) lp[a] = cos(phi) * c2[a] + sin(phi) * c3[a];

    real_t axis[3], n[3], d31[3], d21[3];
    for (int a = 0; a < 3; a++) {
        axis[a] = rho[E2][a] - rho[E1][a];
        d31[a] = rho[S3][a] - rho[S1][a];
        d21[a] = rho[S2][a] - rho[S1][a];
    }
    normalize3(axis);
    cross3(d31, d21, n);                      /* toward e2 for the nominal layout */
    normalize3(n);
    v[VR_axis_1] = dot3(axis, c1);
    v[VR_axis_2] = dot3(axis, c2);
    v[VR_axis_3] = dot3(axis, c3);
    v[VR_normal_1] = dot3(n, c1);
    v[VR_normal_2] = dot3(n, c2);
    v[VR_normal_3] = dot3(n, c3);
    v[VR_off_nadir_angle] = angle_between(axis, c3);
    v[VR_lp_axis_error] = angle_between(axis, lp);
    v[VR_triangle_normal_error] = angle_between(n, lp);
    v[VR_axis_normal_angle] = angle_between(axis, n);

    int slack = 0;
    real_t energy = 0.0;
    for (int k = 0; k < N_TETHERS; k++) {
        v[VR_tension_s1_s2 + k] = T[k];
        if (RE(stretch[k]) <= 0.0) slack++;
        else energy += 0.5 * E * stretch[k] * stretch[k];
    }
    v[VR_n_slack] = (real_t)slack;

    /* energy and angular momentum about the Earth's centre, less those of the whole mass
     * at R; u = inertial velocity - (Omega x R), Omega x R = w r c1 */
    real_t H[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < N_BODIES; i++) {
        const real_t m = mass_of(v, i);
        const real_t *x = rho[i];
        const real_t u[3] = {vel[i][0] - w * x[2], vel[i][1], vel[i][2] + w * x[0]};
        real_t g[3], q;
        if (gravity_difference(x, r, g, &q) != MODEL_OK)
            return model_fail(diag, MODEL_DISCARD, "body %s reached the Earth's centre",
                              BODY_NAME[i]);
        const real_t s = sqrt(1.0 + q);
        energy += m * (0.5 * dot3(u, u) + w * r * u[0] + MU_EARTH / r * q / (s * (1.0 + s)));
        real_t xu[3];
        cross3(x, u, xu);
        /* R x u + rho x (Omega x R) + rho x u */
        H[0] += m * (r * u[1] + xu[0]);
        H[1] += m * (-r * u[0] + w * r * x[2] + xu[1]);
        H[2] += m * (-w * r * x[1] + xu[2]);
    }
    v[VR_energy] = energy;
    /* to the inertial axes that coincide with c1, c2, c3 at t = 0 */
    const double wt = RE(w) * time;
    v[VR_angular_momentum_1] = cos(wt) * H[0] - sin(wt) * H[2];
    v[VR_angular_momentum_2] = H[1];
    v[VR_angular_momentum_3] = sin(wt) * H[0] + cos(wt) * H[2];
    return MODEL_OK;
}

#if MODEL_REAL_ONLY

/* The forces of the dynamics for the initial-state solver (formation.h). */
int formation_gravity_difference(const double rho[3], double r, double out[3])
{
    return gravity_difference(rho, r, out, NULL);
}

int formation_free_acceleration(const double *v, const double rho[3], const double vel[3],
                                double acc[3])
{
    return free_acceleration(v, rho, vel, acc);
}

/* Cross-parameter checks and the rigid-body theory (spec formation.md): the calculated
 * parameters; then the initial state. */
int model_initialize(double time, double *v, ModelDiag *diag)
{
    (void)time;
    const double ms = v[VR_mass_sat], me = v[VR_mass_end], L = v[VR_length_L];
    const double D = v[VR_side_D], r = v[VR_orbit_radius], nu_hat = v[VR_spin_ratio];
    if (!(L < 0.1 * r && D < 0.1 * r))
        return model_fail(diag, MODEL_ERROR, "length_L = %g m and side_D = %g m must be "
                          "below orbit_radius/10 = %g m (a formation small against its orbit)",
                          L, D, 0.1 * r);

    /* rigid-body theory (spec formation.md) */
    const double wc = sqrt(MU_EARTH / (r * r * r));
    const double It = (me * L * L + ms * D * D) / 2.0, Ia = ms * D * D;
    const double kt = (Ia - It) / It;
    if (!(fabs(kt) > 1e-12))
        return model_fail(diag, MODEL_ERROR, "mass_sat, mass_end, length_L, side_D give "
                          "I_a = I_t (k_t = 0): the Likins-Pringle equilibrium is undefined");
    const double cos_phi = (1.0 + kt) * nu_hat / (4.0 * kt);
    if (!(fabs(cos_phi) <= 1.0))
        return model_fail(diag, MODEL_ERROR, "spin_ratio = %g has no Likins-Pringle "
                          "equilibrium for k_t = %g: (1 + k_t) spin_ratio / (4 k_t) = %g is "
                          "outside [-1, 1]", nu_hat, kt, cos_phi);
    const double phi = acos(cos_phi), sin2 = sin(phi) * sin(phi);
    const double b1 = 1.0 + 3.0 * kt + 9.0 * kt * kt - 9.0 * kt * (1.0 + kt) * sin2;
    const double b2 = -3.0 * kt * (1.0 - 3.0 * kt) * sin2;
    const double disc = b1 * b1 - 4.0 * b2;
    const int stable = b1 > 0.0 && b2 > 0.0 && disc > 0.0;
    v[VR_omega_c] = wc;
    v[VR_spin_rate] = nu_hat * wc;
    v[VR_inertia_transverse] = It;
    v[VR_inertia_axial] = Ia;
    v[VR_k_t] = kt;
    v[VR_half_cone_angle] = phi;
    v[VR_stability_b1] = b1;
    v[VR_stability_b2] = b2;
    v[VR_axis_mode_freq_low] = stable ? sqrt((b1 - sqrt(disc)) / 2.0) : 0.0;
    v[VR_axis_mode_freq_high] = stable ? sqrt((b1 + sqrt(disc)) / 2.0) : 0.0;

    /* the states: rigid motion on the balanced orbit, pre-tension (initial_state.c) */
    return formation_initial_state(v, diag);
}

/* No event indicators (README.md, "Model Exchange"): the tension is continuous where a
 * tether goes slack or taut and nothing changes there, so an integrator with error control
 * steps through the kink; stopping there costs restarts and gains no accuracy. */
int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)v; (void)z; (void)diag;
    return MODEL_OK;
}

/* ---- splitting (cs_integrator = splitting) ---------------------------------------------
 * Each body relative to R obeys rho'' + 2 Omega x rho' + Omega x (Omega x rho) = F(rho),
 * Omega = -w c2, F = gravity difference + (omega_c^2 - w^2) r c3 + tensions/m: a particle in
 * a rotating frame, H = |p|^2/2 - Omega . (rho x p) + U(rho), p = rho' + Omega x rho,
 * F = -grad U (tension-only springs: U = E (l - l0)^2/2 while taut). Both parts are exact:
 * the drift is free flight seen from the rotating frame, the kick adds h F to the
 * velocities. Only for damping = 0 (a dashpot makes F depend on the velocities). */

/* Free flight for a time h, as increments: rho(h) = Ry (rho + h p), rho'(h) = Ry p - Omega x
 * rho(h) with p = rho' + Omega x rho, Omega x rho = (-w rho_3, 0, w rho_1) and Ry the
 * rotation by w h about c2: d rho = (Ry - 1) rho + h Ry p, d rho' = (Ry - 1) p - Omega x
 * d rho, with cos(w h) - 1 = -2 sin^2(w h/2) (no cancellation). */
int model_drift(double time, double h, const double *x, double *dx, const double *v,
                ModelDiag *diag)
{
    (void)time;
    (void)diag;
    const double w = v[VR_orbit_rate], half = sin(0.5 * w * h);
    const double cm1 = -2.0 * half * half, s = sin(w * h);
    for (int i = 0; i < N_BODIES; i++) {
        const double *rho = x + 3 * i, *vel = x + 3 * N_BODIES + 3 * i;
        double *drho = dx + 3 * i, *dvel = dx + 3 * N_BODIES + 3 * i;
        const double p[3] = {vel[0] - w * rho[2], vel[1], vel[2] + w * rho[0]};
        const double rp[3] = {p[0] + cm1 * p[0] + s * p[2], p[1],
                              p[2] - s * p[0] + cm1 * p[2]};           /* Ry p */
        drho[0] = cm1 * rho[0] + s * rho[2] + h * rp[0];
        drho[1] = h * rp[1];
        drho[2] = -s * rho[0] + cm1 * rho[2] + h * rp[2];
        dvel[0] = cm1 * p[0] + s * p[2] + w * drho[2];
        dvel[1] = 0.0;
        dvel[2] = -s * p[0] + cm1 * p[2] - w * drho[0];
    }
    return MODEL_OK;
}

/* The velocities change by h F(rho). */
int model_kick(double time, double h, const double *x, double *dx, const double *v,
               ModelDiag *diag)
{
    (void)time;
    double rho[N_BODIES][3], vel[N_BODIES][3], F[N_BODIES][3];
    double T[N_TETHERS], e[N_TETHERS][3], stretch[N_TETHERS];
    const double r = v[VR_orbit_radius], w = v[VR_orbit_rate], wc = v[VR_omega_c];
    for (int i = 0; i < N_BODIES; i++)
        for (int a = 0; a < 3; a++) {
            rho[i][a] = x[3 * i + a];
            vel[i][a] = x[3 * N_BODIES + 3 * i + a];
        }
    for (int i = 0; i < N_BODIES; i++) {
        if (gravity_difference(rho[i], r, F[i], NULL) != MODEL_OK)
            return model_fail(diag, MODEL_DISCARD, "body %s reached the Earth's centre",
                              BODY_NAME[i]);
        F[i][2] -= (w - wc) * (w + wc) * r;
    }
    const int st = tethers(v, rho, vel, T, e, stretch, diag);
    if (st != MODEL_OK) return st;
    for (int k = 0; k < N_TETHERS; k++) {
        const int i = TETHER[k][0], j = TETHER[k][1];
        for (int a = 0; a < 3; a++) {
            F[i][a] += T[k] * e[k][a] / mass_of(v, i);
            F[j][a] -= T[k] * e[k][a] / mass_of(v, j);
        }
    }
    for (int i = 0; i < N_BODIES; i++)
        for (int a = 0; a < 3; a++) {
            dx[3 * i + a] = 0.0;
            dx[3 * N_BODIES + 3 * i + a] = h * F[i][a];
        }
    return MODEL_OK;
}

/* A bound of the fastest tether mode (rad/s): Gershgorin's bound of the mass-weighted
 * stiffness of the taut tethers, max over bodies i of sum over i's tethers k of
 * E (1/m_i + 1/sqrt(m_i m_j)) (62.6 rad/s exact, 71.6 the bound, for the reference case).
 * 0 with damping: the splitting does not apply (the integrator then uses DOPRI5). */
double model_split_frequency(const double *v)
{
    if (v[VR_damping] != 0.0) return 0.0;
    double most = 0.0;
    for (int i = 0; i < N_BODIES; i++) {
        double sum = 0.0;
        for (int k = 0; k < N_TETHERS; k++) {
            const int a = TETHER[k][0], b = TETHER[k][1];
            if (a != i && b != i) continue;
            const double mi = mass_of(v, i), mj = mass_of(v, a == i ? b : a);
            sum += v[VR_stiffness] * (1.0 / mi + 1.0 / sqrt(mi * mj));
        }
        if (sum > most) most = sum;
    }
    return sqrt(most);
}

#endif
