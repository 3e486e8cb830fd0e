/* TetheredFormation: the initial state (README.md, "Initial state").
 *
 * The formation starts as a rigid body at half-cone angle Phi0 = Phi + tilt0, spinning at
 * spin_rate about its symmetry axis relative to the orbit frame; the frame rate w and a
 * cross-track offset of the centre of mass balance the formation's own gravity gradient,
 * and (pretension_fraction > 0) the tethers are stretched so that they carry the tensions
 * that keep the rigid motion rigid. The forces are those of the dynamics (model.c), through
 * formation_free_acceleration and formation_gravity_difference. Double precision only. */
#include "formation.h"
#include "linalg.h"
#include "vec3.h"

/* The formation moving as a rigid body. */
typedef struct Rigid {
    double d[N_BODIES][3];     /* positions relative to the centre of mass, orbit frame */
    double m[N_BODIES], M;
    double axes[3][3];         /* b1, b2 (symmetry axis), b3 in the orbit frame */
    double spin[3];            /* angular velocity relative to the orbit frame */
    double p2;                 /* cross-track offset of the centre of mass */
} Rigid;

/* Nominal body-frame positions (b2 from e1 toward e2), spec formation.md. */
static void body_frame_positions(double L, double D, double b[N_BODIES][3])
{
    const double s3 = sqrt(3.0);
    const double pos[N_BODIES][3] = {{0.0, -L / 2, 0.0}, {0.0, L / 2, 0.0},
                                     {-D / 2, 0.0, D / (2 * s3)}, {0.0, 0.0, -D / s3},
                                     {D / 2, 0.0, D / (2 * s3)}};
    for (int i = 0; i < N_BODIES; i++)
        for (int a = 0; a < 3; a++) b[i][a] = pos[i][a];
}

/* The rigid formation at half-cone angle Phi0: b1 = c1, b2 = cos Phi0 c2 + sin Phi0 c3. */
static void rigid_layout(const double *v, Rigid *f)
{
    const double phi0 = v[VR_half_cone_angle] + v[VR_tilt0];
    const double axes[3][3] = {{1.0, 0.0, 0.0}, {0.0, cos(phi0), sin(phi0)},
                               {0.0, -sin(phi0), cos(phi0)}};
    double b[N_BODIES][3];
    body_frame_positions(v[VR_length_L], v[VR_side_D], b);
    f->M = 0.0;
    for (int i = 0; i < N_BODIES; i++) {
        f->m[i] = mass_of(v, i);
        f->M += f->m[i];
        for (int a = 0; a < 3; a++)
            f->d[i][a] = b[i][0] * axes[0][a] + b[i][1] * axes[1][a] + b[i][2] * axes[2][a];
    }
    for (int j = 0; j < 3; j++)
        for (int a = 0; a < 3; a++) f->axes[j][a] = axes[j][a];
    for (int a = 0; a < 3; a++) f->spin[a] = v[VR_spin_rate] * axes[1][a];
    f->p2 = 0.0;
}

/* Centre of mass on a circle of radius r: the frame rate w (returned in *w) for which the
 * radial gravity balances, and the cross-track offset p2 for the small cross-track force. */
static int balance_orbit(const double *v, Rigid *f, double *w, ModelDiag *diag)
{
    const double r = v[VR_orbit_radius], wc = v[VR_omega_c];
    *w = wc;
    for (int iter = 0; iter < 4; iter++) {
        double F2 = 0.0, F3 = 0.0;
        for (int i = 0; i < N_BODIES; i++) {
            const double x[3] = {f->d[i][0], f->p2 + f->d[i][1], f->d[i][2]};
            double g[3];
            if (formation_gravity_difference(x, r, g) != MODEL_OK)
                return model_fail(diag, MODEL_ERROR, "the initial position of body %s "
                                  "(%g, %g, %g) m from the reference point is at the Earth's "
                                  "centre (orbit_radius = %g m)", BODY_NAME[i], x[0], x[1],
                                  x[2], r);
            F2 += f->m[i] * g[1];
            F3 += f->m[i] * g[2];
        }
        f->p2 += F2 / (f->M * wc * wc);
        *w = sqrt(wc * wc + F3 / (f->M * r));
    }
    return MODEL_OK;
}

/* The 15 x 9 equilibrium matrix A of the tethers (column k: +e_k on the tether's first
 * body, -e_k on its second: A T is the tether force on every body; -A^T u is the stretch
 * of every tether for small displacements u). */
