"""Linear-quadratic regulation of sampled linear models: the continuous LQR gain, exact
zero-order-hold discretization, and the periodic discrete Riccati recursion.

* :func:`lqr_gain` — the continuous-time gain of ``control.lqr`` (a frozen-time design).
* :func:`discretize`, :func:`compose` — exact zero-order-hold discretization of
  ``x' = A x + B u + c`` and the composition of such affine maps.
* :func:`sampled_model` — the discrete affine model ``x(t + h) ≈ Φ x(t) + Γ u + d`` of an
  FMU over one sample, from its exact Jacobians (a
  :class:`~spintether_fmu.cosim.stability.ModelView`).
* :func:`periodic_lqr` — the periodic discrete Riccati recursion (affine model, so a known
  periodic drift is rejected by a periodic feed-forward), iterated to its periodic
  steady state; with constant matrices it is ``control.dlqr``. :class:`PeriodicGain` holds
  its solution as a control law.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..cosim.stability import ModelView

__all__ = ["lqr_gain", "discretize", "compose", "sampled_model", "PeriodicGain",
           "periodic_lqr", "closed_loop_multipliers"]


def lqr_gain(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time LQR ``u = -K x`` for ``x' = A x + B u``, cost ``∫ x'Qx + u'Ru``:
    ``(K, X)`` from ``control.lqr`` (``X`` the stabilizing solution of the CARE)."""
    import control

    K, X, _ = control.lqr(np.asarray(A, float), np.asarray(B, float), np.asarray(Q, float),
                          np.asarray(R, float))
    return np.asarray(K), np.asarray(X)


