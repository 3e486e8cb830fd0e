/* The dependency analysis of a model (compiled by the build as C++, with the FMU's
 * sources/ on the include path; never part of an FMU): model.c a third time, with
 * real_t = Traced (dependency_scalar.hpp), behind one C function that spintether_fmu.build
 * calls at each point of the model's branch regions. */
#define MODEL_DEPENDENCY_TRACE 1
#define _Static_assert static_assert
#include "model.c"

#include <string.h>

/* Evaluate derivatives and outputs at `values` (all N_VARS variables, as the FMU holds them
 * at `time`), with known j (value reference known_vr[j]) in the sets as number j. On return
 * depends[i * n_known + j] is 1 if unknown i (value reference unknown_vr[i]) depends on
 * known j. Unknowns listed in `by_comparison` (Integer outputs: piecewise constant, their
 * value follows from comparisons only) depend on every known that a comparison or RE() saw
 * while the outputs were computed. Returns the model's status (MODEL_OK, ...) with its
 * message, or -1 for arguments out of range. */
extern "C" __attribute__((visibility("default"))) int
spintether_trace(double time, const double *values, int n_known, const int *known_vr,
                 int n_unknown, const int *unknown_vr, const int *by_comparison,
                 unsigned char *depends, char *message, int message_size)
{
    if (n_known < 0 || n_known > TRACED_MAX_KNOWNS || n_unknown < 0) return -1;
    static Traced v[N_VARS];
    for (int k = 0; k < N_VARS; k++) v[k] = Traced(values[k]);
    for (int j = 0; j < n_known; j++) {
        if (known_vr[j] < 0 || known_vr[j] >= N_VARS) return -1;
        v[known_vr[j]].on.set((size_t)j);
    }
    ModelDiag diag;
    diag.status = MODEL_OK;
    diag.message[0] = '\0';
    int status = MODEL_FN(derivatives)(time, v, &diag);
    traced_compared.reset();
    if (status == MODEL_OK) status = MODEL_FN(outputs)(time, v, &diag);
    if (message_size > 0) {
        strncpy(message, diag.message, (size_t)message_size - 1);
        message[message_size - 1] = '\0';
    }
    if (status != MODEL_OK) return status;
    for (int i = 0; i < n_unknown; i++) {
        if (unknown_vr[i] < 0 || unknown_vr[i] >= N_VARS) return -1;
        const TracedSet on = by_comparison[i] ? v[unknown_vr[i]].on | traced_compared
                                              : v[unknown_vr[i]].on;
        for (int j = 0; j < n_known; j++)
            depends[(size_t)i * (size_t)n_known + (size_t)j] = on.test((size_t)j) ? 1 : 0;
    }
    return MODEL_OK;
}
