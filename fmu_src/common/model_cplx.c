/* The model's physics a second time, with real_t = double complex: the complex-step
 * Jacobian used by fmi2GetDirectionalDerivative. */
#define MODEL_COMPLEX_STEP 1
#include "model.c"
