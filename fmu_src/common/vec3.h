/* 3-vectors of real_t (generic: the double, complex-step and dependency builds). */
#ifndef SPINTETHER_VEC3_H
#define SPINTETHER_VEC3_H

#include "scalar.h"

static inline real_t dot3(const real_t *a, const real_t *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* c = a x b (c must not alias a or b) */
static inline void cross3(const real_t *a, const real_t *b, real_t *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

/* a /= |a| */
static inline void normalize3(real_t *a)
{
    const real_t n = sqrt(dot3(a, a));
    for (int c = 0; c < 3; c++) a[c] /= n;
}

#endif