static void equilibrium_matrix(double e[N_TETHERS][3], double A[3 * N_BODIES][N_TETHERS])
{
    for (int row = 0; row < 3 * N_BODIES; row++)
        for (int k = 0; k < N_TETHERS; k++) A[row][k] = 0.0;
    for (int k = 0; k < N_TETHERS; k++)
        for (int a = 0; a < 3; a++) {
            A[3 * TETHER[k][0] + a][k] = e[k][a];
            A[3 * TETHER[k][1] + a][k] = -e[k][a];
        }
}

/* Solves (A^T A) z = y in place (y becomes z); 0, or -1 if A^T A is singular. */
static int solve_gram(double A[3 * N_BODIES][N_TETHERS], double y[N_TETHERS])
{
    double N[N_TETHERS * N_TETHERS];
    for (int k = 0; k < N_TETHERS; k++)
        for (int l = 0; l < N_TETHERS; l++) {
            double s = 0.0;
            for (int row = 0; row < 3 * N_BODIES; row++) s += A[row][k] * A[row][l];
            N[k * N_TETHERS + l] = s;
        }
    return lu_solve_s(N_TETHERS, N, y, 1e-12);
}

/* Tensions that keep the rigid motion rigid: formation at CM-relative positions d, centre
 * of mass at p2 c2, spinning at `spin` relative to the frame. Its rigid-body accelerations
 * follow from the total force and the torque about the centre of mass; the tethers supply
 * the rest (least squares on the 15 x 9 statically determinate system). */
static int rigid_motion_tensions(const double *v, double d[N_BODIES][3], double p2,
                                 const double spin[3], double A[3 * N_BODIES][N_TETHERS],
                                 double T[N_TETHERS], ModelDiag *diag)
{
    double rho[N_BODIES][3], vel[N_BODIES][3], f[N_BODIES][3], m[N_BODIES], M = 0.0;
    double F[3] = {0.0, 0.0, 0.0}, tau[3] = {0.0, 0.0, 0.0}, Icm[9] = {0.0};
    for (int i = 0; i < N_BODIES; i++) {
        m[i] = mass_of(v, i);
        M += m[i];
        for (int a = 0; a < 3; a++) rho[i][a] = d[i][a] + (a == 1 ? p2 : 0.0);
        cross3(spin, d[i], vel[i]);
        if (formation_free_acceleration(v, rho[i], vel[i], f[i]) != MODEL_OK)
            return model_fail(diag, MODEL_ERROR, "the initial position of body %s is at the "
                              "Earth's centre", BODY_NAME[i]);
    }
    for (int i = 0; i < N_BODIES; i++) {
        double t[3];
        cross3(d[i], f[i], t);
        const double dd = dot3(d[i], d[i]);
        for (int a = 0; a < 3; a++) {
            F[a] += m[i] * f[i][a] / M;
            tau[a] += m[i] * t[a];
            for (int c = 0; c < 3; c++)
                Icm[3 * a + c] += m[i] * ((a == c ? dd : 0.0) - d[i][a] * d[i][c]);
        }
    }
    double Iw[3], gyro[3], alpha[3];
    for (int a = 0; a < 3; a++)
        Iw[a] = Icm[3 * a] * spin[0] + Icm[3 * a + 1] * spin[1] + Icm[3 * a + 2] * spin[2];
    cross3(spin, Iw, gyro);
    for (int a = 0; a < 3; a++) alpha[a] = tau[a] - gyro[a];
    if (lu_solve_s(3, Icm, alpha, 1e-12) != 0)
        return model_fail(diag, MODEL_ERROR, "the formation's inertia about its centre of "
                          "mass is singular (length_L = %g m, side_D = %g m)",
                          v[VR_length_L], v[VR_side_D]);
    double need[3 * N_BODIES], e[N_TETHERS][3];
    for (int i = 0; i < N_BODIES; i++) {
        double ad[3], wd[3], wwd[3];
        cross3(alpha, d[i], ad);
        cross3(spin, d[i], wd);
        cross3(spin, wd, wwd);
        for (int a = 0; a < 3; a++)          /* tether force = m (acceleration - free) */
            need[3 * i + a] = m[i] * (F[a] + ad[a] + wwd[a] - f[i][a]);
    }
    for (int k = 0; k < N_TETHERS; k++) {
        for (int a = 0; a < 3; a++) e[k][a] = d[TETHER[k][1]][a] - d[TETHER[k][0]][a];
        normalize3(e[k]);
    }
    equilibrium_matrix(e, A);
    for (int k = 0; k < N_TETHERS; k++) {
        T[k] = 0.0;
        for (int row = 0; row < 3 * N_BODIES; row++) T[k] += A[row][k] * need[row];
    }
    if (solve_gram(A, T) != 0)
        return model_fail(diag, MODEL_ERROR, "the tether statics are singular for this "
                          "geometry (length_L = %g m, side_D = %g m)", v[VR_length_L],
                          v[VR_side_D]);
    return MODEL_OK;
}

