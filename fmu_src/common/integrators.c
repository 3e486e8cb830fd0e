/* Co-Simulation integrators: Dormand-Prince 5(4) with Hairer's PI step-size control,
 * Gragg-Bulirsch-Stoer extrapolation with order control (high order for smooth, non-stiff
 * problems at tight tolerances), the Taylor-series method on the model's generated Taylor
 * coefficients (each one also with fixed steps and no error control), and a symplectic
 * splitting method on the model's exact sub-flows (equal steps). */

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "integrators.h"

enum { MODEL_OK_ = 0, MODEL_DISCARD_ = 1, MODEL_ERROR_ = 2 };   /* as in model_api.h */

#define GBS_KMAX ODE_GBS_MAX_COLUMNS     /* most rows (columns) of the tableau */

size_t ode_work_size(int n, int taylor_nodes)
{
    const size_t nn = (size_t)(n > 0 ? n : 1);
    const size_t dopri = 10 * nn;
    const size_t extrapolation = (GBS_KMAX + 6) * nn;
    const size_t taylor = taylor_nodes > 0
        ? (2 * nn + (size_t)taylor_nodes) * ODE_TAYLOR_STRIDE + 2 * nn : 0;
    const size_t most = dopri > extrapolation ? dopri : extrapolation;
    return most > taylor ? most : taylor;
}

/* RMS norm of v_i / (rtol (max(|x_i|, |y_i|) + scale_i)) */
static double error_norm(int n, const double *v, const double *x, const double *y,
                         const double *scale, double rtol)
{
    double sum = 0.0;
    for (int i = 0; i < n; i++) {
        const double ax = fabs(x[i]), ay = fabs(y[i]);
        const double sc = rtol * ((ax > ay ? ax : ay) + scale[i]);
        const double r = v[i] / sc;
        sum += r * r;
    }
    return sqrt(sum / (n > 0 ? n : 1));
}

/* Before each attempt: the step budget, the last step shortened to land on t1 (which
 * also takes a remainder of up to 1% of h), and the smallest step. Returns ODE_OK or
 * ODE_DISCARD with the reason in message. */
static int begin_step(const OdeSettings *set, long *steps, double t, double t1, double *h,
                      int *truncated, char *message, size_t message_size)
{
    if ((*steps)++ >= set->max_steps) {
        snprintf(message, message_size, "more than %ld integrator steps in one call",
                 set->max_steps);
        return ODE_DISCARD;
    }
    *truncated = 0;
    if (t + 1.01 * *h >= t1) {
        *h = t1 - t;
        *truncated = 1;
    }
    if (*h < set->h_min) {
        snprintf(message, message_size,
                 "step size %g below the minimum %g at t = %.17g (the solution may be "
                 "leaving the model's domain)", *h, set->h_min, t);
        return ODE_DISCARD;
    }
    return ODE_OK;
}

/* Dormand & Prince (1980) coefficients */
static const double C2 = 1.0 / 5, C3 = 3.0 / 10, C4 = 4.0 / 5, C5 = 8.0 / 9;
static const double A21 = 1.0 / 5;
static const double A31 = 3.0 / 40, A32 = 9.0 / 40;
static const double A41 = 44.0 / 45, A42 = -56.0 / 15, A43 = 32.0 / 9;
static const double A51 = 19372.0 / 6561, A52 = -25360.0 / 2187, A53 = 64448.0 / 6561,
                    A54 = -212.0 / 729;
static const double A61 = 9017.0 / 3168, A62 = -355.0 / 33, A63 = 46732.0 / 5247,
                    A64 = 49.0 / 176, A65 = -5103.0 / 18656;
static const double A71 = 35.0 / 384, A73 = 500.0 / 1113, A74 = 125.0 / 192,
                    A75 = -2187.0 / 6784, A76 = 11.0 / 84;
static const double E1 = 71.0 / 57600, E3 = -71.0 / 16695, E4 = 71.0 / 1920,
                    E5 = -17253.0 / 339200, E6 = 22.0 / 525, E7 = -1.0 / 40;

static int initial_step(const OdeSystem *sys, const OdeSettings *set, double t0, double t1,
                        const double *x, const double *f0, double *xt, double *f1, double *h_out)
{
    const int n = sys->n;
    double d0 = error_norm(n, x, x, x, sys->scale, set->rtol);
    double d1 = error_norm(n, f0, x, x, sys->scale, set->rtol);
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 * (t1 - t0) : 0.01 * d0 / d1;
    if (set->h_max > 0 && h0 > set->h_max) h0 = set->h_max;
    for (int i = 0; i < n; i++) xt[i] = x[i] + h0 * f0[i];
    const int st = sys->rhs(sys->context, t0 + h0, xt, f1);
    if (st != MODEL_OK_) {
        *h_out = 0.1 * h0;
        return st == MODEL_ERROR_ ? st : MODEL_OK_;
    }
    for (int i = 0; i < n; i++) xt[i] = (f1[i] - f0[i]) / h0;
    const double d2 = error_norm(n, xt, x, x, sys->scale, set->rtol);
    const double dm = d1 > d2 ? d1 : d2;
    const double h1 = dm <= 1e-15 ? fmax(1e-6, h0 * 1e-3) : pow(0.01 / dm, 0.2);
    *h_out = fmin(100 * h0, h1);
    return MODEL_OK_;
}

