/* Small dense linear algebra on real_t, for the models' mass matrices. */
#ifndef SPINTETHER_LINALG_H
#define SPINTETHER_LINALG_H

#include "scalar.h"

/* Solve A x = b in place (A is n x n, row-major, overwritten by its LU factors; b becomes
 * x) with partial pivoting on the real part. Returns 0, or -1 if a pivot is below
 * tiny * (largest |entry| of A), i.e. A is singular to working precision. */
static inline int lu_solve_s(int n, real_t *A, real_t *b, double tiny)
{
    double scale = 0.0;
    for (int k = 0; k < n * n; k++) {
        const double a = RE(abs_s(A[k]));
        if (a > scale) scale = a;
    }
    if (!(scale > 0.0)) return -1;
    for (int k = 0; k < n; k++) {
        int p = k;
        double best = RE(abs_s(A[k * n + k]));
        for (int r = k + 1; r < n; r++) {
            const double a = RE(abs_s(A[r * n + k]));
            if (a > best) { best = a; p = r; }
        }
        if (!(best > tiny * scale)) return -1;
        if (p != k) {
            for (int c = 0; c < n; c++) {
                real_t t = A[k * n + c]; A[k * n + c] = A[p * n + c]; A[p * n + c] = t;
            }
            real_t t = b[k]; b[k] = b[p]; b[p] = t;
        }
        for (int r = k + 1; r < n; r++) {
            /* an entry that is exactly zero, derivative included (in the dependency build:
             * that depends on nothing), needs no elimination */
            if (RE(A[r * n + k]) == 0.0 && IM(A[r * n + k]) == 0.0) continue;
            const real_t f = A[r * n + k] / A[k * n + k];
            for (int c = k; c < n; c++) A[r * n + c] -= f * A[k * n + c];
            b[r] -= f * b[k];
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        real_t s = b[k];
        for (int c = k + 1; c < n; c++) s -= A[k * n + c] * b[c];
        b[k] = s / A[k * n + k];
    }
    return 0;
}

#endif
