/* TetheredFormation: what the dynamics (model.c) and the initial-state solver
 * (initial_state.c) share: the bodies, the tethers, and the double-precision entry points
 * into the dynamics that the solver evaluates (defined in model.c). */
#ifndef FORMATION_H
#define FORMATION_H

#include "model_api.h"

#define N_BODIES 5
#define N_TETHERS 9

enum { E1, E2, S1, S2, S3 };                 /* declaration order of the states */
static const int TETHER[N_TETHERS][2] = {    /* declaration order of the tensions */
    {S1, S2}, {S2, S3}, {S3, S1}, {E1, S1}, {E1, S2}, {E1, S3}, {E2, S1}, {E2, S2}, {E2, S3}};
static const char *const BODY_NAME[N_BODIES] = {"e1", "e2", "s1", "s2", "s3"};

static inline real_t mass_of(const real_t *v, int body)
{
    return body <= E2 ? v[VR_mass_end] : v[VR_mass_sat];
}

/* model.c, double build: the exact gravity difference g(R + rho) - g(R) with R = -r c3,
 * and the acceleration of a free body relative to the rotating frame (both MODEL_OK, or
 * MODEL_DISCARD at the Earth's centre). */
int formation_gravity_difference(const double rho[3], double r, double out[3]);
int formation_free_acceleration(const double *v, const double rho[3], const double vel[3],
                                double acc[3]);

/* initial_state.c: the initial positions and velocities (the states), from the parameters
 * and the calculated parameters omega_c, spin_rate and half_cone_angle already in v; sets
 * orbit_rate. MODEL_OK, or MODEL_ERROR with the reason in diag. */
int formation_initial_state(double *v, ModelDiag *diag);

#endif
