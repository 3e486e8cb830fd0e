/* Forced, damped harmonic oscillator: a test model with known solutions. */
#include "model_api.h"

int MODEL_FN(derivatives)(double time, real_t *v, ModelDiag *diag)
{
    (void)time;
    const real_t w = v[VR_omega];
    if (RE(abs_s(v[VR_x])) > RE(v[VR_x_limit]))
        return model_fail(diag, MODEL_DISCARD, "|x| = %g exceeds x_limit = %g",
                          RE(abs_s(v[VR_x])), RE(v[VR_x_limit]));
    v[VR_der_x] = v[VR_v];
    v[VR_der_v] = -w * w * v[VR_x] - 2.0 * v[VR_zeta] * w * v[VR_v] + v[VR_u];
    return MODEL_OK;
}

int MODEL_FN(outputs)(double time, real_t *v, ModelDiag *diag)
{
    (void)time;
    (void)diag;
    const real_t w = v[VR_omega];
    v[VR_energy] = 0.5 * (v[VR_v] * v[VR_v] + w * w * v[VR_x] * v[VR_x]);
    v[VR_x_out] = v[VR_x];
    return MODEL_OK;
}

#if MODEL_REAL_ONLY
int model_initialize(double time, double *v, ModelDiag *diag)
{
    (void)time; (void)v; (void)diag;
    return MODEL_OK;
}

int model_event_indicators(double time, const double *v, double *z, ModelDiag *diag)
{
    (void)time; (void)diag;
    z[0] = v[VR_x] - v[VR_x_event];
    return MODEL_OK;
}
#endif
