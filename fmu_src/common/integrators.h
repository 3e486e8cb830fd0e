/* Co-Simulation integrators on a plain ODE x' = f(t, x): adaptive, with local error control,
 * or with fixed steps (no error control: the result is a smooth function of the start point
 * and the parameters, for finite-difference sensitivities). */
#ifndef SPINTETHER_INTEGRATORS_H
#define SPINTETHER_INTEGRATORS_H

#include <math.h>
#include <stddef.h>

/* Right-hand side; returns MODEL_OK, MODEL_DISCARD (outside the model's domain: the
 * integrator retries with a smaller step) or MODEL_ERROR. */
typedef int (*OdeRhs)(void *context, double t, const double *x, double *dxdt);

/* Normalized Taylor coefficients of the solution through (t, x): jet[i * ODE_TAYLOR_STRIDE
 * + k] = x_i^(k)(t)/k!, k = 0..order (jet[i * ODE_TAYLOR_STRIDE] = x_i on entry); work
 * holds taylor_nodes * ODE_TAYLOR_STRIDE doubles. Returns a model status like OdeRhs. */
typedef int (*OdeTaylor)(void *context, double t, const double *x, int order, double *jet,
                         double *work);

/* An exactly solvable part of a split Hamiltonian system (splitting methods): the change dx
 * of x over [t, t + h] under that part's flow alone (an increment, so that the integrator
 * can sum the many small changes without rounding drift). Returns a model status like
 * OdeRhs. */
typedef int (*OdeFlow)(void *context, double t, double h, const double *x, double *dx);

/* Values of the cs_integrator parameter. */
typedef enum { ODE_DOPRI5 = 0, ODE_GBS = 1, ODE_TAYLOR = 2, ODE_SPLITTING = 3 } OdeMethod;

enum { ODE_TAYLOR_MAX_ORDER = 32, ODE_TAYLOR_STRIDE = ODE_TAYLOR_MAX_ORDER + 1 };

/* The generated Taylor recurrences (<model>_taylor.h) are the Taylor integrator's hot loop.
 * Where the compiler can pick a version at load time (GCC 11+ on x86-64 Linux with glibc:
 * an ifunc) they are built for x86-64-v4 (AVX-512) and x86-64-v3 (AVX2) besides the baseline,
 * and the loader takes the widest the CPU has: the FMU stays portable. The versions do the
 * same operations in the same order (no reassociation, and no FMA contraction under
 * -std=c11), so their results are the same bit for bit. On an AVX-512 CPU: 1.17-1.20x on
 * TwoBarTether's runs, 1.06-1.11x on the other models'. Compiling with -DODE_TAYLOR_CLONES=
 * builds the baseline alone. */
/* sin and cos of one value (an angle's coefficient 0 in the recurrences): the argument is
 * passed by value, read once, so the compiler makes the two calls one sincos (read from an
 * array after a store to another, it would be read twice: the arrays may alias). */
static inline void ode_sin_cos(double angle, double *s, double *c)
{
    *s = sin(angle);
    *c = cos(angle);
}

#ifndef ODE_TAYLOR_CLONES
#if defined(__linux__)
#include <features.h>
#endif
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 11 && defined(__x86_64__) && \
    defined(__GLIBC__)
#define ODE_TAYLOR_CLONES \
    __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define ODE_TAYLOR_CLONES
#endif
#endif

typedef struct OdeSystem {
    int n;
    OdeRhs rhs;
    void *context;
    const double *scale;       /* per-state error scale (the states' nominals) */
    OdeTaylor taylor;          /* NULL: the model has no Taylor coefficients */
    int taylor_nodes;          /* size of the Taylor workspace, in coefficient arrays */
    OdeFlow drift, kick;       /* NULL: the model has no splitting (H = T + U: the free
                                  motion, exact, and the kick of the forces, exact) */
    double frequency;          /* splitting: a bound of the fastest frequency [1/time] */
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
    long rhs_limit;            /* > 0: fixed steps whose right-hand sides would take
                                  OdeStats.n_rhs past it are refused up front */
    double h_fixed;            /* > 0: equal steps of at most h_fixed that divide [t0, t1],
                                  no error control (rtol, h_max unused) */
    int columns;               /* GBS with fixed steps: extrapolation columns (order 2k) */
} OdeSettings;

enum { ODE_GBS_MAX_COLUMNS = 9 };

enum { ODE_OK = 0, ODE_DISCARD = 1, ODE_ERROR = 2 };

/* Workspace size in doubles for n states (and a Taylor workspace of taylor_nodes arrays). */
size_t ode_work_size(int n, int taylor_nodes);

/* The order of the Taylor method at relative tolerance rtol. */
int ode_taylor_order(double rtol);

/* The step of the splitting method at relative tolerance rtol, for a system whose fastest
 * frequency is at most `frequency`. */
double ode_splitting_step(double rtol, double frequency);

/* Integrate x from t0 to t1 (t1 > t0), x overwritten. On failure x and *t_reached hold the
 * last accepted point; message says why. */
int ode_integrate(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats,
                  double t0, double t1, double *x, double *work, double *t_reached,
                  char *message, size_t message_size);

#endif
