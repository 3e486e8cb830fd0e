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
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ..cosim.stability import ModelView

__all__ = ["lqr_gain", "discretize", "compose", "sampled_model", "PeriodicGain",
           "periodic_lqr", "closed_loop_multipliers"]

# an array argument: an array or (nested) sequences of numbers, as numpy.asarray takes
_Array = np.ndarray | Sequence


def lqr_gain(A: _Array, B: _Array, Q: _Array, R: _Array
             ) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time LQR gain: ``u = -K x`` for ``x' = A x + B u``, minimizing
    ``∫ x'Qx + u'Ru dt`` (a frozen-time design), from ``control.lqr``.

    Parameters
    ----------
    A : array_like (n, n)
        State matrix (1/time unit of the model).
    B : array_like (n, m)
        Input matrix (state units per input unit and time unit).
    Q : array_like (n, n)
        State weight, symmetric positive semidefinite.
    R : array_like (m, m)
        Input weight, symmetric positive definite.

    Returns
    -------
    K : numpy.ndarray (m, n)
        The feedback gain.
    X : numpy.ndarray (n, n)
        The stabilizing solution of the continuous algebraic Riccati equation.

    Raises
    ------
    control.ControlDimension
        When the shapes of the matrices do not fit.
    numpy.linalg.LinAlgError
        When no stabilizing solution exists (``(A, B)`` not stabilizable).

    Examples
    --------
    The double integrator with unit weights has ``K = [1, √3]``:

    >>> K, X = lqr_gain([[0, 1], [0, 0]], [[0], [1]], [[1, 0], [0, 1]], [[1]])
    >>> K.round(4)
    array([[1.    , 1.7321]])
    """
    import control

    K, X, _ = control.lqr(np.asarray(A, float), np.asarray(B, float), np.asarray(Q, float),
                          np.asarray(R, float))
    return np.asarray(K), np.asarray(X)


def discretize(A: _Array, B: _Array, c: _Array, h: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization of the frozen affine model
    ``x' = A x + B u + c`` over one sample ``h``: ``x(h) = Φ x(0) + Γ u + d``.

    One matrix exponential of the augmented matrix ``[[A, B, c], [0, 0, 0]] h`` (of each,
    for stacks of models).

    Parameters
    ----------
    A : array_like (..., n, n)
        State matrix (1/time unit); leading dimensions stack models.
    B : array_like (..., n, m)
        Input matrix.
    c : array_like (..., n)
        Constant drift (state units per time unit).
    h : float
        Sample length (time units of ``A``).

    Returns
    -------
    Phi : numpy.ndarray (..., n, n)
        State transition ``exp(A h)``.
    Gamma : numpy.ndarray (..., n, m)
        Response to the held input.
    d : numpy.ndarray (..., n)
        Response to the drift.

    Raises
    ------
    ValueError
        When the shapes of ``A``, ``B`` and ``c`` do not fit (numpy's error), or the
        exponential is not finite in double precision (the model grows by more than a
        double holds over one sample: far too fast for the sampling).

    Examples
    --------
    The integrator ``x' = u + 2`` over half a time unit:

    >>> Phi, Gamma, d = discretize([[0.0]], [[1.0]], [2.0], 0.5)
    >>> Phi, Gamma, d
    (array([[1.]]), array([[0.5]]), array([1.]))
    """
    A, B, c = np.asarray(A, float), np.asarray(B, float), np.asarray(c, float)
    n, m = B.shape[-2:]
    M = np.zeros(A.shape[:-2] + (n + m + 1, n + m + 1))
    M[..., :n, :n], M[..., :n, n:n + m], M[..., :n, -1] = A, B, c
    with np.errstate(over="ignore", invalid="ignore"):      # refused below, by name
        E = scipy.linalg.expm(M * h)
    if not np.all(np.isfinite(E)):
        raise ValueError(f"the exact discretization over a sample h = {h:g} is not finite in "
                         f"double precision (largest |A h| entry "
                         f"{float(np.max(np.abs(A))) * abs(h):.3g}): the linearized model "
                         "grows far too fast for the sampling")
    return E[..., :n, :n], E[..., :n, n:n + m], E[..., :n, -1]


