/* A model's generated Taylor recurrences (model_taylor of an FMU's sources/model.c) on
 * their own, at the model's start values, time 0.3:
 *
 * usage: taylor_jet ORDER     prints
 *   "status <s>"              model_initialize and model_taylor's status (0: MODEL_OK)
 *   "beyond <count>"          workspace entries of index >= ORDER that the call wrote: the
 *                             states' coefficient ORDER takes the nodes' up to ORDER - 1,
 *                             so a recurrence that goes further is wasted work
 *   "differ <count>"          coefficients 0..ORDER of the jet that differ (bit for bit)
 *                             from the same coefficients of a jet of ORDER + 5            */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define FMI_LAYER_TABLES 1
#include "model_api.h"
#include "integrators.h"

static const double SENTINEL = -1234.5678;

static int jet_of(const double *v, int order, double *jet, double *work)
{
    ModelDiag diag = {MODEL_OK, ""};
    for (int i = 0; i < N_STATES; i++) jet[i * ODE_TAYLOR_STRIDE] = v[STATE_VR[i]];
    return model_taylor(0.3, v, order, jet, work, &diag);
}

int main(int argc, char **argv)
{
    const int order = argc > 1 ? atoi(argv[1]) : 8;
    if (order < 0 || order + 5 > ODE_TAYLOR_MAX_ORDER) return 2;
    double v[N_VARS];
    ModelDiag diag = {MODEL_OK, ""};
    for (int k = 0; k < N_VARS; k++) v[k] = VAR_INFO[k].start;
    int status = model_initialize(0.0, v, &diag);
    const size_t entries = (size_t)model_taylor_nodes * ODE_TAYLOR_STRIDE;
    double *work = malloc(entries * sizeof *work);
    double *jet = calloc((size_t)N_STATES * ODE_TAYLOR_STRIDE, sizeof *jet);
    double *longer = calloc((size_t)N_STATES * ODE_TAYLOR_STRIDE, sizeof *longer);
    if (!work || !jet || !longer) return 2;
    for (size_t e = 0; e < entries; e++) work[e] = SENTINEL;
    status |= jet_of(v, order, jet, work);
    long beyond = 0;
    for (size_t e = 0; e < entries; e++)
        if ((int)(e % ODE_TAYLOR_STRIDE) >= order && memcmp(&work[e], &SENTINEL, sizeof SENTINEL))
            beyond++;
    status |= jet_of(v, order + 5, longer, work);
    long differ = 0;
    for (int i = 0; i < N_STATES; i++)
        for (int k = 0; k <= order; k++)
            if (memcmp(&jet[i * ODE_TAYLOR_STRIDE + k], &longer[i * ODE_TAYLOR_STRIDE + k],
                       sizeof(double)))
                differ++;
    printf("status %d\nbeyond %ld\ndiffer %ld\n", status, beyond, differ);
    free(work);
    free(jet);
    free(longer);
    return 0;
}
