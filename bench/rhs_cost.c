/* Benchmark 4: cost of one right-hand-side evaluation through the FMI 2.0 API, in C.
 *
 * usage: rhs_cost LIB.so GUID NX N_EVALS
 * prints: "rhs_ns <ns per fmi2SetContinuousStates + fmi2GetDerivatives>"
 *         "jac_column_ns <ns per fmi2GetDirectionalDerivative of all derivatives along one state>"
 * The states are perturbed every call so nothing can be cached.                       */

#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

static void quiet(fmi2ComponentEnvironment e, fmi2String n, fmi2Status s, fmi2String c,
                  fmi2String m, ...)
{
    (void)e; (void)n; (void)c;
    if (s > fmi2Warning) fprintf(stderr, "%s\n", m);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv)
{
    if (argc < 5) { fprintf(stderr, "usage: %s LIB.so GUID NX N_EVALS\n", argv[0]); return 1; }
    void *lib = dlopen(argv[1], RTLD_NOW);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2NewDiscreteStates) LOAD(fmi2EnterContinuousTimeMode)
    LOAD(fmi2GetContinuousStates) LOAD(fmi2SetContinuousStates) LOAD(fmi2GetDerivatives)
    LOAD(fmi2GetDirectionalDerivative) LOAD(fmi2FreeInstance)
    const size_t nx = (size_t)atol(argv[3]);
    const long n = atol(argv[4]);
    fmi2CallbackFunctions cb = {quiet, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("bench", fmi2ModelExchange, argv[2], "", &cb, 0, 0);
    if (!c) return 3;
    fmi2SetupExperiment(c, 0, 0, 0, 0, 0);
    fmi2EnterInitializationMode(c);
    if (fmi2ExitInitializationMode(c) != fmi2OK) return 3;
    fmi2EventInfo info;
    fmi2NewDiscreteStates(c, &info);
    fmi2EnterContinuousTimeMode(c);
    double *x0 = calloc(nx, sizeof *x0), *x = calloc(nx, sizeof *x), *dx = calloc(nx, sizeof *dx);
    fmi2GetContinuousStates(c, x0, nx);
    double sink = 0.0;
    double t0 = now();
    for (long k = 0; k < n; k++) {
        for (size_t i = 0; i < nx; i++) x[i] = x0[i] * (1.0 + 1e-9 * (double)(k & 7)) + 1e-9 * (double)(k & 3);
        if (fmi2SetContinuousStates(c, x, nx) != fmi2OK || fmi2GetDerivatives(c, dx, nx) != fmi2OK) return 4;
        sink += dx[0];
    }
    const double rhs = (now() - t0) / (double)n;
    /* value references of states and derivatives are passed by the caller's order:
       argv[5..] = state VRs then derivative VRs (optional) */
    double jac = 0.0;
    if (argc >= 5 + 2 * (int)nx) {
        fmi2ValueReference *svr = calloc(nx, sizeof *svr), *dvr = calloc(nx, sizeof *dvr);
        for (size_t i = 0; i < nx; i++) {
            svr[i] = (fmi2ValueReference)atol(argv[5 + i]);
            dvr[i] = (fmi2ValueReference)atol(argv[5 + nx + i]);
        }
        const double one = 1.0;
        const long m = n / 4 + 1;
        t0 = now();
        for (long k = 0; k < m; k++) {
            for (size_t i = 0; i < nx; i++) x[i] = x0[i] + 1e-9 * (double)(k & 7);
            fmi2SetContinuousStates(c, x, nx);
            if (fmi2GetDirectionalDerivative(c, dvr, nx, &svr[k % nx], 1, &one, dx) != fmi2OK) return 5;
            sink += dx[0];
        }
        jac = (now() - t0) / (double)m;
        free(svr);
        free(dvr);
    }
    printf("rhs_ns %.1f\njac_column_ns %.1f\nsink %g\n", rhs * 1e9, jac * 1e9, sink);
    fmi2FreeInstance(c);
    free(x0); free(x); free(dx);
    return 0;
}