def discretize(A, B, c, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization of ``x' = A x + B u + c`` (frozen) over ``h``:
    ``x(h) = Φ x(0) + Γ u + d``."""
    A, B, c = np.asarray(A, float), np.asarray(B, float), np.asarray(c, float)
    n, m = B.shape
    M = np.zeros((n + m + 1, n + m + 1))
    M[:n, :n], M[:n, n:n + m], M[:n, -1] = A, B, c
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:n + m], E[:n, -1]


def compose(first, second):
    """The affine map ``second ∘ first`` of two ``(Φ, Γ, d)`` with the same held input."""
    P1, G1, d1 = first
    P2, G2, d2 = second
    return P2 @ P1, P2 @ G1 + G2, P2 @ d1 + d2


@dataclass
class PeriodicGain:
    """Periodic LQR ``u_j = u_ref_j - K_j (x - x_ref_j) - v_j`` on a grid ``t0 + j h``
    (``j`` taken modulo ``N``), with the cost-to-go ``V_j(δx) = δx'P_j δx + 2 s_j'δx``."""

    K: np.ndarray            # (N, m, n)
    v: np.ndarray            # (N, m)
    P: np.ndarray            # (N, n, n)
    s: np.ndarray            # (N, n)
    t0: float
    h: float
    x_ref: np.ndarray        # (N, n)
    u_ref: np.ndarray        # (N, m)
    sweeps: int
    change: float            # relative change of P over the last sweep
    closed_loop_multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def N(self) -> int:
        return len(self.K)

    def index(self, t: float) -> int:
        """The grid point nearest to ``t`` (modulo the period)."""
        return int(math.floor((t - self.t0) / self.h + 0.5)) % self.N

    def control(self, t: float, x) -> np.ndarray:
        j = self.index(t)
        return self.u_ref[j] - self.K[j] @ (np.asarray(x, float) - self.x_ref[j]) - self.v[j]

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.closed_loop_multipliers) < 1.0))


def periodic_lqr(Phi, Gam, Q, R, d=None, *, tol: float = 1e-10, max_sweeps: int = 500
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The periodic discrete LQR of ``δx_{j+1} = Φ_j δx_j + Γ_j δu_j + d_j`` (period ``N``),
    cost ``Σ δx'Qδx + δu'Rδu``.

    The Riccati recursion ``P_j = Q + Φ'P_{j+1}(Φ - ΓK_j)``,
    ``K_j = (R + Γ'P_{j+1}Γ)⁻¹Γ'P_{j+1}Φ`` and its affine part
    ``s_j = (Φ - ΓK_j)'(P_{j+1}d_j + s_{j+1})``,
    ``v_j = (R + Γ'P_{j+1}Γ)⁻¹Γ'(P_{j+1}d_j + s_{j+1})``
    run backward over whole periods from ``P = Q, s = 0`` until ``P`` and ``s`` repeat (the
    periodic solution; it exists when the periodic system is stabilizable and detectable).

    Returns ``K (N,m,n), v (N,m), P (N,n,n), s (N,n), sweeps, change``.
    """
    Phi, Gam = np.asarray(Phi, float), np.asarray(Gam, float)
    N, n, m = Gam.shape
    d = np.zeros((N, n)) if d is None else np.asarray(d, float)
    Q, R = np.asarray(Q, float), np.asarray(R, float)
    K, v = np.zeros((N, m, n)), np.zeros((N, m))
    Ps, ss = np.zeros((N, n, n)), np.zeros((N, n))
    P, s = Q.copy(), np.zeros(n)
    change = math.inf
    for sweep in range(1, max_sweeps + 1):
        P_start, s_start = P.copy(), s.copy()
        for j in range(N - 1, -1, -1):
            F, G = Phi[j], Gam[j]
            PG = P @ G
            S = R + G.T @ PG
            rhs = np.column_stack([PG.T @ F, G.T @ (P @ d[j] + s)])
            sol = np.linalg.solve(S, rhs)
            K[j], v[j] = sol[:, :n], sol[:, n]
            Fc = F - G @ K[j]
            s = Fc.T @ (P @ d[j] + s)
            P = Q + F.T @ P @ Fc
            P = 0.5 * (P + P.T)
            Ps[j], ss[j] = P, s
        scale = max(1.0, float(np.max(np.abs(P))))
        change = max(float(np.max(np.abs(P - P_start))) / scale,
                     float(np.max(np.abs(s - s_start))) / max(scale, float(np.max(np.abs(s)))))
        if change < tol:
            break
    return K, v, Ps, ss, sweep, change


def closed_loop_multipliers(Phi, Gam, K) -> np.ndarray:
    """Floquet multipliers of the periodic closed loop ``δx_{j+1} = (Φ_j − Γ_j K_j) δx_j``
    over one period (eigenvalues of the product of its ``N`` factors)."""
    n = Phi.shape[1]
    M = np.eye(n)
    for F, G, k in zip(Phi, Gam, K):
        M = (F - G @ k) @ M
    return np.linalg.eigvals(M)


def sampled_model(model: ModelView, t: float, h: float, x_ref, u_ref, substeps: int = 1
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The discrete affine model ``x(t + h) ≈ Φ x(t) + Γ u + d`` of an FMU over one sample
    with ``u`` held (absolute coordinates).

    The model is linearized (exact Jacobians) at the state ``x_ref`` and the input
    ``u_ref`` at the midpoint time of each of ``substeps`` equal substeps; each substep is
    discretized exactly (:func:`discretize`) and the substeps are composed.

    Parameters
    ----------
    model : ModelView
        The FMU's right-hand side, with ``inputs`` naming the columns of ``Γ``.
    t, h : float
        Start time and length of the sample (FMU time units).
    x_ref : array (n,)
        State at which the model is linearized.
    u_ref : array (m,)
        Inputs (in the order of ``model.inputs``) at which it is linearized.
    substeps : int
        Linearizations per sample.

    Returns
    -------
    Phi : array (n, n)
    Gamma : array (n, m)
    d : array (n,)
    """
    hs = h / substeps
    xm = np.asarray(x_ref, float)
    u_ref = np.asarray(u_ref, float)
    out = None
    for k in range(substeps):
        tm = t + (k + 0.5) * hs
        f, A, B = model.evaluate(tm, xm, u_ref)
        step = discretize(A, B, f - A @ xm - B @ u_ref, hs)
        out = step if out is None else compose(out, step)
    return out
