"""Model-predictive control of the tether current: a sparse QP solved by OSQP every update.

:class:`LTVQP` is the QP of a linear time-varying prediction model::

    x_{j+1} = Φ_j x_j + Γ_j u_j + d_j,   j = 0 … N−1,   x_0 = measured state
    min Σ_{j<N} (x_j − r)'Q(x_j − r) + (u_j − u_ref)'R(u_j − u_ref)
        + (x_N − r)'P_N(x_N − r) + 2 s_N'(x_N − r)
    s.t. G u_j ≤ g                       (the current-magnitude polytope)
         |u_j − u_{j−1}| ≤ Δ (u_{−1} = the input applied now)   (the current slew rate)

in the variables ``z = (x_0 … x_N, u_0 … u_{N−1})``. It is set up once with a fixed sparsity
pattern (every entry of the Φ_j, Γ_j and P_N blocks is stored, even when zero); each solve
only updates the values of the matrices and vectors (OSQP's ``update()``) and warm-starts
OSQP from the previous solution shifted by one stage.

:class:`CurrentMPC` uses it for the spinning tether's spin plane: the prediction model is
``SpinPlaneAveraged`` linearized (directional derivatives) along the predicted trajectory —
the previous plan shifted by one update, re-linearized at every stage midpoint (one
real-time iteration per update; several at the first) — the inputs are the current
harmonics ``(I0, I_c, I_s)``, the terminal cost is the periodic LQR's cost-to-go
(:class:`spintether_fmu.controllers.lqr.SpinAxisLQR`, same weights), and the magnitude constraint is an
inscribed polygon of the peak-current bound ``|I0| + sqrt(I_c² + I_s²) ≤ I_max``.

Each update records the solver status (:attr:`CurrentMPC.history`). When OSQP does not
solve (infeasible, iteration limit, …) the controller falls back to the previous plan's
next input, then (plan used up) to the saturated LQR; whatever the source, the command is
projected onto the magnitude and slew bounds before it is sent (where both cannot hold —
an input already outside the magnitude bound — the magnitude bound wins).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..checks import count, number, optional_number
from .lqr import SpinAxisLQR
from .spin import SPIN_INPUTS, SpinController, bound_command

__all__ = ["LTVQP", "QPSolution", "current_polytope", "CurrentMPC"]

# an array argument: an array or (nested) sequences of numbers, as numpy.asarray takes
_Array = np.ndarray | Sequence

#: OSQP statuses whose solution is used
_ACCEPTED = ("solved",)


def current_polytope(inputs: Sequence[str], limit: float, sides: int = 8,
                     vertex: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(G, g)`` with ``G u ≤ g`` ⇒ peak current ``|I0| + sqrt(I_c² + I_s²) ≤ limit``.

    The harmonic pair ``(I_c, I_s)`` is kept inside a regular ``sides``-gon inscribed in the
    disc of radius ``limit − |I0|`` (rows ``±I0 + cos α I_c + sin α I_s ≤ limit cos(π/sides)``,
    face normals ``α = vertex + π/sides + 2πk/sides``), a vertex pointing at the angle
    ``vertex`` of ``(I_c, I_s)``: exact in that direction, conservative by at most
    ``1 − cos(π/sides)`` elsewhere (7.6 % at 8 sides). Fewer sides converge faster in OSQP
    (nearly parallel rows slow ADMM down: 16 sides take about twice the iterations of 8).
    Without a second harmonic among ``inputs`` the rows are ``±I0 ≤ limit``.

    Parameters
    ----------
    inputs : sequence of str
        The names of the entries of ``u``, from
        :data:`~spintether_fmu.controllers.spin.SPIN_INPUTS`.
    limit : float
        Largest peak current over a spin [A].
    sides : int
        Sides of the polygon.
    vertex : float
        Angle of ``(I_c, I_s)`` a vertex points at [rad].

    Returns
    -------
    G : numpy.ndarray (p, m)
        Constraint rows, ``p = 2 sides`` with ``current`` among ``inputs`` (else ``sides``).
    g : numpy.ndarray (p,)
        Their bounds [A].

    Examples
    --------
    >>> G, g = current_polytope(["current"], 2.0)
    >>> G.ravel(), g
    (array([ 1., -1.]), array([2., 2.]))
    >>> G, g = current_polytope(["current", "current_cos2phi", "current_sin2phi"], 2.0)
    >>> G.shape, round(float(g[0]), 4)
    ((16, 3), 1.8478)
    """
    names = list(inputs)
    m = len(names)
    has0, has2 = "current" in names, "current_cos2phi" in names or "current_sin2phi" in names
    rows = []
    signs = (1.0, -1.0) if has0 else (0.0,)
    angles = (vertex + math.pi / sides + 2 * math.pi * np.arange(sides) / sides) if has2 \
        else [None]
    for sgn in signs:
        for a in angles:
            row = np.zeros(m)
            if has0:
                row[names.index("current")] = sgn
            if a is not None:
                if "current_cos2phi" in names:
                    row[names.index("current_cos2phi")] = math.cos(a)
                if "current_sin2phi" in names:
                    row[names.index("current_sin2phi")] = math.sin(a)
            rows.append(row)
    G = np.array(rows)
    g = np.full(len(rows), limit * (math.cos(math.pi / sides) if has2 else 1.0))
    return G, g


