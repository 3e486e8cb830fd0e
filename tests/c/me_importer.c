/* A minimal FMI 2.0 Model Exchange importer, independent of Python: loads an FMU's shared
 * library, runs the standard calling sequence and integrates with its own classical
 * Runge-Kutta 4 (fixed step), handling state events at step granularity.
 *
 * usage: me_importer LIB.so GUID NX NZ T_STOP N_STEPS [VR=VALUE ...]
 * (NX, NZ: numbers of states and event indicators, from modelDescription.xml)
 * prints: "t x0 x1 ..." at T_STOP, then "events N".                                   */

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s|%d|%s] ", name, (int)status, category);
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOAD(name) \
    name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }
#define CHECK(call) \
    do { fmi2Status s_ = (call); if (s_ > fmi2Warning) { \
        fprintf(stderr, "%s failed with %d\n", #call, (int)s_); return 3; } } while (0)

int main(int argc, char **argv)
{
    if (argc < 7) {
        fprintf(stderr, "usage: %s LIB.so GUID NX NZ T_STOP N_STEPS [VR=VALUE ...]\n", argv[0]);
        return 1;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2SetReal)
    LOAD(fmi2NewDiscreteStates) LOAD(fmi2EnterContinuousTimeMode) LOAD(fmi2EnterEventMode)
    LOAD(fmi2SetTime) LOAD(fmi2SetContinuousStates) LOAD(fmi2GetContinuousStates)
    LOAD(fmi2GetDerivatives) LOAD(fmi2GetEventIndicators) LOAD(fmi2CompletedIntegratorStep)
    LOAD(fmi2Terminate) LOAD(fmi2GetNominalsOfContinuousStates)

    const size_t nx = (size_t)atol(argv[3]), nz = (size_t)atol(argv[4]);
    const double t_stop = atof(argv[5]);
    const long n_steps = atol(argv[6]);
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("importer", fmi2ModelExchange, argv[2], "", &cb,
                                      fmi2False, fmi2False);
    if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 3; }
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, t_stop));
    CHECK(fmi2EnterInitializationMode(c));
    for (int k = 7; k < argc; k++) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[k], NULL, 10);
        const char *eq = strchr(argv[k], '=');
        if (!eq) { fprintf(stderr, "bad argument %s\n", argv[k]); return 1; }
        fmi2Real value = atof(eq + 1);
        CHECK(fmi2SetReal(c, &vr, 1, &value));
    }
    CHECK(fmi2ExitInitializationMode(c));
    fmi2EventInfo info;
    do { CHECK(fmi2NewDiscreteStates(c, &info)); } while (info.newDiscreteStatesNeeded);
    CHECK(fmi2EnterContinuousTimeMode(c));

    double *x = calloc(nx + 1, sizeof *x), *xs = calloc(nx + 1, sizeof *xs);
    double *k1 = calloc(nx + 1, sizeof *k1), *k2 = calloc(nx + 1, sizeof *k2);
    double *k3 = calloc(nx + 1, sizeof *k3), *k4 = calloc(nx + 1, sizeof *k4);
    double *z = calloc(nz + 1, sizeof *z), *z_prev = calloc(nz + 1, sizeof *z_prev);
    double *nominal = calloc(nx + 1, sizeof *nominal);
    CHECK(fmi2GetNominalsOfContinuousStates(c, nominal, nx));
    CHECK(fmi2GetContinuousStates(c, x, nx));
    if (nz) CHECK(fmi2GetEventIndicators(c, z_prev, nz));
    const double h = t_stop / (double)n_steps;
    double t = 0.0;
    long events = 0;
    for (long step = 0; step < n_steps; step++) {
        double *ks[4] = {k1, k2, k3, k4};
        const double cs[4] = {0.0, 0.5, 0.5, 1.0};
        for (int s = 0; s < 4; s++) {
            for (size_t i = 0; i < nx; i++)
                xs[i] = x[i] + (s == 0 ? 0.0 : cs[s] * h * ks[s - 1][i]);
            CHECK(fmi2SetTime(c, t + cs[s] * h));
            CHECK(fmi2SetContinuousStates(c, xs, nx));
            CHECK(fmi2GetDerivatives(c, ks[s], nx));
        }
        for (size_t i = 0; i < nx; i++)
            x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
        t = (step + 1 == n_steps) ? t_stop : t + h;
        CHECK(fmi2SetTime(c, t));
        CHECK(fmi2SetContinuousStates(c, x, nx));
        fmi2Boolean enter_event = fmi2False, terminate = fmi2False;
        CHECK(fmi2CompletedIntegratorStep(c, fmi2True, &enter_event, &terminate));
        int crossed = 0;
        if (nz) {
            CHECK(fmi2GetEventIndicators(c, z, nz));
            for (size_t k = 0; k < nz; k++)
                if ((z_prev[k] > 0) != (z[k] > 0)) crossed = 1;
            memcpy(z_prev, z, nz * sizeof *z);
        }
        if (enter_event || crossed) {
            events++;
            CHECK(fmi2EnterEventMode(c));
            do { CHECK(fmi2NewDiscreteStates(c, &info)); } while (info.newDiscreteStatesNeeded);
            CHECK(fmi2EnterContinuousTimeMode(c));
            if (info.valuesOfContinuousStatesChanged) CHECK(fmi2GetContinuousStates(c, x, nx));
        }
        if (terminate) break;
    }
    printf("%.17g", t);
    for (size_t i = 0; i < nx; i++) printf(" %.17g", x[i]);
    printf("\nevents %ld\n", events);
    CHECK(fmi2Terminate(c));
    fmi2FreeInstance(c);
    free(x); free(xs); free(k1); free(k2); free(k3); free(k4); free(z); free(z_prev);
    free(nominal);
    dlclose(lib);
    return 0;
}
