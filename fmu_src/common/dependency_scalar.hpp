/* real_t of the dependency analysis (C++, included by scalar.h when MODEL_DEPENDENCY_TRACE
 * is defined; compiled by the build only, never part of an FMU).
 *
 * A Traced is a value and the set of knowns (states and inputs, numbered by the caller)
 * that it depends on. Every operation and function computes the value as the double build
 * does and unites the sets of its operands: the set of a result is its data dependence, a
 * structural property (x * 0.0 still depends on x). RE(x) returns the value, so every
 * branch of the model follows the actual point, as in the double build: one evaluation
 * gives the dependencies of the branch region the point is in, and the build unites the
 * evaluations at points covering the model's regions. IM(x), the derivative part in the
 * complex build, is here 1 if x depends on any known (the code that skips work on
 * "IM(x) == 0" then never drops a dependence). RE and every comparison also record the
 * sets they see (traced_compared): values computed through comparisons only (Integer
 * outputs) take those as their dependencies. */
#ifndef SPINTETHER_DEPENDENCY_SCALAR_HPP
#define SPINTETHER_DEPENDENCY_SCALAR_HPP

#ifndef __cplusplus
#error "dependency_scalar.hpp is C++: the build compiles model.c as C++ for the dependency trace"
#endif

#include <bitset>
#include <math.h>

#define TRACED_MAX_KNOWNS 1024

typedef std::bitset<TRACED_MAX_KNOWNS> TracedSet;

/* the sets seen by comparisons and RE since the caller last cleared it */
static TracedSet traced_compared;

struct Traced {
    double v;
    TracedSet on;
    Traced() : v(0.0) {}
    Traced(double x) : v(x) {}   /* implicit: constants depend on nothing */
    Traced(double x, const TracedSet &s) : v(x), on(s) {}
    Traced &operator+=(const Traced &b) { v += b.v; on |= b.on; return *this; }
    Traced &operator-=(const Traced &b) { v -= b.v; on |= b.on; return *this; }
    Traced &operator*=(const Traced &b) { v *= b.v; on |= b.on; return *this; }
    Traced &operator/=(const Traced &b) { v /= b.v; on |= b.on; return *this; }
};

typedef Traced real_t;
#define MODEL_FN(name) name##_trace

static inline double traced_re(const Traced &x) { traced_compared |= x.on; return x.v; }
static inline double traced_re(double x) { return x; }
static inline double traced_im(const Traced &x) { return x.on.any() ? 1.0 : 0.0; }
static inline double traced_im(double) { return 0.0; }
#define RE(x) traced_re(x)
#define IM(x) traced_im(x)

static inline Traced operator+(const Traced &a) { return a; }
static inline Traced operator-(const Traced &a) { return Traced(-a.v, a.on); }
#define TRACED_BINARY(op)                                                               \
    static inline Traced operator op(const Traced &a, const Traced &b)                  \
    {                                                                                   \
        return Traced(a.v op b.v, a.on | b.on);                                         \
    }
TRACED_BINARY(+)
TRACED_BINARY(-)
TRACED_BINARY(*)
TRACED_BINARY(/)
#undef TRACED_BINARY

/* comparisons compare values (the branch of the point) and record what they saw */
#define TRACED_COMPARE(op)                                                              \
    static inline bool operator op(const Traced &a, const Traced &b)                    \
    {                                                                                   \
        traced_compared |= a.on | b.on;                                                 \
        return a.v op b.v;                                                              \
    }
TRACED_COMPARE(<)
TRACED_COMPARE(>)
TRACED_COMPARE(<=)
TRACED_COMPARE(>=)
TRACED_COMPARE(==)
TRACED_COMPARE(!=)
#undef TRACED_COMPARE

#define TRACED_UNARY(f)                                                                 \
    static inline Traced f(const Traced &x) { return Traced(::f(x.v), x.on); }
TRACED_UNARY(sin)
TRACED_UNARY(cos)
TRACED_UNARY(tan)
TRACED_UNARY(asin)
TRACED_UNARY(acos)
TRACED_UNARY(atan)
TRACED_UNARY(sinh)
TRACED_UNARY(cosh)
TRACED_UNARY(tanh)
TRACED_UNARY(exp)
TRACED_UNARY(log)
TRACED_UNARY(sqrt)
TRACED_UNARY(cbrt)
#undef TRACED_UNARY

static inline Traced atan2(const Traced &y, const Traced &x)
{
    return Traced(::atan2(y.v, x.v), y.on | x.on);
}

static inline Traced pow(const Traced &x, const Traced &y)
{
    return Traced(::pow(x.v, y.v), x.on | y.on);
}

static inline bool isfinite(const Traced &x) { return std::isfinite(x.v); }

#endif