@dataclass
class QPSolution:
    """One solve of :class:`LTVQP`: OSQP's status and the plan.

    Parameters
    ----------
    status : str
        OSQP's status (e.g. ``"solved"``, ``"maximum iterations reached"``); only
        ``"solved"`` with a finite solution gives a plan.
    status_val : int
        OSQP's status code.
    iterations : int
        ADMM iterations taken.
    solve_seconds : float
        Wall time of OSQP's solve [s].
    x : numpy.ndarray (N+1, n) or None
        Predicted states (unscaled), None when not solved.
    u : numpy.ndarray (N, m) or None
        Planned inputs (unscaled), None when not solved.
    objective : float
        Cost of the plan (unscaled), NaN when not solved.
    """

    status: str
    status_val: int
    iterations: int
    solve_seconds: float
    x: np.ndarray | None          # (N+1, n) predicted states, None when not solved
    u: np.ndarray | None          # (N, m) planned inputs
    objective: float


class LTVQP:
    """The MPC QP above, set up once for OSQP (see the module docstring).

    Parameters
    ----------
    n, m, N : int
        State and input dimensions, horizon.
    Q, R : arrays
        Stage weights.
    G, g : arrays
        Input polytope ``G u ≤ g`` (every stage).
    slew : array or None
        Largest change ``Δ`` of each input per stage (None: no slew constraint).
    x_scale, u_scale : arrays, optional
        Typical sizes of the states and inputs: OSQP works on ``x/x_scale``, ``u/u_scale``
        (a change of variables that leaves the solution unchanged and makes the problem
        well conditioned for a first-order method; Bryson weights are then identities).
    settings : dict
        OSQP settings (defaults: eps 1e-6, polish, warm start).

    Raises
    ------
    ValueError
        When a dimension is not a whole number in range, a matrix is not numeric, finite
        and of its shape, or a scale is not positive.

    Examples
    --------
    The scalar integrator ``x⁺ = x + u`` from ``x0 = 2`` over two stages, ``|u| ≤ 0.5``:

    >>> import numpy as np
    >>> qp = LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5])
    >>> sol = qp.solve([2.0], np.ones((2, 1, 1)), np.ones((2, 1, 1)), np.zeros((2, 1)),
    ...                0.0, 0.0, [[1.0]], [0.0], [0.0])
    >>> sol.status, sol.u.ravel().round(3), sol.x.ravel().round(3)
    ('solved', array([-0.5, -0.5]), array([2. , 1.5, 1. ]))
    """

    def __init__(self, n: int, m: int, N: int, Q, R, G, g, slew=None, x_scale=None,
                 u_scale=None, **settings):
        self.n, self.m = count("n", n, maximum=1000), count("m", m, maximum=1000)
        self.N = count("N", N, maximum=4096)
        n, m = self.n, self.m
        try:
            self.Q, self.R = np.asarray(Q, float), np.asarray(R, float)
            self.G, self.g = np.asarray(G, float), np.asarray(g, float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise ValueError(f"Q, R, G and g must be numeric arrays ({exc})") from None
        for name, arr, shape in (("Q", self.Q, (n, n)), ("R", self.R, (m, m))):
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be a finite {shape[0]}x{shape[1]} matrix, not "
                                 f"shape {arr.shape}")
        if self.G.ndim != 2 or self.G.shape[1] != m or self.g.shape != (self.G.shape[0],):
            raise ValueError(f"G must be p x {m} and g of length p (shapes {self.G.shape}, "
                             f"{self.g.shape})")
        self.slew = None if slew is None else np.broadcast_to(np.asarray(slew, float), (m,))
        self.x_scale = np.ones(n) if x_scale is None else np.broadcast_to(
            np.asarray(x_scale, float), (n,)).copy()
        self.u_scale = np.ones(m) if u_scale is None else np.broadcast_to(
            np.asarray(u_scale, float), (m,)).copy()
        if np.any(self.x_scale <= 0) or np.any(self.u_scale <= 0):
            raise ValueError("x_scale and u_scale must be > 0")
        self.nx, self.nz = (N + 1) * n, (N + 1) * n + N * m
        Dx, Du = np.diag(self.x_scale), np.diag(self.u_scale)
        Qs, Rs = Dx @ self.Q @ Dx, Du @ self.R @ Du
        # cost normalization: the solution does not change, OSQP's tolerances become relative
        self.cost_scale = 1.0 / max(float(np.max(np.abs(Qs))), float(np.max(np.abs(Rs))))
        self.settings = dict(eps_abs=1e-6, eps_rel=1e-6, max_iter=10000, polishing=True,
                             warm_starting=True, verbose=False)
        self.settings.update(settings)
        self._build()
        self._const = self._constants()
        self._solver = None
        self._last_z = self._last_y = None

    # -- index helpers --------------------------------------------------------------------

    def xi(self, j: int) -> slice:
        """Where the state of a stage sits in the variables ``z``.

        Parameters
        ----------
        j : int
            Stage, ``0 … N``.

        Returns
        -------
        slice
            The entries of ``x_j`` in ``z``.
        """
        return slice(j * self.n, (j + 1) * self.n)

    def ui(self, j: int) -> slice:
        """Where the input of a stage sits in the variables ``z``.

        Parameters
        ----------
        j : int
            Stage, ``0 … N−1``.

        Returns
        -------
        slice
            The entries of ``u_j`` in ``z``.
        """
        return slice(self.nx + j * self.m, self.nx + (j + 1) * self.m)

    # -- the fixed pattern ----------------------------------------------------------------

    def _build(self) -> None:
        n, m, N = self.n, self.m, self.N
        rows, cols = [], []

        def block(r0, c0, nr, nc):
            rr, cc = np.meshgrid(np.arange(nr), np.arange(nc), indexing="ij")
            rows.extend((r0 + rr).ravel())
            cols.extend((c0 + cc).ravel())

        r = 0
        block(r, 0, n, n)                             # x_0 = x0 (identity: stored densely)
        r += n
        self._dyn_rows = r
        for j in range(N):                            # x_{j+1} - Φ x_j - Γ u_j = d_j
            block(r, self.xi(j).start, n, n)
            block(r, self.xi(j + 1).start, n, n)
            block(r, self.ui(j).start, n, m)
            r += n
        self._poly_rows = r
        p = len(self.g)
        for j in range(N):                            # G u_j <= g
            block(r, self.ui(j).start, p, m)
            r += p
        self._slew_rows = r
        if self.slew is not None:
            for j in range(N):                        # u_j - u_{j-1}
                block(r, self.ui(j).start, m, m)
                if j > 0:
                    block(r, self.ui(j - 1).start, m, m)
                r += m
        self.n_rows = r
        # the slew rows' values: +I for u_j, -I for u_{j-1} (constant)
        eye_m = np.eye(m).ravel()
        self._slew_values = np.concatenate([eye_m] + [np.concatenate([eye_m, -eye_m])
                                                      for _ in range(N - 1)])
        rows, cols = np.asarray(rows), np.asarray(cols)
        pattern = sp.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                                shape=(r, self.nz))
        # entry (rows[k], cols[k]) is stored at CSC data position p where _a_entry[p] = k
        self._a_entry = pattern.data.astype(int) - 1
        self._a_rows, self._a_cols = rows, cols
        self._A = pattern
        # cost pattern: block diagonal, upper triangle
        prow, pcol = [], []
        for j in range(N + 1):
            o = self.xi(j).start
            for a in range(n):
                for b in range(a, n):
                    prow.append(o + a)
                    pcol.append(o + b)
        for j in range(N):
            o = self.ui(j).start
            for a in range(m):
                for b in range(a, m):
                    prow.append(o + a)
                    pcol.append(o + b)
        prow, pcol = np.asarray(prow), np.asarray(pcol)
        Ppat = sp.csc_matrix((np.arange(1, len(prow) + 1, dtype=float), (prow, pcol)),
                             shape=(self.nz, self.nz))
        self._p_entry = Ppat.data.astype(int) - 1
        self._p_rows, self._p_cols = prow, pcol
        self._P = Ppat

    # -- the numbers of one instance -------------------------------------------------------

    def matrices(self, x0: _Array, Phi: _Array, Gam: _Array, d: _Array, r: _Array,
                 u_ref: _Array, P_N: _Array, s_N: _Array, u_prev: _Array,
                 G_stages: _Array | None = None, first_slew: _Array | None = None
                 ) -> tuple[sp.csc_matrix, np.ndarray, sp.csc_matrix, np.ndarray, np.ndarray]:
        """``(P, q, A, l, u)`` of OSQP's ``min ½z'Pz + q'z, l ≤ Az ≤ u`` for this instance,
        in the scaled variables ``z = (x/x_scale, u/u_scale)`` (``P`` upper triangular,
        times ``cost_scale``). ``G_stages`` (N, p, m) replaces the polytope matrix stage by
        stage (same rows, other values: the sparsity stays); ``first_slew`` replaces ``Δ``
        for the first move (the time since the last applied input may differ from a
        stage).

        Parameters
        ----------
        x0 : array_like (n,)
            Measured state, ``x_0``.
        Phi : array_like (N, n, n)
            State transitions of the stages.
        Gam : array_like (N, n, m)
            Input matrices of the stages.
        d : array_like (N, n)
            Drifts of the stages.
        r : array_like (n,) or (N+1, n)
            Reference state (one for all stages, or per stage).
        u_ref : array_like (m,) or (N, m)
            Reference input.
        P_N : array_like (n, n)
            Terminal cost matrix (symmetrized).
        s_N : array_like (n,)
            Linear terminal cost.
        u_prev : array_like (m,)
            The input applied now, ``u_{−1}`` of the first slew constraint (not used
            without a slew constraint).
        G_stages : array_like (N, p, m), optional
            Polytope matrix per stage (the rows of ``G``, other values).
        first_slew : array_like (m,), optional
            Largest change of each input at the first move (default ``slew``).

        Returns
        -------
        P : scipy.sparse.csc_matrix (nz, nz)
            Cost matrix, upper triangle.
        q : numpy.ndarray (nz,)
            Linear cost.
        A : scipy.sparse.csc_matrix (rows, nz)
            Constraint matrix: initial state, dynamics, polytopes, slew.
        l, u : numpy.ndarray (rows,)
            Constraint bounds.

        Examples
        --------
        >>> import numpy as np
        >>> qp = LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5])
        >>> P, q, A, l, u = qp.matrices([2.0], np.ones((2, 1, 1)), np.ones((2, 1, 1)),
        ...                             np.zeros((2, 1)), 0.0, 0.0, [[1.0]], [0.0], [0.0])
        >>> P.shape, A.shape
        ((5, 5), (7, 5))
        """
        Pdata, q, Adata, l, u = self.values(x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev,
                                            G_stages, first_slew)
        Pcsc, Acsc = self._P.copy(), self._A.copy()
        Pcsc.data, Acsc.data = Pdata, Adata
        return Pcsc, q, Acsc, l, u

    def values(self, x0: _Array, Phi: _Array, Gam: _Array, d: _Array, r: _Array,
               u_ref: _Array, P_N: _Array, s_N: _Array, u_prev: _Array,
               G_stages: _Array | None = None, first_slew: _Array | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`matrices`, with the CSC data arrays of ``P`` and ``A`` (fixed
        pattern) instead of the matrices: whole-horizon array operations into templates of
        the constant entries, no loop over the stages.

        Parameters
        ----------
        x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev, G_stages, first_slew
            The instance, as in :meth:`matrices`.

        Returns
        -------
        Px : numpy.ndarray
            The data array of ``P`` in its CSC order.
        q : numpy.ndarray (nz,)
            Linear cost.
        Ax : numpy.ndarray
            The data array of ``A`` in its CSC order.
        l, u : numpy.ndarray (rows,)
            Constraint bounds.
        """
        n, m, N = self.n, self.m, self.N
        c = self._const
        sx, su = self.x_scale, self.u_scale
        r = np.broadcast_to(np.asarray(r, float), (N + 1, n)) / sx
        u_ref = np.broadcast_to(np.asarray(u_ref, float), (N, m)) / su
        PN = 0.5 * (np.asarray(P_N, float) + np.asarray(P_N, float).T) * c["sxx"]
        Pdata = c["P"].copy()
        Pdata[c["P_N"]] = 2 * self.cost_scale * PN[c["triu"]]
        q = np.empty(self.nz)
        q[: N * n] = (r[:N] @ c["Q2"]).ravel()
        q[N * n: self.nx] = -2 * self.cost_scale * (PN @ r[N] - np.asarray(s_N, float) * sx)
        q[self.nx:] = (u_ref @ c["R2"]).ravel()
        Adata = c["A"].copy()
        Adata[c["Phi"]] = (np.asarray(Phi, float) * c["phi_scale"]).ravel()
        Adata[c["Gam"]] = (np.asarray(Gam, float) * c["gam_scale"]).ravel()
        if G_stages is not None:
            Adata[c["G"]] = (np.asarray(G_stages, float) * su).ravel()
        l, u = c["l"].copy(), c["u"].copy()
        u[self._poly_rows: self._slew_rows] = np.tile(self.g, N)     # g may change
        l[:n] = u[:n] = np.asarray(x0, float) / sx
        l[n: n + N * n] = u[n: n + N * n] = (np.asarray(d, float) / sx).ravel()
        if self.slew is not None:
            d0 = self.slew / su if first_slew is None else np.asarray(first_slew, float) / su
            u0 = np.asarray(u_prev, float) / su
            k = self._slew_rows
            l[k: k + m], u[k: k + m] = u0 - d0, u0 + d0
        return Pdata, q, Adata, l, u

    def _constants(self) -> dict:
        """The instance-independent parts of :meth:`values`: templates of the data arrays
        (in CSC order) and the positions of the changing blocks in them."""
        n, m, N, p = self.n, self.m, self.N, len(self.g)
        sx, su = self.x_scale, self.u_scale
        Qs, Rs = self.Q * np.outer(sx, sx), self.R * np.outer(su, su)
        ix, iu = np.triu_indices(n), np.triu_indices(m)
        where_a = np.empty_like(self._a_entry)          # entry k -> its CSC data position
        where_a[self._a_entry] = np.arange(len(self._a_entry))
        where_p = np.empty_like(self._p_entry)
        where_p[self._p_entry] = np.arange(len(self._p_entry))
        # A's entries in _build order: x0 identity, per stage (Phi, identity, Gam), the
        # polytopes, the slew rows
        stage = 2 * n * n + n * m
        k0 = n * n + np.arange(N)[:, None] * stage
        phi = (k0 + np.arange(n * n)).ravel()
        gam = (k0 + 2 * n * n + np.arange(n * m)).ravel()
        g0 = n * n + N * stage
        entries = [np.eye(n).ravel(),
                   np.hstack([np.zeros((N, n * n)), np.tile(np.eye(n).ravel(), (N, 1)),
                              np.zeros((N, n * m))]).ravel(),
                   np.tile((self.G * su).ravel(), N)]
        if self.slew is not None:
            entries.append(self._slew_values)
        A = np.concatenate(entries)[self._a_entry]
        P = np.concatenate([np.tile(2 * Qs[ix], N), np.zeros(len(ix[0])),
                            np.tile(2 * Rs[iu], N)])[self._p_entry] * self.cost_scale
        l, u = np.full(self.n_rows, -np.inf), np.full(self.n_rows, np.inf)
        if self.slew is not None:
            ds = self.slew / su
            l[self._slew_rows:] = np.tile(-ds, N)
            u[self._slew_rows:] = np.tile(ds, N)
        return {"A": A, "P": P, "l": l, "u": u, "triu": ix, "sxx": np.outer(sx, sx),
                "Phi": where_a[phi], "Gam": where_a[gam],
                "G": where_a[g0 + np.arange(N * p * m)],
                "P_N": where_p[N * len(ix[0]) + np.arange(len(ix[0]))],
                "phi_scale": -np.outer(1 / sx, sx), "gam_scale": -np.outer(1 / sx, su),
                "Q2": -2 * self.cost_scale * Qs, "R2": -2 * self.cost_scale * Rs}

    def solve(self, x0: _Array, Phi: _Array, Gam: _Array, d: _Array, r: _Array,
              u_ref: _Array, P_N: _Array, s_N: _Array, u_prev: _Array,
              warm: tuple[np.ndarray, np.ndarray] | None = None,
              G_stages: _Array | None = None, first_slew: _Array | None = None
              ) -> QPSolution:
        """Solve one instance (set up OSQP at the first call, ``update()`` afterwards).

        Parameters
        ----------
        x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev, G_stages, first_slew
            The instance, as in :meth:`matrices`.
        warm : tuple of numpy.ndarray, optional
            ``(z, y)`` (scaled primal and dual vectors) to warm-start from; default: the
            previous solution shifted by one stage (:meth:`shifted`).

        Returns
        -------
        QPSolution
            OSQP's status and, when solved, the predicted states and planned inputs. A
            failed solve is reported in the status, not raised.

        Examples
        --------
        See :class:`LTVQP`.
        """
        import osqp

        if self._solver is None:
            P, q, A, l, u = self.matrices(x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev,
                                          G_stages, first_slew)
            self._solver = osqp.OSQP()
            self._solver.setup(P, q, A, l, u, **self.settings)
        else:
            Px, q, Ax, l, u = self.values(x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev,
                                          G_stages, first_slew)
            self._solver.update(q=q, l=l, u=u, Px=Px, Ax=Ax)
        if warm is None and self._last_z is not None:
            warm = self.shifted(self._last_z, self._last_y)
        if warm is not None:
            self._solver.warm_start(x=warm[0], y=warm[1])
        t0 = time.perf_counter()
        res = self._solver.solve(raise_error=False)
        seconds = time.perf_counter() - t0
        status = str(res.info.status)
        if status in _ACCEPTED and res.x is not None and np.all(np.isfinite(res.x)):
            z = np.asarray(res.x)
            self._last_z, self._last_y = z.copy(), np.asarray(res.y).copy()
            xs = z[: self.nx].reshape(self.N + 1, self.n) * self.x_scale
            us = z[self.nx:].reshape(self.N, self.m) * self.u_scale
            obj = float(res.info.obj_val) / self.cost_scale
        else:
            xs = us = None
            obj = math.nan
        return QPSolution(status, int(res.info.status_val), int(res.info.iter), seconds, xs,
                          us, obj)

    def shifted(self, z: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Primal and dual vectors moved one stage ahead (last stage repeated): the warm
        start of the next update.

        Parameters
        ----------
        z : numpy.ndarray (nz,)
            Primal vector ``(x_0 … x_N, u_0 … u_{N−1})``.
        y : numpy.ndarray (rows,)
            Dual vector, one entry per constraint row.

        Returns
        -------
        zs, ys : numpy.ndarray
            The shifted copies (the initial-state duals are kept).

        Examples
        --------
        >>> import numpy as np
        >>> qp = LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5])
        >>> qp.shifted(np.arange(5.0), np.zeros(qp.n_rows))[0]
        array([1., 2., 2., 4., 4.])
        """
        n, m, N = self.n, self.m, self.N
        zs = z.copy()
        xs = z[: self.nx].reshape(N + 1, n)
        us = z[self.nx:].reshape(N, m)
        zs[: self.nx] = np.vstack([xs[1:], xs[-1:]]).ravel()
        zs[self.nx:] = np.vstack([us[1:], us[-1:]]).ravel()
        ys = y.copy()
        p = len(self.g)
        for start, size in ((self._dyn_rows, n), (self._poly_rows, p)):
            blk = y[start:start + N * size].reshape(N, size)
            ys[start:start + N * size] = np.vstack([blk[1:], blk[-1:]]).ravel()
        if self.slew is not None:
            blk = y[self._slew_rows:self._slew_rows + N * m].reshape(N, m)
            ys[self._slew_rows:self._slew_rows + N * m] = np.vstack([blk[1:], blk[-1:]]).ravel()
        return zs, ys


class CurrentMPC(SpinController):
    """Spin-plane MPC of the spinning tether's current (see the module docstring).

    Parameters
    ----------
    horizon : int
        Prediction horizon, in updates (``h = 2π/updates_per_orbit`` each).
    slew_rate_limit : float or None
        Largest rate of change of each harmonic amplitude [A per rad of ν].
    pointing_scale, spin_rate_scale, current_scale : float
        The weights (as :class:`spintether_fmu.controllers.lqr.SpinAxisLQR`, whose Riccati solution gives
        the terminal cost).
    first_iterations : int
        Re-linearizations at the first update (no previous plan to linearize along).
    relinearize : float
        How far a stage's linearization point may move (in the QP's scales) before the
        stage is linearized again (see :meth:`stage_models`); 0: every stage at every
        update.
    polygon_sides : int
        Sides of the polygon approximating the peak-current disc.
    osqp : dict
        OSQP settings (default: eps_abs = eps_rel = 1e-4, no polishing: polishing costs a
        factorization per solve and changes the commands by less than 1% of the limit;
        1e-3 would take a third of the ADMM iterations with the same pointing on the slew
        of bench_mpc, but meets the slew and magnitude bounds only to that tolerance).
    **options
        The keywords of :class:`~spintether_fmu.controllers.spin.SpinController` (orbit,
        commanded normal and spin rate, ``nominal_current`` and ``current_limit`` [A],
        ``inputs``, ``updates_per_orbit``, ``plant``, ...), shared with the terminal
        :class:`~spintether_fmu.controllers.lqr.SpinAxisLQR`.

    Attributes
    ----------
    lqr : SpinAxisLQR
        The LQR of the terminal cost and of the fallback.
    qp : LTVQP
        The QP solved at every update.
    history : list of dict
        Per update: ``nu``, OSQP ``status``, ``iterations``, ``solve_seconds``,
        ``update_seconds``, the ``source`` of the command (``"qp"``, ``"previous plan"``,
        ``"saturated LQR"``) and how much the bounds ``clipped`` it [A].
    linearizations : int
        Stage linearizations of the FMU in this run.

    Raises
    ------
    ValueError
        When an argument is out of range or of the wrong kind (the message names it), or
        the terminal LQR has no design.

    Notes
    -----
    No example here: the design builds and linearizes the ``SpinPlaneAveraged`` FMU and
    every update solves a QP; ``tests/test_controllers_mpc.py`` shows it in closed loop.
    Call :meth:`close` when done (it holds the FMU open).

    Real time: the matrices are a few times ten; a multithreaded BLAS only adds wake-up
    latency to them (OPENBLAS_NUM_THREADS=1 took scipy's 8x8 expm from milliseconds to
    64 us on a loaded 2-core machine).
    """

    def __init__(self, *, horizon: int = 16, slew_rate_limit: float | None = None,
                 pointing_scale: float = math.radians(1.0), spin_rate_scale: float = 0.0,
                 current_scale: float | None = None, first_iterations: int = 3,
                 polygon_sides: int = 8, osqp: dict | None = None, relinearize: float = 1.0,
                 **options):
        super().__init__(**options)
        self.relinearize = number("relinearize", relinearize, nonnegative=True)
        self.horizon = count("horizon", horizon, maximum=4096)
        self.slew_rate_limit = optional_number("slew_rate_limit", slew_rate_limit, positive=True)
        first_iterations = count("first_iterations", first_iterations, maximum=100)
        polygon_sides = count("polygon_sides", polygon_sides, minimum=3, maximum=360)
        if osqp is not None and not isinstance(osqp, Mapping):
            raise ValueError(f"osqp = {osqp!r} must be a mapping of OSQP settings")
        self.lqr = SpinAxisLQR(pointing_scale=pointing_scale, spin_rate_scale=spin_rate_scale,
                               current_scale=current_scale, **options)
        nd = self.lqr.n_design          # the LQR leaves Ω out when it cannot steer it
        self.Q = np.zeros((4, 4))
        self.Q[:nd, :nd] = self.lqr.Q
        self.R = self.lqr.R
        self.polygon_sides = int(polygon_sides)
        G, g = current_polytope(self.inputs, self.current_limit, self.polygon_sides)
        slew = None if self.slew_rate_limit is None else self.slew_rate_limit * self.h
        x_scale = [pointing_scale] * 3 + [spin_rate_scale or 1.0]
        u_scale = self.current_limit if current_scale is None else current_scale
        self.qp = LTVQP(4, len(self.inputs), self.horizon, self.Q, self.R, G, g, slew,
                        x_scale=x_scale, u_scale=u_scale,
                        **{"eps_abs": 1e-4, "eps_rel": 1e-4, "polishing": False,
                           **(osqp or {})})
        self.first_iterations = int(first_iterations)
        self.model = self.averaged_model()
        self._cols = [SPIN_INPUTS.index(n) for n in self.inputs]
        self.history: list[dict] = []
        self._plan = None

    def reset(self, t0: float) -> None:
        """Start a run: as
        :meth:`~spintether_fmu.controllers.spin.SpinController.reset`; the history, the
        plan, the kept stage models and the QP's warm start are cleared.

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units; not used).
        """
        super().reset(t0)
        self.history = []
        self._plan = None          # (ν of the plan, predicted x, planned u)
        self._stages = {}          # stage start (in units of h) -> (x, u, (F, G, c))
        self.linearizations = 0
        if hasattr(self, "qp"):
            self.qp._last_z = self.qp._last_y = None

    # -- the prediction model -------------------------------------------------------------

    def prediction_model(self, nu: float, x_bar: np.ndarray, u_bar: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The prediction model ``(Φ_j, Γ_j, d_j)`` over the horizon from ``ν``, linearized
        at the midpoints of a predicted trajectory (see :meth:`stage_models`).

        Parameters
        ----------
        nu : float
            True anomaly of the update [rad].
        x_bar : numpy.ndarray (N+1, 4)
            Predicted states ``(k_x, k_y, k_z, spin_rate)``.
        u_bar : numpy.ndarray (N, m)
            Planned amplitudes of the controlled inputs [A].

        Returns
        -------
        Phi : numpy.ndarray (N, 4, 4)
        Gam : numpy.ndarray (N, 4, m)
            Columns of the controlled inputs.
        d : numpy.ndarray (N, 4)
            Drifts, with the inputs not controlled (a fixed program current) in them.
        """
        xm = 0.5 * (x_bar[:-1] + x_bar[1:])
        xm[:, :3] /= np.linalg.norm(xm[:, :3], axis=1, keepdims=True)
        u_full = np.array([self.full_input(u) for u in u_bar])
        F, G, c = self.stage_models(nu, xm, u_full)
        Gam = G[:, :, self._cols]
        # inputs not controlled (a fixed program) enter the drift
        d = c + np.einsum("jik,jk->ji", G, u_full) - np.einsum("jik,jk->ji", Gam, u_bar)
        return F, Gam, d

    def stage_models(self, nu: float, xm: np.ndarray, u_full: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(F_j, G_j, c_j)``: each stage ``[(k + j) h, (k + j + 1) h]`` (``k h`` the point
        of the update grid nearest to ``ν``) as
        ``x⁺ = F x + G u + c`` (all three inputs), the model linearized at the stage's
        midpoint time, state ``xm[j]`` and inputs ``u_full[j]`` and discretized exactly
        (zero-order hold, as :func:`spintether_fmu.controllers.riccati.sampled_model`).

        A stage keeps its model from an earlier update while its linearization point has
        moved less than ``relinearize`` (in the QP's scales: pointing_scale, the current
        limit): the plan shifts by one stage per update, so typically only the new last
        stage is linearized (exact Jacobians from the FMU) and the rest reused; the
        matrix exponentials of the new stages are taken together.

        Parameters
        ----------
        nu : float
            True anomaly of the update [rad].
        xm : numpy.ndarray (N, 4)
            States at the stages' midpoints.
        u_full : numpy.ndarray (N, 3)
            All three harmonics [A] of each stage.

        Returns
        -------
        F : numpy.ndarray (N, 4, 4)
        G : numpy.ndarray (N, 4, 3)
        c : numpy.ndarray (N, 4)
        """
        N, h, n = self.horizon, self.h, 4
        x_scale, u_scale = self.qp.x_scale, self.current_limit
        # stages on the grid of the updates (nu = k h): an update a little off the grid
        # (the plant's samples fall between its points) predicts with the grid's stages
        grid = round(nu / h)
        keys = [grid + j for j in range(N)]
        models: list = [None] * N
        todo = []
        for j, key in enumerate(keys):
            kept = self._stages.get(key)
            if kept is not None and np.max(np.abs(xm[j] - kept[0]) / x_scale) <= \
                    self.relinearize and np.max(np.abs(u_full[j] - kept[1])) <= \
                    self.relinearize * u_scale:
                models[j] = kept[2]
            else:
                todo.append(j)
        if todo:
            mm = u_full.shape[1]
            M = np.zeros((len(todo), n + mm + 1, n + mm + 1))
            for i, j in enumerate(todo):
                f, A, B = self.model.evaluate((keys[j] + 0.5) * h, xm[j], u_full[j])
                M[i, :n, :n], M[i, :n, n:n + mm] = A, B
                M[i, :n, -1] = f - A @ xm[j] - B @ u_full[j]
            E = scipy.linalg.expm(M * h)
            for i, j in enumerate(todo):
                models[j] = (E[i, :n, :n], E[i, :n, n:n + mm], E[i, :n, -1])
                self._stages[keys[j]] = (xm[j].copy(), u_full[j].copy(), models[j])
            self.linearizations += len(todo)
        self._stages = {k: v for k, v in self._stages.items() if k >= grid}
        return tuple(np.array([mdl[k] for mdl in models]) for k in range(3))

    def polygons(self, u_bar: np.ndarray) -> np.ndarray | None:
        """Each stage's current polygon, a vertex turned toward the planned direction of
        ``(I_c, I_s)`` (the bound is then exact where the plan goes).

        Parameters
        ----------
        u_bar : numpy.ndarray (N, m)
            Planned amplitudes of the controlled inputs [A].

        Returns
        -------
        numpy.ndarray (N, p, m) or None
            The rows ``G`` of :func:`current_polytope` per stage; None unless both second
            harmonics are controlled (the polygon then has no direction to turn).
        """
        names = self.inputs
        if "current_cos2phi" not in names or "current_sin2phi" not in names:
            return None
        ic, js = names.index("current_cos2phi"), names.index("current_sin2phi")
        out = []
        for u in u_bar:
            angle = math.atan2(u[js], u[ic]) if math.hypot(u[ic], u[js]) > 1e-6 else 0.0
            out.append(current_polytope(names, self.current_limit, self.polygon_sides,
                                        angle)[0])
        return np.array(out)

    def _terminal(self, nu: float):
        """The LQR's cost-to-go at the end of the horizon (padded with zeros for Ω when the
        LQR leaves it out)."""
        j = self.lqr.gain.index(nu + self.horizon * self.h)
        P, s = np.zeros((4, 4)), np.zeros(4)
        nd = self.lqr.n_design
        P[:nd, :nd], s[:nd] = self.lqr.gain.P[j], self.lqr.gain.s[j]
        return P, s

    def plan(self, nu: float, x0: np.ndarray, u_prev: np.ndarray, iterations: int = 1,
             first_slew: _Array | None = None) -> QPSolution:
        """Solve the QP at a true anomaly from a measured state, linearized along the
        previous plan shifted to now (or, without one, the state and input held), then
        re-linearized along each new prediction.

        Parameters
        ----------
        nu : float
            True anomaly of the update [rad].
        x0 : numpy.ndarray (4,)
            Measured ``(k_x, k_y, k_z, spin_rate)``.
        u_prev : numpy.ndarray (m,)
            Amplitudes applied now [A] (the first slew constraint's start).
        iterations : int
            QP solves, each linearized along the previous one's prediction (at least one;
            stops at the first that fails).
        first_slew : array_like (m,), optional
            Largest change of each amplitude at the first move [A] (default: the slew
            bound of one update interval).

        Returns
        -------
        QPSolution
            The last solve.
        """
        N = self.horizon
        if self._plan is not None:
            nu_plan, xp, up = self._plan
            k = min(N, max(1, int(round((nu - nu_plan) / self.h))))   # stages since the plan
            x_bar = np.vstack([x0, xp[k + 1:], np.repeat(xp[-1:], k, axis=0)])
            u_bar = np.vstack([up[k:], np.repeat(up[-1:], k, axis=0)])
        else:
            x_bar = np.tile(x0, (N + 1, 1))
            u_bar = np.tile(u_prev, (N, 1))
        P_N, s_N = self._terminal(nu)
        sol = None
        for _ in range(max(1, iterations)):
            Phi, Gam, d = self.prediction_model(nu, x_bar, u_bar)
            G = self.polygons(u_bar)
            self.last_instance = (Phi, Gam, d, G)
            sol = self.qp.solve(x0, Phi, Gam, d, self.x_ref, self.nominal, P_N, s_N, u_prev,
                                G_stages=G, first_slew=first_slew)
            if sol.x is None:
                break
            x_bar, u_bar = sol.x.copy(), sol.u.copy()
        return sol

    # -- run time -------------------------------------------------------------------------

    def _bounded(self, nu: float, u) -> np.ndarray:
        return bound_command(u, self._u, self.current_limit, self.slew_step(nu), self.inputs)

    def update(self, nu: float, x: np.ndarray) -> np.ndarray:
        """The amplitudes sent at an update: the first input of the QP plan
        (:meth:`plan`), else the previous plan's next input, else the saturated LQR;
        projected onto the magnitude and slew bounds, and recorded in ``history``.

        Parameters
        ----------
        nu : float
            True anomaly [rad].
        x : numpy.ndarray (4,)
            The measured state, as for :meth:`plan`.

        Returns
        -------
        numpy.ndarray (m,)
            The command [A] of the QP plan or of its fallback, within the bounds.
        """
        t0 = time.perf_counter()
        iterations = self.first_iterations if self._plan is None else 1
        sol = self.plan(nu, x, self._u, iterations, self.slew_step(nu))
        if sol.u is not None:
            self._plan = (nu, sol.x, sol.u)
            u, source = sol.u[0], "qp"
        elif self._plan is not None and (nu - self._plan[0]) / self.h < self.horizon - 0.5:
            k = int(round((nu - self._plan[0]) / self.h))
            u, source = self._plan[2][k], "previous plan"
        else:
            self._plan = None
            u, source = self.lqr.lqr_command(nu, x), "saturated LQR"
        sent = self._bounded(nu, u)
        self.history.append({"nu": nu, "status": sol.status, "iterations": sol.iterations,
                             "solve_seconds": sol.solve_seconds,
                             "update_seconds": time.perf_counter() - t0, "source": source,
                             "clipped": float(np.max(np.abs(sent - u)))})
        return sent

    def set_current_limit(self, limit: float) -> None:
        """Change the peak-current bound during a run (e.g. a power cut); the QP's polygon
        follows at the next update.

        Parameters
        ----------
        limit : float
            New largest peak current over a spin [A].

        Raises
        ------
        ValueError
            When ``limit`` is not > 0.
        """
        if not limit > 0:
            raise ValueError(f"current limit {limit!r} A must be > 0")
        self.current_limit = float(limit)
        self.qp.g = current_polytope(self.inputs, self.current_limit, self.polygon_sides)[1]

    def statuses(self) -> dict[str, int]:
        """How many updates of the run ended with each OSQP status.

        Returns
        -------
        dict of str to int
            ``{status: count}``.
        """
        out: dict[str, int] = {}
        for h in self.history:
            out[h["status"]] = out.get(h["status"], 0) + 1
        return out

    def close(self) -> None:
        """Close the prediction model's FMU instance (the controller cannot update after)."""
        self.model.close()

    def __repr__(self) -> str:
        return (f"CurrentMPC(normal={np.round(self.normal, 6).tolist()}, horizon="
                f"{self.horizon}, slew_rate_limit={self.slew_rate_limit}, current_limit="
                f"{self.current_limit}, inputs={self.inputs}, plant={self.plant!r})")