def compose(first: tuple[np.ndarray, np.ndarray, np.ndarray],
            second: tuple[np.ndarray, np.ndarray, np.ndarray]
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The affine map ``second ∘ first`` of two sampled models ``x ↦ Φ x + Γ u + d`` with
    the same held input ``u`` (two consecutive substeps of one sample).

    Parameters
    ----------
    first : tuple of numpy.ndarray
        ``(Φ1, Γ1, d1)`` of the earlier substep, shapes ``(n, n), (n, m), (n,)``.
    second : tuple of numpy.ndarray
        ``(Φ2, Γ2, d2)`` of the later substep.

    Returns
    -------
    tuple of numpy.ndarray
        ``(Φ2 Φ1, Φ2 Γ1 + Γ2, Φ2 d1 + d2)``.

    Examples
    --------
    >>> import numpy as np
    >>> compose((np.array([[2.0]]), np.array([[1.0]]), np.array([0.0])),
    ...         (np.array([[3.0]]), np.array([[1.0]]), np.array([1.0])))
    (array([[6.]]), array([[4.]]), array([1.]))
    """
    P1, G1, d1 = first
    P2, G2, d2 = second
    return P2 @ P1, P2 @ G1 + G2, P2 @ d1 + d2


@dataclass
class PeriodicGain:
    """A periodic LQR control law ``u_j = u_ref_j - K_j (x - x_ref_j) - v_j`` on the time
    grid ``t0 + j h`` (``j`` taken modulo ``N``), with the cost-to-go
    ``V_j(δx) = δx'P_j δx + 2 s_j'δx``: the solution of :func:`periodic_lqr` held as a
    control law.

    Parameters
    ----------
    K : numpy.ndarray (N, m, n)
        Feedback gains, one per grid point.
    v : numpy.ndarray (N, m)
        Feed-forward that rejects the periodic drift ``d`` of the model (input units).
    P : numpy.ndarray (N, n, n)
        Quadratic part of the cost-to-go.
    s : numpy.ndarray (N, n)
        Linear part of the cost-to-go.
    t0 : float
        Time of grid point 0 (time units of the model).
    h : float
        Grid spacing, the sample length (time units).
    x_ref : numpy.ndarray (N, n)
        Reference states at the grid points (state units).
    u_ref : numpy.ndarray (N, m)
        Reference inputs at the grid points (input units).
    sweeps : int
        Backward sweeps over the period the Riccati recursion ran.
    change : float
        Relative change of ``P`` and ``s`` over the last sweep.
    closed_loop_multipliers : numpy.ndarray
        Floquet multipliers of the sampled closed loop over one period
        (:func:`closed_loop_multipliers`); empty when not computed.

    Examples
    --------
    >>> import numpy as np
    >>> Phi, Gam = np.full((2, 1, 1), 1.1), np.full((2, 1, 1), 0.1)
    >>> K, v, P, s, sweeps, change = periodic_lqr(Phi, Gam, np.eye(1), np.eye(1))
    >>> gain = PeriodicGain(K, v, P, s, 0.0, 0.5, np.zeros((2, 1)), np.zeros((2, 1)),
    ...                     sweeps, change, closed_loop_multipliers(Phi, Gam, K))
    >>> gain.N, gain.index(0.6), gain.stable
    (2, 1, True)
    >>> gain.control(0.0, [1.0]).round(4)
    array([-2.2606])
    """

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
        """The number of grid points per period."""
        return len(self.K)

    def index(self, t: float) -> int:
        """The grid point nearest to a time (modulo the period).

        Parameters
        ----------
        t : float
            Time (time units of the grid).

        Returns
        -------
        int
            ``j`` in ``0 … N-1``, with ``t0 + j h`` nearest to ``t`` modulo ``N h``.
        """
        return int(math.floor((t - self.t0) / self.h + 0.5)) % self.N

    def control(self, t: float, x: _Array) -> np.ndarray:
        """The input the law commands at a time and state.

        Parameters
        ----------
        t : float
            Time (time units of the grid); the nearest grid point's gain is used.
        x : array_like (n,)
            Measured state (state units).

        Returns
        -------
        numpy.ndarray (m,)
            ``u_ref_j - K_j (x - x_ref_j) - v_j`` (input units).
        """
        j = self.index(t)
        return self.u_ref[j] - self.K[j] @ (np.asarray(x, float) - self.x_ref[j]) - self.v[j]

    @property
    def stable(self) -> bool:
        """Whether every closed-loop Floquet multiplier lies inside the unit circle
        (``True`` also when none were computed)."""
        return bool(np.all(np.abs(self.closed_loop_multipliers) < 1.0))


def periodic_lqr(Phi: _Array, Gam: _Array, Q: _Array, R: _Array,
                 d: _Array | None = None, *, tol: float = 1e-10, max_sweeps: int = 500
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The periodic discrete LQR of ``δx_{j+1} = Φ_j δx_j + Γ_j δu_j + d_j`` (period ``N``),
    cost ``Σ δx'Qδx + δu'Rδu``.

    The Riccati recursion ``P_j = Q + Φ'P_{j+1}(Φ - ΓK_j)``,
    ``K_j = (R + Γ'P_{j+1}Γ)⁻¹Γ'P_{j+1}Φ`` and its affine part
    ``s_j = (Φ - ΓK_j)'(P_{j+1}d_j + s_{j+1})``,
    ``v_j = (R + Γ'P_{j+1}Γ)⁻¹Γ'(P_{j+1}d_j + s_{j+1})``
    run backward over whole periods from ``P = Q, s = 0`` until ``P`` and ``s`` repeat (the
    periodic solution; it exists when the periodic system is stabilizable and detectable).
    With constant matrices (``N = 1``) it is the gain of ``control.dlqr``.

    Parameters
    ----------
    Phi : array_like (N, n, n)
        State transitions of the ``N`` samples of one period.
    Gam : array_like (N, n, m)
        Input matrices of the samples.
    Q : array_like (n, n)
        State weight, symmetric positive semidefinite.
    R : array_like (m, m)
        Input weight, symmetric positive definite.
    d : array_like (N, n), optional
        Drift of each sample (state units); zero when omitted.
    tol : float
        Relative change of ``P`` and ``s`` over one sweep at which the recursion stops.
    max_sweeps : int
        Most backward sweeps over the period.

    Returns
    -------
    K : numpy.ndarray (N, m, n)
        Feedback gains.
    v : numpy.ndarray (N, m)
        Feed-forward against the drift.
    P : numpy.ndarray (N, n, n)
        Quadratic cost-to-go.
    s : numpy.ndarray (N, n)
        Linear cost-to-go.
    sweeps : int
        Sweeps run.
    change : float
        Relative change over the last sweep (``>= tol`` when ``max_sweeps`` ran out; the
        caller decides whether that is converged enough).

    Raises
    ------
    numpy.linalg.LinAlgError
        When ``R + Γ'PΓ`` is singular.

    Examples
    --------
    The scalar unstable sample ``δx' = 1.1 δx + 0.1 δu`` repeated twice per period:

    >>> import numpy as np
    >>> Phi, Gam = np.full((2, 1, 1), 1.1), np.full((2, 1, 1), 0.1)
    >>> K, v, P, s, sweeps, change = periodic_lqr(Phi, Gam, np.eye(1), np.eye(1))
    >>> K.ravel().round(4), change < 1e-10
    (array([2.2606, 2.2606]), True)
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


def closed_loop_multipliers(Phi: np.ndarray, Gam: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Floquet multipliers of the sampled periodic closed loop
    ``δx_{j+1} = (Φ_j − Γ_j K_j) δx_j`` over one period: the eigenvalues of the product of
    its ``N`` factors. The loop is stable when all lie inside the unit circle.

    Parameters
    ----------
    Phi : numpy.ndarray (N, n, n)
        State transitions of the samples.
    Gam : numpy.ndarray (N, n, m)
        Input matrices of the samples.
    K : numpy.ndarray (N, m, n)
        Feedback gains (as from :func:`periodic_lqr`).

    Returns
    -------
    numpy.ndarray (n,)
        The multipliers (complex in general).

    Examples
    --------
    >>> import numpy as np
    >>> Phi, Gam = np.full((2, 1, 1), 1.1), np.full((2, 1, 1), 0.1)
    >>> K = periodic_lqr(Phi, Gam, np.eye(1), np.eye(1))[0]
    >>> abs(closed_loop_multipliers(Phi, Gam, K)).round(4)
    array([0.7638])
    """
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