/* d turned by angle about the unit vector k (Rodrigues) */
static void rotate_about(double d[N_BODIES][3], const double k[3], double angle,
                         double out[N_BODIES][3])
{
    const double c = cos(angle), s = sin(angle);
    for (int i = 0; i < N_BODIES; i++) {
        double kd[3];
        cross3(k, d[i], kd);
        const double kk = dot3(k, d[i]);
        for (int a = 0; a < 3; a++)
            out[i][a] = c * d[i][a] + s * kd[a] + (1.0 - c) * kk * k[a];
    }
}

/* Pre-tension: stretch delta = frac T/E and its rate frac T'/E (T' from the motion a moment
 * before and after, so that no axial oscillation starts), none where the motion would need
 * a push; displacements u = -A (A^T A)^-1 delta of least norm, moved back to the centre of
 * mass. Changes f->d and sets the velocities relative to the frame. */
static int pretension(const double *v, double frac, Rigid *f, double vel[N_BODIES][3],
                      ModelDiag *diag)
{
    double A[3 * N_BODIES][N_TETHERS], T[N_TETHERS], Tp[N_TETHERS], Tm[N_TETHERS];
    double dp[N_BODIES][3], dm[N_BODIES][3], Ap[3 * N_BODIES][N_TETHERS];
    const double spin_rate = v[VR_spin_rate];
    const double dt = 1e-3 / (fabs(spin_rate) + v[VR_omega_c]);
    rotate_about(f->d, f->axes[1], spin_rate * dt, dp);
    rotate_about(f->d, f->axes[1], -spin_rate * dt, dm);
    int status = rigid_motion_tensions(v, dp, f->p2, f->spin, Ap, Tp, diag);
    if (status == MODEL_OK) status = rigid_motion_tensions(v, dm, f->p2, f->spin, Ap, Tm, diag);
    if (status == MODEL_OK) status = rigid_motion_tensions(v, f->d, f->p2, f->spin, A, T, diag);
    if (status != MODEL_OK) return status;
    double z[N_TETHERS], zd[N_TETHERS];
    for (int k = 0; k < N_TETHERS; k++) {
        const int taut = T[k] > 0.0;
        z[k] = taut ? frac * T[k] / v[VR_stiffness] : 0.0;
        zd[k] = taut ? frac * (Tp[k] - Tm[k]) / (2.0 * dt * v[VR_stiffness]) : 0.0;
    }
    if (solve_gram(A, z) != 0 || solve_gram(A, zd) != 0)
        return model_fail(diag, MODEL_ERROR, "singular tether compatibility matrix");
    double u[3 * N_BODIES], ud[3 * N_BODIES], shift[3] = {0.0}, shiftd[3] = {0.0};
    for (int row = 0; row < 3 * N_BODIES; row++) {
        u[row] = ud[row] = 0.0;
        for (int k = 0; k < N_TETHERS; k++) {
            u[row] -= A[row][k] * z[k];
            ud[row] -= A[row][k] * zd[k];
        }
    }
    for (int i = 0; i < N_BODIES; i++)
        for (int a = 0; a < 3; a++) {
            shift[a] += f->m[i] * u[3 * i + a] / f->M;
            shiftd[a] += f->m[i] * ud[3 * i + a] / f->M;
        }
    for (int i = 0; i < N_BODIES; i++) {
        for (int a = 0; a < 3; a++) f->d[i][a] += u[3 * i + a] - shift[a];
        cross3(f->spin, f->d[i], vel[i]);
        for (int a = 0; a < 3; a++) vel[i][a] += ud[3 * i + a] - shiftd[a];
    }
    return MODEL_OK;
}

int formation_initial_state(double *v, ModelDiag *diag)
{
    Rigid f;
    rigid_layout(v, &f);
    double w;
    int status = balance_orbit(v, &f, &w, diag);
    if (status != MODEL_OK) return status;
    v[VR_orbit_rate] = w;
    double vel[N_BODIES][3];
    for (int i = 0; i < N_BODIES; i++) cross3(f.spin, f.d[i], vel[i]);
    const double frac = v[VR_pretension_fraction];
    if (frac > 0.0) {
        status = pretension(v, frac, &f, vel, diag);
        if (status != MODEL_OK) return status;
    }
    for (int i = 0; i < N_BODIES; i++)
        for (int a = 0; a < 3; a++) {
            v[VR_r_e1_1 + 3 * i + a] = f.d[i][a] + (a == 1 ? f.p2 : 0.0);
            v[VR_v_e1_1 + 3 * i + a] = vel[i][a];
        }
    return MODEL_OK;
}
