/* The regular-form attitude of the spinning tether (SpinningTether's README, "Equations",
 * "Constraints", "Sign of Omega"), for every model that resolves the spin:
 *     d iB/dtau = h x iB + c (1 - |iB|^2) iB,   dh/dtau = M - c (h . n) n,
 *     d kref/dtau = 3 (s h - |h| kref),  s = sign(kref . h),
 * and the spin-plane normal kB = s h_perp/|h_perp|, Omega = s |h_perp| read from it.
 * Shared by SpinningTether and SpinningTetherOrbit (the shared module fmu_src/shared/spinning/);
 * generic over real_t except the MODEL_REAL_ONLY part. */
#ifndef SPINNING_ATTITUDE_H
#define SPINNING_ATTITUDE_H

#include "spinning_common.h"

/* kref relaxes towards +-h/|h| at rate ATTITUDE_KREF_RATE |h| */
#define ATTITUDE_KREF_RATE 3.0
/* rate at which |iB| = 1 and h . iB = 0 (first integrals of the exact flow) attract their
 * numerical drift; the terms are along iB: they change neither iB/|iB| nor h_perp */
#define ATTITUDE_CONSTRAINT_RATE 1.0

/* n = iB/|iB| */
static inline void attitude_direction(const real_t *iB, real_t *n)
{
    const real_t inv = 1.0 / sqrt(dot3(iB, iB));
    for (int k = 0; k < 3; k++) n[k] = iB[k] * inv;
}

/* |iB| far from 1 means a state set from outside, not a numerical drift */
static inline int attitude_check(const real_t *iB, ModelDiag *diag)
{
    const double n2 = RE(dot3(iB, iB));
    /* |iB| = 1 is a first integral: a point far from it is an integrator trial step too
       long (or a state set from outside), outside the domain: discarded, never an error */
    if (!(n2 > 0.25 && n2 < 4.0))
        return model_fail(diag, MODEL_DISCARD, "|iB| = %g: the tether direction iB_x, iB_y, "
                          "iB_z must be a unit vector", sqrt(n2));
    return MODEL_OK;
}

/* Derivatives of iB, h, kref for the torque M (per unit tau), n = iB/|iB|. */
static inline void attitude_rates(const real_t *iB, const real_t *h, const real_t *kref,
                                  const real_t *n, const real_t *M, real_t *diB, real_t *dh,
                                  real_t *dkref)
{
    cross3(h, iB, diB);
    const real_t radial = ATTITUDE_CONSTRAINT_RATE * (1.0 - dot3(iB, iB));   /* |iB| -> 1 */
    const real_t axial = ATTITUDE_CONSTRAINT_RATE * dot3(h, n);              /* h . n -> 0 */
    for (int k = 0; k < 3; k++) {
        diB[k] += radial * iB[k];
        dh[k] = M[k] - axial * n[k];
    }
    const double s = RE(dot3(kref, h)) >= 0.0 ? 1.0 : -1.0;
    const real_t hn = sqrt(dot3(h, h));
    for (int k = 0; k < 3; k++) dkref[k] = ATTITUDE_KREF_RATE * (s * h[k] - hn * kref[k]);
}

/* Spin-plane normal kB and signed spin rate Omega: kB = s h_perp/|h_perp| with s from kref;
 * at h_perp = 0 (no spin) the normal is undefined: kref projected normal to n. */
static inline void spin_axis(const real_t *h, const real_t *n, const real_t *kref,
                             real_t *kB, real_t *Omega)
{
    const real_t ha = dot3(h, n);
    real_t hp[3];
    for (int k = 0; k < 3; k++) hp[k] = h[k] - ha * n[k];
    const real_t hp2 = dot3(hp, hp);
    if (RE(hp2) > 1e-24) {
        const double s = RE(dot3(kref, hp)) >= 0.0 ? 1.0 : -1.0;
        const real_t hpn = sqrt(hp2);
        for (int k = 0; k < 3; k++) kB[k] = s * hp[k] / hpn;
        *Omega = s * hpn;
        return;
    }
    real_t qp[3];
    const real_t qa = dot3(kref, n);
    for (int k = 0; k < 3; k++) qp[k] = kref[k] - qa * n[k];
    if (!(RE(dot3(qp, qp)) > 1e-24))   /* kref along the tether: any normal will do */
        perpendicular_unit(n, qp);
    const real_t qpn = sqrt(dot3(qp, qp));
    for (int k = 0; k < 3; k++) kB[k] = qp[k] / qpn;
    *Omega = dot3(hp, kB);
}

#if MODEL_REAL_ONLY
/* iB = R e_x, kB = R e_z (R = Rz(theta) Rx(beta) Rz(phi)), h = Omega kB, kref = kB. */
static inline void attitude_from_euler(double theta, double beta, double phi, double Omega,
                                       double *iB, double *h, double *kref)
{
    const double ct = cos(theta), st = sin(theta), cb = cos(beta), sb = sin(beta);
    const double cp = cos(phi), sp = sin(phi);
    const double kB[3] = {st * sb, -ct * sb, cb};
    iB[0] = ct * cp - st * cb * sp;
    iB[1] = st * cp + ct * cb * sp;
    iB[2] = sb * sp;
    for (int k = 0; k < 3; k++) {
        h[k] = Omega * kB[k];
        kref[k] = kB[k];
    }
}
#endif

#endif
