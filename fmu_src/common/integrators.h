/* Co-Simulation integrators on a plain ODE x' = f(t, x): adaptive, with local error control,
 * or with fixed steps (no error control: the result is a smooth function of the start point
 * and the parameters, for finite-difference sensitivities). */
#ifndef SPINTETHER_INTEGRATORS_H
#define SPINTETHER_INTEGRATORS_H

#include <stddef.h>

/* Right-hand side; returns MODEL_OK, MODEL_DISCARD (outside the model's domain: the
 * integrator retries with a smaller step) or MODEL_ERROR. */
typedef int (*OdeRhs)(void *context, double t, const double *x, double *dxdt);

typedef enum { ODE_DOPRI5 = 0, ODE_GBS = 2 } OdeMethod;

typedef struct OdeSystem {
    int n;
    OdeRhs rhs;
    void *context;
    const double *scale;       /* per-state error scale (the states' nominals) */
} OdeSystem;

/* Plain data (no pointers): part of the FMU state, so a restored FMU continues
 * bit-identically. */
typedef struct OdeStats {
    double h;                  /* step size to try next (0: choose one) */
    int order;                 /* extrapolation column to try next (GBS; 0: choose) */
    long n_steps, n_rejected, n_rhs;
} OdeStats;

typedef struct OdeSettings {
    OdeMethod method;
    double rtol;               /* error per step <= rtol * (|x| + scale) componentwise */
    double h_max;              /* 0: no limit */
    double h_min;              /* below this the step fails */
    long max_steps;            /* per call */
    double h_fixed;            /* > 0: equal steps of at most h_fixed that divide [t0, t1],
                                  no error control (rtol, h_max unused) */
    int columns;               /* GBS with fixed steps: extrapolation columns (order 2k) */
} OdeSettings;

enum { ODE_GBS_MAX_COLUMNS = 9 };

enum { ODE_OK = 0, ODE_DISCARD = 1, ODE_ERROR = 2 };

/* Workspace size in doubles for n states. */
size_t ode_work_size(int n);

/* Integrate x from t0 to t1 (t1 > t0), x overwritten. On failure x and *t_reached hold the
 * last accepted point; message says why. */
int ode_integrate(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats,
                  double t0, double t1, double *x, double *work, double *t_reached,
                  char *message, size_t message_size);

#endif
