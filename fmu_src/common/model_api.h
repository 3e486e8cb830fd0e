/* What the FMI layer expects from a model (see fmu_src/README.md). */
#ifndef SPINTETHER_MODEL_API_H
#define SPINTETHER_MODEL_API_H

#include <stdarg.h>
#include <stdio.h>

#ifndef MODEL_DEPENDENCY_TRACE
#include <complex.h>
#endif

#include "scalar.h"
#include "config.h"
#include "constants.h"    /* MU_EARTH, ...: generated from common/constants.toml */

enum { MODEL_OK = 0, MODEL_DISCARD = 1, MODEL_ERROR = 2 };

typedef struct ModelDiag {
    int status;
    char message[512];
} ModelDiag;

/* Record why a model function fails; returns status so that `return model_fail(...)` works. */
static inline int model_fail(ModelDiag *diag, int status, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static inline int model_fail(ModelDiag *diag, int status, const char *format, ...)
{
    if (diag) {
        va_list args;
        va_start(args, format);
        vsnprintf(diag->message, sizeof diag->message, format, args);
        va_end(args);
        diag->status = status;
    }
    return status;
}

#ifndef MODEL_DEPENDENCY_TRACE
/* Generic over real_t: defined twice, as *_real and *_cplx (and, in the build's dependency
 * analysis only, as *_trace). */
int derivatives_real(double time, double *v, ModelDiag *diag);
int outputs_real(double time, double *v, ModelDiag *diag);
int derivatives_cplx(double time, double complex *v, ModelDiag *diag);
int outputs_cplx(double time, double complex *v, ModelDiag *diag);

/* double only (write them inside #if MODEL_REAL_ONLY). */
int model_initialize(double time, double *v, ModelDiag *diag);
int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag);
#endif

#if CS_HAS_TAYLOR
/* Models with generated Taylor coefficients (cs_integrators has "taylor"): the normalized
 * coefficients of the states at (time, states in v) up to order, jet[i * ODE_TAYLOR_STRIDE
 * + k] (integrators.h), in a workspace of model_taylor_nodes coefficient arrays. */
int model_taylor(double time, const double *v, int order, double *jet, double *work,
                 ModelDiag *diag);
extern const int model_taylor_nodes;
#endif

#if CS_HAS_SPLITTING
/* Models with a splitting H = T + U into exact flows (cs_integrators has "splitting"): the
 * change dx of the states x (positions, then velocities) over a time h (of either sign)
 * under the free motion (drift) and under the forces alone (kick); a bound of the fastest
 * frequency. */
int model_drift(double time, double h, const double *x, double *dx, const double *v,
                ModelDiag *diag);
int model_kick(double time, double h, const double *x, double *dx, const double *v,
               ModelDiag *diag);
double model_split_frequency(const double *v);
#endif

#endif
