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

#endif
