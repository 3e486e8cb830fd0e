/* The scalar type that model physics is written in.
 *
 * model.c is compiled twice into the FMU: with real_t = double, and (MODEL_COMPLEX_STEP
 * defined, see model_cplx.c) with real_t = double complex, which gives exact Jacobians by
 * complex-step differentiation. The build compiles it a third time, as C++ with
 * MODEL_DEPENDENCY_TRACE defined (dependency_trace.cpp; not part of the FMU): real_t is then
 * a value with the set of knowns it depends on, which gives the ModelStructure
 * dependencies. Everything here works for all three. MODEL_REAL_ONLY is 1 in the double
 * build only: the double-only functions (model_initialize, model_event_indicators) are
 * written inside #if MODEL_REAL_ONLY. */
#ifndef SPINTETHER_SCALAR_H
#define SPINTETHER_SCALAR_H

#if defined(MODEL_DEPENDENCY_TRACE)
#include "dependency_scalar.hpp"    /* C++: real_t, RE, IM, MODEL_FN(name) = name##_trace */
#define MODEL_REAL_ONLY 0
#elif defined(MODEL_COMPLEX_STEP)
#include <complex.h>
#include <tgmath.h>
typedef double complex real_t;
#define MODEL_FN(name) name##_cplx
#define RE(x) creal(x)
#define IM(x) cimag(x)
#define MODEL_REAL_ONLY 0
#else
#include <tgmath.h>
typedef double real_t;
#define MODEL_FN(name) name##_real
#define RE(x) (x)
#define IM(x) (0.0)
#define MODEL_REAL_ONLY 1
#endif

/* Functions that are not complex-analytic or not type-generic in <tgmath.h>: each keeps
 * the real part exact and carries the first derivative in the imaginary part. */
static inline real_t abs_s(real_t x) { return RE(x) < 0.0 ? -x : x; }
static inline real_t max_s(real_t a, real_t b) { return RE(a) >= RE(b) ? a : b; }
static inline real_t min_s(real_t a, real_t b) { return RE(a) <= RE(b) ? a : b; }

static inline real_t atan2_s(real_t y, real_t x)
{
#ifdef MODEL_COMPLEX_STEP
    const double yr = creal(y), xr = creal(x);
    const double r2 = xr * xr + yr * yr;
    const double d = r2 > 0.0 ? (xr * cimag(y) - yr * cimag(x)) / r2 : 0.0;
    return atan2(yr, xr) + I * d;
#else
    return atan2(y, x);
#endif
}

static inline real_t asin_s(real_t x)
{
#ifdef MODEL_COMPLEX_STEP
    const double xr = creal(x);
    const double s = 1.0 - xr * xr;
    return asin(xr) + I * (s > 0.0 ? cimag(x) / sqrt(s) : 0.0);
#else
    return asin(x);
#endif
}

static inline real_t acos_s(real_t x)
{
#ifdef MODEL_COMPLEX_STEP
    const double xr = creal(x);
    const double s = 1.0 - xr * xr;
    return acos(xr) - I * (s > 0.0 ? cimag(x) / sqrt(s) : 0.0);
#else
    return acos(x);
#endif
}

/* x modulo 2 pi into [0, 2 pi), derivative 1 */
static inline real_t wrap_2pi_s(real_t x)
{
    const double two_pi = 6.283185307179586476925287;
    return x - two_pi * floor(RE(x) / two_pi);
}

/* x into (-pi, pi], derivative 1 */
static inline real_t wrap_pi_s(real_t x)
{
    const double pi = 3.141592653589793238462643;
    const double two_pi = 2.0 * pi;
    real_t y = x - two_pi * floor((RE(x) + pi) / two_pi);
    if (RE(y) <= -pi) y += two_pi;
    return y;
}

static inline int is_finite_s(real_t x)
{
#ifdef MODEL_COMPLEX_STEP
    return isfinite(creal(x)) && isfinite(cimag(x));
#else
    return isfinite(x);
#endif
}

#endif