/* One Dormand-Prince step of size h from (t, x) with k1 = f(t, x) in work (layout of
 * dopri5()): the stages k2..k6, the 5th-order solution y and k7 = f(t + h, y). Returns the
 * model status of the first stage that failed (MODEL_OK_ if none). */
static int dopri5_step(const OdeSystem *sys, OdeStats *stats, double t, double h,
                       const double *x, double *work)
{
    const int n = sys->n;
    const double *k1 = work;
    double *k2 = work + n, *k3 = k2 + n, *k4 = k3 + n, *k5 = k4 + n, *k6 = k5 + n,
           *k7 = k6 + n, *y = k7 + n, *xs = y + 2 * n;
    int stage = MODEL_OK_;
#define STAGE(kout, tc, EXPR)                                         \
    if (stage == MODEL_OK_) {                                         \
        for (int i = 0; i < n; i++) xs[i] = x[i] + h * (EXPR);        \
        stage = sys->rhs(sys->context, t + (tc) * h, xs, kout);       \
        stats->n_rhs++;                                               \
    }
    STAGE(k2, C2, A21 * k1[i])
    STAGE(k3, C3, A31 * k1[i] + A32 * k2[i])
    STAGE(k4, C4, A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
    STAGE(k5, C5, A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
    STAGE(k6, 1.0, A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
#undef STAGE
    if (stage != MODEL_OK_) return stage;
    for (int i = 0; i < n; i++)
        y[i] = x[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
    stage = sys->rhs(sys->context, t + h, y, k7);
    stats->n_rhs++;
    return stage;
}

static int dopri5(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats, double t0,
                  double t1, double *x, double *work, double *t_reached, char *message,
                  size_t message_size)
{
    const int n = sys->n;
    double *k1 = work, *k2 = k1 + n, *k3 = k2 + n, *k4 = k3 + n, *k5 = k4 + n, *k6 = k5 + n,
           *k7 = k6 + n, *y = k7 + n, *err = y + n;
    double t = t0;
    *t_reached = t0;
    int st = sys->rhs(sys->context, t, x, k1);
    stats->n_rhs++;
    if (st != MODEL_OK_) {
        snprintf(message, message_size, "the right-hand side failed at the start of the step");
        return st == MODEL_ERROR_ ? ODE_ERROR : ODE_DISCARD;
    }
    double h = stats->h;
    if (!(h > 0)) {
        st = initial_step(sys, set, t0, t1, x, k1, y, k2, &h);
        stats->n_rhs++;
        if (st == MODEL_ERROR_) {
            snprintf(message, message_size, "the right-hand side failed");
            return ODE_ERROR;
        }
    }
    if (set->h_max > 0 && h > set->h_max) h = set->h_max;
    double facold = 1e-4;
    const double beta = 0.04, expo1 = 0.2 - beta * 0.75, safe = 0.9;
    long steps = 0;
    int last_rejected = 0;
    double h_proposal = h;
    while (t < t1) {
        const double h_natural = h;
        int truncated;
        if (begin_step(set, &steps, t, t1, &h, &truncated, message, message_size) != ODE_OK)
            return ODE_DISCARD;
        if (truncated) h_proposal = h_natural;
        /* the six stages; a stage outside the domain rejects the step */
        const int stage = dopri5_step(sys, stats, t, h, x, work);
        if (stage == MODEL_ERROR_) {
            snprintf(message, message_size, "the right-hand side failed at t = %.17g", t);
            return ODE_ERROR;
        }
        if (stage == MODEL_DISCARD_) {
            stats->n_rejected++;
            h *= 0.25;
            last_rejected = 1;
            continue;
        }
        for (int i = 0; i < n; i++)
            err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] +
                          E7 * k7[i]);
        const double e = error_norm(n, err, x, y, sys->scale, set->rtol);
        if (!isfinite(e)) {
            stats->n_rejected++;
            h *= 0.25;
            last_rejected = 1;
            continue;
        }
        const double fac11 = pow(e, expo1);
        if (e <= 1.0) {
            double fac = fac11 / pow(facold, beta);
            fac = fmax(0.1, fmin(5.0, fac / safe));  /* h_new = h / fac in Hairer's form */
            double h_new = h / fac;
            facold = fmax(e, 1e-4);
            t = (truncated) ? t1 : t + h;
            memcpy(x, y, sizeof(double) * (size_t)n);
            memcpy(k1, k7, sizeof(double) * (size_t)n);
            stats->n_steps++;
            *t_reached = t;
            if (last_rejected && h_new > h) h_new = h;
            last_rejected = 0;
            if (set->h_max > 0 && h_new > set->h_max) h_new = set->h_max;
            /* a step shortened to land on t1 says little about the next one */
            stats->h = truncated ? fmax(h_new, fmin(h_proposal, 5.0 * h)) : h_new;
            h = h_new;
        } else {
            stats->n_rejected++;
            h = h / fmin(5.0, fac11 / safe);
            last_rejected = 1;
        }
    }
    return ODE_OK;
}

/* ---- Gragg-Bulirsch-Stoer extrapolation ----------------------------------------------
 * Each step H: the modified midpoint rule with n_j = 2j substeps (j = 1..k) gives T_j1,
 * an expansion in even powers of H/n_j; Aitken-Neville extrapolation T_jk is of order 2k.
 * The error of column k is |T_kk - T_k,k-1|. The column (order) is chosen per step to
 * minimize work per unit time, as in Hairer, Norsett & Wanner, Solving ODEs I, II.9. */

static int gbs_row(const OdeSystem *sys, OdeStats *stats, double t, double H, int nsub,
                   const double *x, const double *f0, double *out, double *zp, double *zc,
                   double *fz)
{
    const int n = sys->n;
    const double h = H / nsub;
    for (int i = 0; i < n; i++) {
        zp[i] = x[i];
        zc[i] = x[i] + h * f0[i];
    }
    for (int m = 1; m < nsub; m++) {
        const int st = sys->rhs(sys->context, t + m * h, zc, fz);
        stats->n_rhs++;
        if (st != MODEL_OK_) return st;
        for (int i = 0; i < n; i++) {
            const double next = zp[i] + 2.0 * h * fz[i];
            zp[i] = zc[i];
            zc[i] = next;
        }
    }
    memcpy(out, zc, sizeof(double) * (size_t)n);
    return MODEL_OK_;
}

/* Row j of the tableau from y = T_j1 (midpoint rule, n_j = nseq[j] substeps):
 * T_j,c+1 = T_jc + (T_jc - T_j-1,c) / ((n_j / n_j-c)^2 - 1). T[c-1] holds T_j-1,c on entry
 * and T_jc on exit; y and T[j-1] receive T_jj. */
static void gbs_extrapolate(int n, int j, const int *nseq, double *T, double *y)
{
    for (int c = 1; c < j; c++) {
        const double r = (double)nseq[j] / (double)nseq[j - c];
        const double factor = 1.0 / (r * r - 1.0);
        double *prev = T + (c - 1) * n;
        for (int i = 0; i < n; i++) {
            const double d = (y[i] - prev[i]) * factor;
            prev[i] = y[i];
            y[i] += d;
        }
    }
    memcpy(T + (j - 1) * n, y, sizeof(double) * (size_t)n);
}

static int gbs(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats, double t0,
               double t1, double *x, double *work, double *t_reached, char *message,
               size_t message_size)
{
    const int n = sys->n;
    double *T = work;                              /* GBS_KMAX rows of n */
    double *f0 = T + GBS_KMAX * n, *zp = f0 + n, *zc = zp + n, *fz = zc + n, *y = fz + n;
    double work_per_step[GBS_KMAX + 1], h_opt[GBS_KMAX + 1], err[GBS_KMAX + 1];
    int nseq[GBS_KMAX + 1];
    work_per_step[0] = 1.0;
    for (int j = 1; j <= GBS_KMAX; j++) {
        nseq[j] = 2 * j;
        work_per_step[j] = work_per_step[j - 1] + nseq[j] - 1;   /* rhs calls for rows 1..j */
    }
    double t = t0;
    *t_reached = t0;
    int k = stats->order >= 3 && stats->order < GBS_KMAX ? stats->order : 5;
    double H = stats->h;
    int st = sys->rhs(sys->context, t, x, f0);
    stats->n_rhs++;
    if (st != MODEL_OK_) {
        snprintf(message, message_size, "the right-hand side failed at the start of the step");
        return st == MODEL_ERROR_ ? ODE_ERROR : ODE_DISCARD;
    }
    if (!(H > 0)) {
        st = initial_step(sys, set, t0, t1, x, f0, y, fz, &H);
        stats->n_rhs++;
        if (st == MODEL_ERROR_) {
            snprintf(message, message_size, "the right-hand side failed");
            return ODE_ERROR;
        }
        H *= 20.0;         /* the first guess is for a low-order method */
    }
    long steps = 0;
    int last_rejected = 0;
    while (t < t1) {
        if (set->h_max > 0 && H > set->h_max) H = set->h_max;
        const double H_natural = H;
        int truncated;
        if (begin_step(set, &steps, t, t1, &H, &truncated, message, message_size) != ODE_OK)
            return ODE_DISCARD;
        int accepted = 0, used = 0, failed = 0;
        for (int j = 0; j <= GBS_KMAX; j++) h_opt[j] = err[j] = 0.0;
        const int jmax = k + 1 < GBS_KMAX ? k + 1 : GBS_KMAX;
        for (int j = 1; j <= jmax && !accepted; j++) {
            /* row j of the tableau: y = T_j1 from the midpoint rule, then T_jj */
            st = gbs_row(sys, stats, t, H, nseq[j], x, f0, y, zp, zc, fz);
            if (st == MODEL_ERROR_) {
                snprintf(message, message_size, "the right-hand side failed at t = %.17g", t);
                return ODE_ERROR;
            }
            if (st != MODEL_OK_) { failed = 1; break; }
            gbs_extrapolate(n, j, nseq, T, y);
            double *diag = T + (j - 1) * n;
            if (j >= 2) {
                const double *below = T + (j - 2) * n;       /* T_j,j-1 */
                for (int i = 0; i < n; i++) zp[i] = diag[i] - below[i];
                err[j] = error_norm(n, zp, x, diag, sys->scale, set->rtol);
                if (!isfinite(err[j])) { failed = 1; break; }
                const double fac = pow(err[j] / 0.65, 1.0 / (2 * j - 1)) / 0.94;
                h_opt[j] = H / fmin(50.0, fmax(0.02, fac));
                if (j >= k - 1 && err[j] <= 1.0) { accepted = 1; used = j; }
            }
        }
        if (!accepted || failed) {
            stats->n_rejected++;
            last_rejected = 1;
            if (failed) H *= 0.25;
            else H = fmin(0.5 * H, h_opt[jmax]);
            if (k > 3 && !failed) k--;
            continue;
        }
        double *best = T + (used - 1) * n;
        memcpy(x, best, sizeof(double) * (size_t)n);
        t = truncated ? t1 : t + H;
        *t_reached = t;
        stats->n_steps++;
        st = sys->rhs(sys->context, t, x, f0);
        stats->n_rhs++;
        if (st != MODEL_OK_) {
            snprintf(message, message_size, "the right-hand side failed at t = %.17g", t);
            return st == MODEL_ERROR_ ? ODE_ERROR : ODE_DISCARD;
        }
        /* next order: the column with the least work per unit step */
        int knew = used;
        if (used >= 3 && work_per_step[used - 1] / h_opt[used - 1] <
                             0.8 * work_per_step[used] / h_opt[used]) knew = used - 1;
        double Hnew = h_opt[knew];
        if (knew == used && used >= 3 && used < GBS_KMAX - 1 && !last_rejected &&
            work_per_step[used] / h_opt[used] < 0.9 * work_per_step[used - 1] / h_opt[used - 1]) {
            knew = used + 1;
            Hnew = h_opt[used] * work_per_step[used + 1] / work_per_step[used];
        }
        if (last_rejected && Hnew > H) Hnew = H;
        last_rejected = 0;
        k = knew < 3 ? 3 : knew;
        if (truncated) Hnew = fmax(Hnew, fmin(H_natural, 4.0 * H));
        H = Hnew;
        stats->h = H;
        stats->order = k;
    }
    return ODE_OK;
}

/* ---- Taylor series ----------------------------------------------------------------------
 * Each step: the model's Taylor coefficients x_[0..p] at (t, x) (generated recurrences of
 * its right-hand side), the step h from the last two terms (Jorba & Zou 2005): with
 * w_i = rtol (|x_i| + scale_i) and E_j = max_i |x_i,[j]| / w_i,
 *     h = min(E_{p-1}^(-1/(p-1)), E_p^(-1/p)),
 * so that the last terms of the series, which bound its remainder for a convergent series,
 * are at the tolerance; then x(t + h) = sum x_[j] h^j (Horner). No step is rejected for
 * accuracy: the error is controlled before the step. A point the model refuses (discard) is
 * seen when the coefficients are computed there: the step is retried from the previous
 * point with a quarter of the size. */

int ode_taylor_order(double rtol)
{
    /* p ~ -ln(rtol)/2 (Jorba & Zou) makes the cost per unit time least for series limited
     * by a singularity; the models' series are limited by their fastest oscillation
     * (entire in t), where a higher order pays: measured on the tether models (bench). */
    const double p = ceil(-0.62 * log(rtol)) + 2.0;
    if (!(p >= 8.0)) return 8;
    return p > ODE_TAYLOR_MAX_ORDER ? ODE_TAYLOR_MAX_ORDER : (int)p;
}

/* Coefficients at (t, x) into jet; ODE_OK, or the model's refusal as ODE_DISCARD/ERROR. */
static int taylor_jet(const OdeSystem *sys, OdeStats *stats, double t, const double *x,
                      int order, double *jet, double *nodes)
{
    for (int i = 0; i < sys->n; i++) jet[i * ODE_TAYLOR_STRIDE] = x[i];
    const int st = sys->taylor(sys->context, t, x, order, jet, nodes);
    stats->n_rhs += order;
    if (st != MODEL_OK_) return st == MODEL_ERROR_ ? ODE_ERROR : ODE_DISCARD;
    for (int i = 0; i < sys->n; i++)
        if (!isfinite(jet[i * ODE_TAYLOR_STRIDE + order])) return ODE_DISCARD;
    return ODE_OK;
}

static double taylor_step_size(const OdeSystem *sys, const double *jet, const double *x,
                               int order, double rtol)
{
    double ep = 0.0, eq = 0.0;
    for (int i = 0; i < sys->n; i++) {
        const double w = 1.0 / (rtol * (fabs(x[i]) + sys->scale[i]));
        const double a = fabs(jet[i * ODE_TAYLOR_STRIDE + order]) * w;
        const double b = fabs(jet[i * ODE_TAYLOR_STRIDE + order - 1]) * w;
        if (a > ep) ep = a;
        if (b > eq) eq = b;
    }
    const double hp = ep > 0.0 ? pow(ep, -1.0 / order) : HUGE_VAL;
    const double hq = eq > 0.0 ? pow(eq, -1.0 / (order - 1)) : HUGE_VAL;
    return hp < hq ? hp : hq;
}

static void taylor_sum(int n, const double *jet, int order, double h, double *y)
{
    for (int i = 0; i < n; i++) {
        const double *c = jet + i * ODE_TAYLOR_STRIDE;
        double s = c[order];
        for (int k = order - 1; k >= 0; k--) s = s * h + c[k];
        y[i] = s;
    }
}

/* A call shorter than the last natural step (a controller sampling faster than the
 * integrator steps) is one step, and a series of lower order may meet the same criterion
 * over it (the last two terms at the tolerance): with the coefficients decaying
 * geometrically and the natural step at about e^-1.6 of their radius of convergence (the
 * order rule above), a step of r times the natural one needs about p 1.6 / (1.6 - ln r)
 * terms -- 5 instead of 14 for r = 0.04. That order is tried and kept only if its
 * criterion admits the whole call and the model accepts the end point; otherwise
 * (returns 0) nothing has changed and the call proceeds at the full order. The natural
 * step stays that of the full order: the next short call estimates from it again. */
static int taylor_short_call(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats,
                             double t0, double t1, double *x, double *jet, double *nodes,
                             double *y, double *f, int order)
{
    const double length = t1 - t0, natural = stats->h;
    if (!(natural > 0.0) || !isfinite(natural) || !(length < natural)) return 0;
    if (set->h_max > 0 && length > set->h_max) return 0;
    if (set->max_steps < 1 || length < set->h_min) return 0;
    const double q_real = ceil(order * 1.6 / (1.6 - log(length / natural)));
    const int q = q_real < 3.0 ? 3 : (int)q_real;
    if (q >= order) return 0;
    if (taylor_jet(sys, stats, t0, x, q, jet, nodes) != ODE_OK) return 0;
    if (taylor_step_size(sys, jet, x, q, set->rtol) < length) return 0;
    taylor_sum(sys->n, jet, q, length, y);
    for (int i = 0; i < sys->n; i++)
        if (!isfinite(y[i])) return 0;
    if (sys->rhs(sys->context, t1, y, f) != MODEL_OK_) return 0;
    memcpy(x, y, sizeof(double) * (size_t)sys->n);
    stats->n_steps++;
    return 1;
}

static int taylor(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats, double t0,
                  double t1, double *x, double *work, double *t_reached, char *message,
                  size_t message_size)
{
    const int n = sys->n, order = ode_taylor_order(set->rtol);
    double *jet = work, *jet_next = jet + n * ODE_TAYLOR_STRIDE;
    double *nodes = jet_next + n * ODE_TAYLOR_STRIDE;
    double *y = nodes + sys->taylor_nodes * ODE_TAYLOR_STRIDE, *f = y + n;
    double t = t0;
    *t_reached = t0;
    stats->order = order;
    if (taylor_short_call(sys, set, stats, t0, t1, x, jet, nodes, y, f, order)) {
        *t_reached = t1;
        return ODE_OK;
    }
    int st = taylor_jet(sys, stats, t, x, order, jet, nodes);
    if (st != ODE_OK) {
        snprintf(message, message_size, "the Taylor coefficients failed at the start of the "
                 "step");
        return st;
    }
    long steps = 0;
    double limit = HUGE_VAL;              /* after a refused point: a quarter of the step */
    while (t < t1) {
        double h = taylor_step_size(sys, jet, x, order, set->rtol);
        if (set->h_max > 0 && h > set->h_max) h = set->h_max;
        if (h > limit) h = limit;
        const double h_natural = h;
        int truncated;
        if (begin_step(set, &steps, t, t1, &h, &truncated, message, message_size) != ODE_OK)
            return ODE_DISCARD;
        taylor_sum(n, jet, order, h, y);
        const double t_new = truncated ? t1 : t + h;
        /* the new point: its coefficients (the next step's), or at the end of the call its
         * right-hand side, say whether the model accepts it */
        st = t_new < t1 ? taylor_jet(sys, stats, t_new, y, order, jet_next, nodes)
                        : (sys->rhs(sys->context, t_new, y, f) == MODEL_OK_ ? ODE_OK
                                                                             : ODE_DISCARD);
        for (int i = 0; i < n && st == ODE_OK; i++)
            if (!isfinite(y[i])) st = ODE_DISCARD;
        if (st == ODE_ERROR) {
            snprintf(message, message_size, "the Taylor coefficients failed at t = %.17g",
                     t_new);
            return ODE_ERROR;
        }
        if (st != ODE_OK) {
            stats->n_rejected++;
            limit = 0.25 * h;
            continue;
        }
        memcpy(x, y, sizeof(double) * (size_t)n);
        double *swap = jet;
        jet = jet_next;
        jet_next = swap;
        t = t_new;
        *t_reached = t;
        stats->n_steps++;
        /* a series that ends (a state at rest) proposes an infinite step */
        stats->h = truncated && isfinite(h_natural) ? h_natural : h;
        limit = HUGE_VAL;
    }
    return ODE_OK;
}

/* ---- fixed steps ----------------------------------------------------------------------
 * Equal steps H = (t1 - t0) / N, N = ceil((t1 - t0) / h_fixed), no error control: the same
 * arithmetic for every start point, so the result is a smooth function of it (the
 * differences of nearby runs are not polluted by step-size decisions). DOPRI5: its
 * 5th-order solution; GBS: the extrapolated value T_kk of `columns` columns (order 2k,
 * 1 + k^2 right-hand sides per step); Taylor: the series of the order for cs_tolerance. */

/* The number of equal steps of at most h_fixed over [t0, t1], each costing rhs_per_step
 * right-hand sides: refused up front beyond the step budget or the right-hand-side budget
 * (rhs_limit) of the call. */
static int fixed_step_count(const OdeSettings *set, const OdeStats *stats, double rhs_per_step,
                            double t0, double t1, long *steps, char *message,
                            size_t message_size)
{
    const double count = ceil((t1 - t0) / set->h_fixed * (1.0 - 1e-12));
    if (!(count <= (double)set->max_steps)) {
        snprintf(message, message_size, "fixed steps of %g need more than %ld steps in one "
                 "call", set->h_fixed, set->max_steps);
        return ODE_DISCARD;
    }
    if (set->rhs_limit > 0 &&
        !(count * rhs_per_step <= (double)(set->rhs_limit - stats->n_rhs))) {
        snprintf(message, message_size, "%.0f fixed steps of %g cost %.3g right-hand sides, "
                 "more than the integrator's budget for one call (%ld)", count, set->h_fixed,
                 count * rhs_per_step, set->rhs_limit - stats->n_rhs);
        return ODE_DISCARD;
    }
    *steps = count < 1.0 ? 1 : (long)count;
    return ODE_OK;
}

/* Taylor series of the order for rtol in equal steps; a refused point fails the call (the
 * state is kept at the last step: a new point is checked, by its coefficients or at the
 * end by its right-hand side, before it is accepted). */
static int taylor_fixed(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats,
                        double t0, double t1, double *x, double *work, double *t_reached,
                        char *message, size_t message_size)
{
    const int n = sys->n, order = ode_taylor_order(set->rtol);
    long steps;
    if (fixed_step_count(set, stats, order, t0, t1, &steps, message, message_size) != ODE_OK)
        return ODE_DISCARD;
    const double H = (t1 - t0) / (double)steps;
    double *jet = work, *jet_next = jet + n * ODE_TAYLOR_STRIDE;
    double *nodes = jet_next + n * ODE_TAYLOR_STRIDE;
    double *y = nodes + sys->taylor_nodes * ODE_TAYLOR_STRIDE, *f = y + n;
    *t_reached = t0;
    stats->order = order;
    int st = taylor_jet(sys, stats, t0, x, order, jet, nodes);
    for (long s = 0; s < steps && st == ODE_OK; s++) {
        const double t = t0 + (double)s * H, t_next = s + 1 == steps ? t1 : t + H;
        taylor_sum(n, jet, order, H, y);
        for (int i = 0; i < n && st == ODE_OK; i++)
            if (!isfinite(y[i])) st = ODE_DISCARD;
        if (st == ODE_OK)
            st = s + 1 < steps ? taylor_jet(sys, stats, t_next, y, order, jet_next, nodes)
                               : (sys->rhs(sys->context, t1, y, f) == MODEL_OK_ ? ODE_OK
                                                                                 : ODE_DISCARD);
        if (st != ODE_OK) break;
        memcpy(x, y, sizeof(double) * (size_t)n);
        double *swap = jet;
        jet = jet_next;
        jet_next = swap;
        stats->n_steps++;
        *t_reached = t_next;
    }
    if (st != ODE_OK)
        snprintf(message, message_size, "with fixed Taylor steps of %g the model refused a "
                 "point after t = %.17g (a fixed step cannot be shortened; adaptive steps "
                 "can)", H, *t_reached);
    return st;
}

static int fixed_steps(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats,
                       double t0, double t1, double *x, double *work, double *t_reached,
                       char *message, size_t message_size)
{
    if (set->method == ODE_TAYLOR)
        return taylor_fixed(sys, set, stats, t0, t1, x, work, t_reached, message,
                            message_size);
    const int n = sys->n, gbs_method = set->method == ODE_GBS, k = set->columns;
    if (gbs_method && (k < 1 || k > GBS_KMAX)) {
        snprintf(message, message_size, "%d extrapolation columns: fixed-step GBS takes 1 to "
                 "%d", k, GBS_KMAX);
        return ODE_ERROR;
    }
    long steps;
    if (fixed_step_count(set, stats, gbs_method ? 1.0 + k * k : 6.0, t0, t1, &steps, message,
                         message_size) != ODE_OK)
        return ODE_DISCARD;
    const double H = (t1 - t0) / (double)steps;
    double *T = work, *f0 = T + GBS_KMAX * n, *zp = f0 + n, *zc = zp + n, *fz = zc + n,
           *y = fz + n;
    int nseq[GBS_KMAX + 1];
    for (int j = 1; j <= GBS_KMAX; j++) nseq[j] = 2 * j;
    if (!gbs_method) {                      /* dopri5_step's layout: k1 at 0, y at 7n */
        f0 = work;
        y = work + 7 * n;
    }
    *t_reached = t0;
    int st = sys->rhs(sys->context, t0, x, f0);
    stats->n_rhs++;
    for (long s = 0; s < steps && st == MODEL_OK_; s++) {
        const double t = t0 + (double)s * H, t_next = s + 1 == steps ? t1 : t + H;
        if (gbs_method) {
            for (int j = 1; j <= k && st == MODEL_OK_; j++) {
                st = gbs_row(sys, stats, t, H, nseq[j], x, f0, y, zp, zc, fz);
                if (st == MODEL_OK_) gbs_extrapolate(n, j, nseq, T, y);
            }
        } else {
            st = dopri5_step(sys, stats, t, H, x, work);
        }
        if (st != MODEL_OK_) break;
        for (int i = 0; i < n; i++) {
            if (!isfinite(y[i])) {
                snprintf(message, message_size, "fixed step %g from t = %.17g: the state is "
                         "not finite (the step is too large for the motion)", H, t);
                return ODE_DISCARD;
            }
        }
        memcpy(x, y, sizeof(double) * (size_t)n);
        if (gbs_method) {
            if (s + 1 < steps) {
                st = sys->rhs(sys->context, t_next, x, f0);
                stats->n_rhs++;
            }
        } else {
            memcpy(f0, work + 6 * n, sizeof(double) * (size_t)n);   /* k7: first same as last */
        }
        stats->n_steps++;
        *t_reached = t_next;
    }
    if (st == MODEL_ERROR_) {
        snprintf(message, message_size, "the right-hand side failed after t = %.17g",
                 *t_reached);
        return ODE_ERROR;
    }
    if (st != MODEL_OK_) {
        snprintf(message, message_size, "with fixed steps of %g the model refused a point "
                 "after t = %.17g (a fixed step cannot be shortened; adaptive steps can)", H,
                 *t_reached);
        return ODE_DISCARD;
    }
    return ODE_OK;
}

/* ---- splitting -------------------------------------------------------------------------
 * For H = T + U with exactly solvable flows (drift: T alone; kick: U alone), the
 * 4th-order, 6-stage symmetric composition S6 of Blanes & Moan (2002, J. Comput. Appl.
 * Math. 142, 313), drift first and last (the last drift of a step merges with the first of
 * the next):
 *     e^(a1 hA) e^(b1 hB) e^(a2 hA) e^(b2 hB) ... e^(b6 hB) e^(a7 hA).
 * Symplectic and time-reversible: energy errors stay bounded over long runs (no drift) and
 * undamped oscillations are neither damped nor pumped, which the error-controlled
 * Runge-Kutta methods cannot offer. Steps are equal within a call (a variable step would
 * break the symplecticity): of at most cs_fixed_step, or else h with
 *     h frequency = min(SPLIT_STABLE, SPLIT_SAFETY (cs_tolerance)^(1/4)),
 * the frequency a bound of the system's fastest linear frequency from the model (S6 is
 * stable to h omega ~ 4.4; measured on the formation: one orbit, pre-tensioned, h omega =
 * 2.2 (cs_tolerance 1e-10) keeps the energy to 1e-9 J and the axis to 2e-13 rad of a
 * converged run). A point the model refuses fails the call (the state is kept at the last
 * step). The sub-flows return increments, summed with compensation. A model whose
 * splitting does not apply to its parameters (frequency 0, e.g. damped tethers) is
 * integrated by DOPRI5. */

static const double SPLIT_A[7] = {0.0792036964311957, 0.353172906049774,
                                  -0.0420650803577195, 0.219376955753500,
                                  -0.0420650803577195, 0.353172906049774,
                                  0.0792036964311957};
static const double SPLIT_B[6] = {0.209515106613362, -0.143851773179818,
                                  0.434336666566456, 0.434336666566456,
                                  -0.143851773179818, 0.209515106613362};
static const double SPLIT_STABLE = 3.0, SPLIT_SAFETY = 700.0;

double ode_splitting_step(double rtol, double frequency)
{
    const double h_omega = SPLIT_SAFETY * pow(rtol, 0.25);
    return (h_omega < SPLIT_STABLE ? h_omega : SPLIT_STABLE) / frequency;
}

/* y += dy with compensated (Kahan) summation, c the running compensations: the rounding of
 * ~10^6 small increments per call does not accumulate (the formation's energy, through the
 * orbital velocity, is sensitive to 1e-14 m/s in a velocity). */
static void add_compensated(int n, double *y, double *c, const double *dy)
{
    for (int i = 0; i < n; i++) {
        const double d = dy[i] - c[i];
        const double t = y[i] + d;
        c[i] = (t - y[i]) - d;
        y[i] = t;
    }
}

static int splitting(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats,
                     double t0, double t1, double *x, double *work, double *t_reached,
                     char *message, size_t message_size)
{
    const int n = sys->n;
    if (!sys->drift || !sys->kick) {
        snprintf(message, message_size, "this model has no splitting into exact flows");
        return ODE_ERROR;
    }
    OdeSettings fixed = *set;
    if (!(fixed.h_fixed > 0)) {
        fixed.h_fixed = ode_splitting_step(set->rtol, sys->frequency);
        if (set->h_max > 0 && fixed.h_fixed > set->h_max) fixed.h_fixed = set->h_max;
    }
    long steps;
    if (fixed_step_count(&fixed, stats, 6.0, t0, t1, &steps, message, message_size) != ODE_OK)
        return ODE_DISCARD;
    const double H = (t1 - t0) / (double)steps;
    /* x, c: the state and its compensation at the last step; y, cy: the step's trial */
    double *c = work, *y = c + n, *cy = y + n, *dy = cy + n;
    memset(c, 0, sizeof(double) * (size_t)n);
    *t_reached = t0;
    stats->h = H;
    for (long s = 0; s < steps; s++) {
        const double t = t0 + (double)s * H;
        memcpy(y, x, sizeof(double) * (size_t)n);
        memcpy(cy, c, sizeof(double) * (size_t)n);
        double tc = t;
        int st = MODEL_OK_;
        for (int j = 0; j < 7 && st == MODEL_OK_; j++) {
            st = sys->drift(sys->context, tc, SPLIT_A[j] * H, y, dy);
            if (st != MODEL_OK_) break;
            add_compensated(n, y, cy, dy);
            tc += SPLIT_A[j] * H;
            if (j == 6) break;
            st = sys->kick(sys->context, tc, SPLIT_B[j] * H, y, dy);
            if (st == MODEL_OK_) add_compensated(n, y, cy, dy);
            stats->n_rhs++;
        }
        for (int i = 0; i < n && st == MODEL_OK_; i++)
            if (!isfinite(y[i])) st = MODEL_DISCARD_;
        if (st != MODEL_OK_) {
            snprintf(message, message_size, "splitting steps of %g: the model refused a "
                     "point after t = %.17g", H, t);
            return st == MODEL_ERROR_ ? ODE_ERROR : ODE_DISCARD;
        }
        memcpy(x, y, sizeof(double) * (size_t)n);
        memcpy(c, cy, sizeof(double) * (size_t)n);
        stats->n_steps++;
        *t_reached = s + 1 == steps ? t1 : t + H;
    }
    return ODE_OK;
}

int ode_integrate(const OdeSystem *sys, const OdeSettings *set, OdeStats *stats, double t0,
                  double t1, double *x, double *work, double *t_reached, char *message,
                  size_t message_size)
{
    if (message_size > 0) message[0] = '\0';
    if (set->method == ODE_TAYLOR && !sys->taylor) {
        snprintf(message, message_size, "this model has no Taylor coefficients");
        return ODE_ERROR;
    }
    if (set->method == ODE_SPLITTING && sys->frequency > 0.0)    /* equal steps always */
        return splitting(sys, set, stats, t0, t1, x, work, t_reached, message, message_size);
    if (set->h_fixed > 0)
        return fixed_steps(sys, set, stats, t0, t1, x, work, t_reached, message,
                           message_size);
    if (set->method == ODE_GBS)
        return gbs(sys, set, stats, t0, t1, x, work, t_reached, message, message_size);
    if (set->method == ODE_TAYLOR)
        return taylor(sys, set, stats, t0, t1, x, work, t_reached, message, message_size);
    return dopri5(sys, set, stats, t0, t1, x, work, t_reached, message, message_size);
}
