/* The initial-state solver of TetheredFormation (fmu_src/formation/initial_state.c) on its
 * own, linked with the model's dynamics from an FMU's sources/: it places the default
 * formation, and it reports, through ModelDiag, a geometry it cannot place (a body at the
 * Earth's centre) instead of going on with the failed gravity evaluation.
 *
 * usage: formation_initial_state           prints "default <status> <orbit_rate>" and
 *                                          "centre <status> <message>"                  */
#include <stdio.h>

#define FMI_LAYER_TABLES 1
#include "formation.h"

int main(void)
{
    double v[N_VARS];
    ModelDiag diag = {MODEL_OK, ""};
    for (int k = 0; k < N_VARS; k++) v[k] = VAR_INFO[k].start;
    int status = model_initialize(0.0, v, &diag);
    printf("default %d %.17g\n", status, v[VR_orbit_rate]);
    /* model_initialize refuses a formation larger than its orbit before the solver runs:
     * call the solver itself, with the orbit radius shrunk to half the formation's length
     * (the end body e2, near nadir, then sits at the Earth's centre) */
    v[VR_orbit_radius] = 0.5 * v[VR_length_L];
    diag.status = MODEL_OK;
    diag.message[0] = '\0';
    status = formation_initial_state(v, &diag);
    printf("centre %d %s\n", status, diag.message);
    return 0;
}
