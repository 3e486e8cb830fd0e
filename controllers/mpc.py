"""Model-predictive control of the tether current: a condensed QP solved every update.

:class:`LTVQP` is the QP of a linear time-varying prediction model::

    x_{j+1} = Φ_j x_j + Γ_j u_j + d_j,   j = 0 … N−1,   x_0 = measured state
    min Σ_{j<N} (x_j − r)'Q(x_j − r) + (u_j − u_ref)'R(u_j − u_ref)
        + (x_N − r)'P_N(x_N − r) + 2 s_N'(x_N − r)
    s.t. G u_j ≤ g                       (the current-magnitude polytope)
         |u_j − u_{j−1}| ≤ Δ (u_{−1} = the input applied now)   (the current slew rate)

condensed: the states are eliminated (``x_{1…N} = S u + w``, one triangular solve of the
lifted dynamics per update), leaving the ``N m`` inputs as the variables, a dense Hessian
and only the polytope and slew rows as constraints.

Two solvers take it, set up once and updated in place at every solve:

* ``"daqp"`` (the default): DAQP, a dual active-set method for small dense QPs (the
  condensed MPC QP is one: 32 variables and 160 rows in ``bench/bench_mpc.py``). It solves
  to its primal tolerance (1e-6) and starts from the working set of the previous solve.
  In the bench's slew (161 updates) a solve took median 32 us, p99 95 us (20 and 46
  active-set iterations), the whole update median 0.34 ms, p99 0.52 ms; the first moves
  are within 1.4e-7 A of OSQP's at eps 1e-9.
* ``"osqp"``: OSQP (ADMM) on the same QP in CSC form with a fixed sparsity pattern (the
  dense upper triangle of the Hessian, every entry of the polytope blocks stored),
  ``update()`` of the values, warm-started from the previous solution shifted by one
  stage. The slew is nearly bang-bang (27-38 of the 160 rows active for 32 variables),
  which is ADMM's slow case: at eps 1e-3 a solve took median 0.21 ms, p99 0.88 ms (125
  and 575 iterations), the update p99 1.6 ms, and the first moves are up to 0.19 A (1.9 %
  of the limit) from the exact solution.

:class:`CurrentMPC` uses it for the spinning tether's spin plane: the prediction model is
``SpinPlaneAveraged`` linearized (directional derivatives) along the predicted trajectory —
the previous plan shifted by one update, re-linearized at every stage midpoint (one
real-time iteration per update; several at the first) — the inputs are the current
harmonics ``(I0, I_c, I_s)``, the terminal cost is the periodic LQR's cost-to-go
(:class:`spintether_fmu.controllers.lqr.SpinAxisLQR`, same weights), and the magnitude constraint is an
inscribed polygon of the peak-current bound ``|I0| + sqrt(I_c² + I_s²) ≤ I_max``.

Each update records the solver status (:attr:`CurrentMPC.history`). When the QP is not
solved (infeasible, iteration limit, …) the controller falls back to the previous plan's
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

from ..checks import choice, count, number, optional_number
from .lqr import SpinAxisLQR
from .riccati import discretize
from .spin import SPIN_INPUTS, SpinController, bound_command

__all__ = ["LTVQP", "QPSolution", "current_polytope", "CurrentMPC"]

# an array argument: an array or (nested) sequences of numbers, as numpy.asarray takes
_Array = np.ndarray | Sequence

#: the solvers :class:`LTVQP` takes
QP_SOLVERS = ("daqp", "osqp")

#: statuses whose solution is used
_ACCEPTED = ("solved",)

#: DAQP's exit flags as statuses, in OSQP's words where they mean the same
_DAQP_STATUS = {1: "solved", 2: "solved with soft constraints relaxed",
                -1: "primal infeasible", -2: "cycling detected", -3: "dual infeasible",
                -4: "maximum iterations reached", -5: "problem non convex",
                -6: "initial working set overdetermined", -7: "run time limit reached",
                -8: "unsupported"}

#: the status (and its code, which neither solver uses) of an instance not handed to the
#: solver because its data are not finite (a stage model that overflowed)
_NOT_FINITE = ("data not finite", 0)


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
    G = _polytope_rows(names, sides, np.array([vertex], float))[0]
    has2 = "current_cos2phi" in names or "current_sin2phi" in names
    g = np.full(len(G), limit * (math.cos(math.pi / sides) if has2 else 1.0))
    return G, g


def _polytope_rows(names: list[str], sides: int, vertices: np.ndarray) -> np.ndarray:
    """The rows ``G`` of :func:`current_polytope` for each angle of ``vertices`` (K,),
    as one array (K, p, m)."""
    m, K = len(names), len(vertices)
    has0 = "current" in names
    has2 = "current_cos2phi" in names or "current_sin2phi" in names
    signs = np.array([1.0, -1.0] if has0 else [0.0])
    faces = sides if has2 else 1
    G = np.zeros((K, len(signs), faces, m))
    if has0:
        G[..., names.index("current")] = signs[None, :, None]
    if has2:
        normals = vertices[:, None] + math.pi / sides + 2 * math.pi * np.arange(sides) / sides
        for name, fn in (("current_cos2phi", np.cos), ("current_sin2phi", np.sin)):
            if name in names:
                G[..., names.index(name)] = fn(normals)[:, None, :]
    return G.reshape(K, len(signs) * faces, m)


@dataclass
class QPSolution:
    """One solve of :class:`LTVQP`: the solver's status and the plan.

    Parameters
    ----------
    status : str
        The solver's status (e.g. ``"solved"``, ``"primal infeasible"``, ``"maximum
        iterations reached"``, DAQP's exit flags in OSQP's words), or ``"data not
        finite"`` when the instance was not handed to the solver; only ``"solved"`` with a
        finite solution gives a plan.
    status_val : int
        The solver's status code (OSQP's status value, DAQP's exit flag; 0: data not
        finite).
    iterations : int
        Iterations taken (active-set changes for DAQP, ADMM iterations for OSQP).
    solve_seconds : float
        Wall time of the solver's solve [s].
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
    """The MPC QP above, condensed and set up once for its solver (see the module docstring).

    Parameters
    ----------
    n, m, N : int
        State and input dimensions, horizon (``N m`` at most 4096: the condensed QP is
        dense in its variables).
    Q, R : arrays
        Stage weights.
    G, g : arrays
        Input polytope ``G u ≤ g`` (every stage).
    slew : array or None
        Largest change ``Δ`` of each input per stage (None: no slew constraint).
    x_scale, u_scale : arrays, optional
        Typical sizes of the states and inputs: OSQP works on ``u/u_scale`` and the cost
        on ``x/x_scale`` (a change of variables that leaves the solution unchanged and
        makes the problem well conditioned for a first-order method; Bryson weights are
        then identities).
    solver : {"daqp", "osqp"}
        The QP solver (see the module docstring).
    **settings
        The solver's settings: DAQP's (``primal_tol``, ``iter_limit``, …; its defaults),
        or OSQP's (defaults: eps 1e-6, polish, warm start).

    Raises
    ------
    ValueError
        When a dimension is not a whole number in range, a matrix is not numeric, finite
        and of its shape, a scale is not positive, the solver is not one of
        :data:`QP_SOLVERS` or a setting is not one of its solver's (the message names it).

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
                 u_scale=None, solver: str = "daqp", **settings):
        self.n, self.m = count("n", n, maximum=1000), count("m", m, maximum=1000)
        self.N = count("N", N, maximum=4096)
        n, m = self.n, self.m
        if N * m > 4096:
            raise ValueError(f"N m = {N} x {m} = {N * m} QP variables: at most 4096 (the "
                             "condensed QP is dense in them)")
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
        self.nz = N * m
        sx, su = self.x_scale, self.u_scale
        Qs, Rs = self.Q * np.outer(sx, sx), self.R * np.outer(su, su)
        # cost normalization: the solution does not change, OSQP's tolerances become relative
        self.cost_scale = 1.0 / max(float(np.max(np.abs(Qs))), float(np.max(np.abs(Rs))))
        self.solver = solver = choice("solver", solver, QP_SOLVERS)
        if solver == "osqp":
            self.settings = dict(eps_abs=1e-6, eps_rel=1e-6, max_iter=10000, polishing=True,
                                 warm_starting=True, verbose=False)
        else:
            self.settings = {}
        self._check_settings(settings)
        self.settings.update(settings)
        self._build()
        self._const = self._constants()
        self._solver = None
        self.reset_warm_start()

    def _check_settings(self, settings: Mapping) -> None:
        """Raise ValueError naming a setting its solver does not have (DAQP would ignore
        it) or a value it does not take (DAQP's own check; OSQP checks at setup)."""
        if self.solver != "daqp":
            return
        import daqp

        probe = daqp.Model()
        known = probe.settings
        for name, value in settings.items():
            if name not in known:
                raise ValueError(f"daqp setting {name!r}: DAQP has no such setting (it has "
                                 f"{', '.join(sorted(known))})")
            try:
                probe.settings = {name: value}
            except (TypeError, ValueError, OverflowError) as exc:
                raise ValueError(f"daqp setting {name} = {value!r}: {exc}") from None

    def update_settings(self, **settings) -> None:
        """Change solver settings, for the next solves too (e.g. an iteration limit).

        Parameters
        ----------
        **settings
            Settings of the QP's solver (``solver``, as constructed).

        Raises
        ------
        ValueError
            When a setting is not one of the solver's (DAQP), or the solver rejects it.
        """
        self._check_settings(settings)
        self.settings.update(settings)
        if self._solver is None:
            return
        if self.solver == "daqp":
            self._solver.settings = dict(settings)
        else:
            self._solver.update_settings(**settings)

    def reset_warm_start(self) -> None:
        """Forget the previous solution: the next solve starts cold (OSQP from zero, DAQP
        from an empty working set)."""
        self._last_z = self._last_y = None

    def ui(self, j: int) -> slice:
        """Where the input of a stage sits in the variables ``z``.

        Parameters
        ----------
        j : int
            Stage, ``0 … N−1``.

        Returns
        -------
        slice
            The entries of ``u_j / u_scale`` in ``z``.
        """
        return slice(j * self.m, (j + 1) * self.m)

    # -- the fixed pattern ----------------------------------------------------------------

    def _build(self) -> None:
        """The sparsity of ``A`` (polytope blocks stored densely, then the slew rows) and
        of ``P`` (the dense upper triangle), with the CSC position of each entry."""
        m, N, p = self.m, self.N, len(self.g)
        j, a, b = np.meshgrid(np.arange(N), np.arange(p), np.arange(m), indexing="ij")
        rows, cols = [(j * p + a).ravel()], [(j * m + b).ravel()]   # G u_j <= g
        self._slew_rows = N * p
        if self.slew is not None:                                # u_j - u_{j-1}
            k = np.arange(N * m)
            rows += [N * p + k, N * p + k[m:]]
            cols += [k, k[m:] - m]
        self.n_rows = N * p + (N * m if self.slew is not None else 0)
        self._A = _pattern(np.concatenate(rows), np.concatenate(cols),
                           (self.n_rows, self.nz))
        self._P = _pattern(*np.triu_indices(self.nz), (self.nz, self.nz))

    def _constants(self) -> dict:
        """The instance-independent parts of :meth:`values`: templates of the data arrays
        (in CSC order), the positions of the changing entries, the scaled weights."""
        n, m, N, p = self.n, self.m, self.N, len(self.g)
        sx, su = self.x_scale, self.u_scale
        cs = self.cost_scale
        entries = [np.tile((self.G * su).ravel(), N)]
        if self.slew is not None:
            entries += [np.ones(N * m), -np.ones((N - 1) * m)]
        l, u = np.full(self.n_rows, -np.inf), np.full(self.n_rows, np.inf)
        if self.slew is not None:
            ds = self.slew / su
            l[self._slew_rows:], u[self._slew_rows:] = np.tile(-ds, N), np.tile(ds, N)
        where_a = np.argsort(self._A.data.astype(int))       # entry k -> CSC position
        jj, rr, cc = np.meshgrid(np.arange(N), np.arange(n), np.arange(n), indexing="ij")
        ju, ru, cu = np.meshgrid(np.arange(N), np.arange(n), np.arange(m), indexing="ij")
        iu = np.triu_indices(N * m)
        R2 = 2 * cs * np.kron(np.eye(N), self.R * np.outer(su, su))
        A = np.concatenate(entries)[self._A.data.astype(int) - 1]
        jg, ag, bg = np.meshgrid(np.arange(N), np.arange(p), np.arange(m), indexing="ij")
        return {"A": A, "G": where_a[: N * p * m], "l": l, "u": u,
                # the same as a dense matrix, and the flat positions of the polytope blocks
                "A_dense": sp.csc_matrix((A, self._A.indices, self._A.indptr),
                                         shape=self._A.shape).toarray(),
                "G_dense": ((jg * p + ag) * (N * m) + jg * m + bg).ravel(),
                # flat positions in the lifted matrix (N n x N n) of -Phi_1 … -Phi_{N-1}
                # (below the diagonal) and of Gam_j in the right-hand side (N n x N m + 1)
                "Phi": (((jj[1:] * n + rr[1:]) * (N * n)) + (jj[1:] - 1) * n + cc[1:]).ravel(),
                "Gam": ((ju * n + ru) * (N * m + 1) + ju * m + cu).ravel(),
                "P": (iu[0] * (N * m) + iu[1])[self._P.data.astype(int) - 1],
                "phi_scale": np.outer(1 / sx, sx), "gam_scale": np.outer(1 / sx, su),
                "W": np.repeat((2 * cs * self.Q * np.outer(sx, sx))[None], N, 0),
                "Q0": cs * self.Q * np.outer(sx, sx), "R2": R2,
                "sxx": cs * np.outer(sx, sx),
                "eye": np.eye(N * n)}

    # -- the numbers of one instance -------------------------------------------------------

    def matrices(self, x0: _Array, Phi: _Array, Gam: _Array, d: _Array, r: _Array,
                 u_ref: _Array, P_N: _Array, s_N: _Array, u_prev: _Array,
                 G_stages: _Array | None = None, first_slew: _Array | None = None
                 ) -> tuple[sp.csc_matrix, np.ndarray, sp.csc_matrix, np.ndarray, np.ndarray]:
        """``(P, q, A, l, u)`` of OSQP's ``min ½z'Pz + q'z, l ≤ Az ≤ u`` for this instance,
        in the scaled inputs ``z = u/u_scale`` (the states eliminated; ``P`` dense upper
        triangular, times ``cost_scale``). ``G_stages`` (N, p, m) replaces the polytope
        matrix stage by stage (same rows, other values: the sparsity stays);
        ``first_slew`` replaces ``Δ`` for the first move (the time since the last applied
        input may differ from a stage).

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
        P : scipy.sparse.csc_matrix (N m, N m)
            Cost matrix, upper triangle.
        q : numpy.ndarray (N m,)
            Linear cost.
        A : scipy.sparse.csc_matrix (rows, N m)
            Constraint matrix: polytopes, slew.
        l, u : numpy.ndarray (rows,)
            Constraint bounds.

        Examples
        --------
        >>> import numpy as np
        >>> qp = LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5])
        >>> P, q, A, l, u = qp.matrices([2.0], np.ones((2, 1, 1)), np.ones((2, 1, 1)),
        ...                             np.zeros((2, 1)), 0.0, 0.0, [[1.0]], [0.0], [0.0])
        >>> P.toarray(), q, A.shape
        (array([[6., 2.],
               [0., 4.]]), array([8., 4.]), (4, 2))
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
        pattern) instead of the matrices.

        Parameters
        ----------
        x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev, G_stages, first_slew
            The instance, as in :meth:`matrices`.

        Returns
        -------
        Px : numpy.ndarray
            The data array of ``P`` in its CSC order.
        q : numpy.ndarray (N m,)
            Linear cost.
        Ax : numpy.ndarray
            The data array of ``A`` in its CSC order.
        l, u : numpy.ndarray (rows,)
            Constraint bounds.
        """
        H, q, Gs, l, u = self._condense(x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev,
                                        G_stages, first_slew)[:5]
        return H.ravel()[self._const["P"]], q, self._a_values(Gs), l, u

    def _a_values(self, Gs: np.ndarray | None) -> np.ndarray:
        """The CSC data of ``A`` with the (scaled) polytope blocks ``Gs`` (None: ``G``)."""
        Adata = self._const["A"].copy()
        if Gs is not None:
            Adata[self._const["G"]] = Gs.ravel()
        return Adata

    def _a_dense(self, Gs: np.ndarray | None) -> np.ndarray:
        """``A`` as a dense matrix, with the (scaled) polytope blocks ``Gs``."""
        A = self._const["A_dense"].copy()
        if Gs is not None:
            A.flat[self._const["G_dense"]] = Gs.ravel()
        return A

    def _condense(self, x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev, G_stages, first_slew):
        """The dense Hessian ``H``, ``q``, the scaled polytope blocks (None: ``G``), ``l``,
        ``u``, the predicted states ``x/x_scale = S z + w`` of stages 1 … N and the cost's
        constant: the states eliminated by one triangular solve of the lifted
        dynamics ``(I − L) X = B z + c`` (``L`` the Φ_j below the diagonal), whole-horizon
        array operations, no loop over the stages."""
        n, m, N = self.n, self.m, self.N
        c = self._const
        sx, su = self.x_scale, self.u_scale
        x0 = np.asarray(x0, float) / sx
        Phi = np.asarray(Phi, float) * c["phi_scale"]
        r_all, u_all = np.empty((N + 1, n)), np.empty((N, m))
        r_all[:], u_all[:] = r, u_ref
        r, u_ref = r_all / sx, (u_all / su).ravel()
        lifted = c["eye"].copy()
        lifted.flat[c["Phi"]] = -Phi[1:].ravel()
        rhs = np.zeros((N * n, N * m + 1))
        rhs.flat[c["Gam"]] = (np.asarray(Gam, float) * c["gam_scale"]).ravel()
        rhs[:, -1] = (np.asarray(d, float) / sx).ravel()
        rhs[:n, -1] += Phi[0] @ x0
        # (lifted')' X = rhs: the transpose is Fortran-ordered, LAPACK takes it uncopied
        Sw, _ = scipy.linalg.lapack.dtrtrs(lifted.T, rhs, lower=0, trans=1, unitdiag=1)
        S, w = Sw[:, :-1], Sw[:, -1]
        # the cost of stages 1 … N (x_0 is fixed) in the inputs; W = 2 cost_scale Q blocks
        W = c["W"].copy()
        P_N = np.asarray(P_N, float)
        W[-1] = (P_N + P_N.T) * c["sxx"]
        e = w - r[1:].ravel()
        WS = np.matmul(W, S.reshape(N, n, N * m)).reshape(N * n, N * m)
        We = np.matmul(W, e.reshape(N, n, 1)).ravel()
        sN = 2 * self.cost_scale * np.asarray(s_N, float) * sx
        Ru = c["R2"] @ u_ref
        H = S.T @ WS + c["R2"]
        q = S.T @ We + S[-n:].T @ sN - Ru
        e0 = x0 - r[0]
        const = e0 @ c["Q0"] @ e0 + 0.5 * (e @ We + u_ref @ Ru) + sN @ e[-n:]
        Gs = None if G_stages is None else np.asarray(G_stages, float) * su
        l, u = c["l"].copy(), c["u"].copy()
        u[: self._slew_rows].reshape(N, -1)[:] = self.g                # g may change
        if self.slew is not None:
            d0 = self.slew / su if first_slew is None else np.asarray(first_slew, float) / su
            u0 = np.asarray(u_prev, float) / su
            k = self._slew_rows
            l[k: k + m], u[k: k + m] = u0 - d0, u0 + d0
        return H, q, Gs, l, u, S, w, const

    def solve(self, x0: _Array, Phi: _Array, Gam: _Array, d: _Array, r: _Array,
              u_ref: _Array, P_N: _Array, s_N: _Array, u_prev: _Array,
              warm: tuple[np.ndarray, np.ndarray] | None = None,
              G_stages: _Array | None = None, first_slew: _Array | None = None
              ) -> QPSolution:
        """Solve one instance (the solver set up at the first call, updated afterwards).

        Parameters
        ----------
        x0, Phi, Gam, d, r, u_ref, P_N, s_N, u_prev, G_stages, first_slew
            The instance, as in :meth:`matrices`.
        warm : tuple of numpy.ndarray, optional
            ``(z, y)`` (scaled primal and dual vectors) to start from. OSQP starts from
            them; DAQP from the working set they give (the rows with ``y ≠ 0``, at the
            lower bound where ``y < 0``). Default: OSQP the previous solution shifted by
            one stage (:meth:`shifted`), DAQP the previous solve's working set (the
            shifted one took more time on the QPs of ``bench/bench_mpc.py``: p99 283 us
            against 121 us).

        Returns
        -------
        QPSolution
            The solver's status and, when solved, the predicted states and planned inputs.
            A failed solve is reported in the status, not raised; so are data that are not
            finite (``"data not finite"``, not handed to the solver).

        Examples
        --------
        See :class:`LTVQP`.
        """
        # data that are not finite (or overflow in the condensing) are checked below
        with np.errstate(over="ignore", invalid="ignore"):
            H, q, Gs, l, u, S, w, const = self._condense(x0, Phi, Gam, d, r, u_ref, P_N,
                                                         s_N, u_prev, G_stages, first_slew)
        finite = (np.all(np.isfinite(H)) and np.all(np.isfinite(q))
                  and (Gs is None or np.all(np.isfinite(Gs)))
                  and not np.any(np.isnan(l)) and not np.any(np.isnan(u)))
        if not finite:
            self.reset_warm_start()
            return QPSolution(*_NOT_FINITE, 0, 0.0, None, None, math.nan)
        run = self._solve_daqp if self.solver == "daqp" else self._solve_osqp
        status, status_val, iterations, seconds, z, y, obj = run(H, q, Gs, l, u, warm)
        if status in _ACCEPTED and z is not None and np.all(np.isfinite(z)):
            self._last_z, self._last_y = z.copy(), y.copy()
            us = z.reshape(self.N, self.m) * self.u_scale
            xs = np.vstack([np.asarray(x0, float)[None],
                            (S @ z + w).reshape(self.N, self.n) * self.x_scale])
            obj = (obj + const) / self.cost_scale
        else:
            self.reset_warm_start()
            xs = us = None
            obj = math.nan
        return QPSolution(status, status_val, iterations, seconds, xs, us, obj)

    def _solve_daqp(self, H, q, Gs, l, u, warm):
        """One DAQP solve: ``(status, code, iterations, seconds, z, y, ½z'Hz + q'z)``."""
        import daqp

        A = self._a_dense(Gs)
        if warm is not None:
            y = np.asarray(warm[1], float)
            sense = np.where(y != 0, 1, 0) | np.where(y < 0, 2, 0)
        elif self._last_z is None:
            sense = np.zeros(self.n_rows)          # cold: an empty working set
        else:
            sense = None                           # the previous solve's working set
        if self._solver is None:               # no solve yet: sense is a cold or warm set
            self._solver = daqp.Model()
            self._solver.setup(H, q, A, u, l, sense.astype(np.intc))
            self._solver.settings = dict(self.settings)
        else:
            self._solver.update(H=H, f=q, A=A, bupper=u, blower=l,
                                sense=None if sense is None else sense.astype(np.intc))
        t0 = time.perf_counter()
        z, fval, flag, info = self._solver.solve()
        seconds = time.perf_counter() - t0
        status = _DAQP_STATUS.get(int(flag), f"exit flag {int(flag)}")
        return (status, int(flag), int(info["iterations"]), seconds, np.array(z, float),
                np.array(info["lam"], float), float(fval))

    def _solve_osqp(self, H, q, Gs, l, u, warm):
        """One OSQP solve: ``(status, code, iterations, seconds, z, y, ½z'Pz + q'z)``."""
        import osqp

        Px, Ax = H.ravel()[self._const["P"]], self._a_values(Gs)
        if self._solver is None:
            P, A = self._P.copy(), self._A.copy()
            P.data, A.data = Px, Ax
            self._solver = osqp.OSQP()
            self._solver.setup(P, q, A, l, u, **self.settings)
        else:
            self._solver.update(q=q, l=l, u=u, Px=Px, Ax=Ax)
        if warm is None and self._last_z is not None:
            warm = self.shifted(self._last_z, self._last_y)
        if warm is not None:
            self._solver.warm_start(x=warm[0], y=warm[1])
        t0 = time.perf_counter()
        res = self._solver.solve(raise_error=False)
        seconds = time.perf_counter() - t0
        z = None if res.x is None else np.asarray(res.x)
        y = None if res.y is None else np.asarray(res.y)
        return (str(res.info.status), int(res.info.status_val), int(res.info.iter), seconds,
                z, y, float(res.info.obj_val))

    def shifted(self, z: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Primal and dual vectors moved one stage ahead (last stage repeated): the warm
        start of the next update.

        Parameters
        ----------
        z : numpy.ndarray (N m,)
            Primal vector ``(u_0 … u_{N−1}) / u_scale``.
        y : numpy.ndarray (rows,)
            Dual vector, one entry per constraint row.

        Returns
        -------
        zs, ys : numpy.ndarray
            The shifted copies.

        Examples
        --------
        >>> import numpy as np
        >>> qp = LTVQP(1, 1, 3, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5])
        >>> qp.shifted(np.arange(3.0), np.zeros(qp.n_rows))[0]
        array([1., 2., 2.])
        """
        N = self.N
        zs = np.concatenate([z[self.m:], z[-self.m:]])
        ys = y.copy()
        blocks = [(0, len(self.g))] + ([(self._slew_rows, self.m)] if self.slew is not None
                                       else [])
        for start, size in blocks:
            blk = y[start: start + N * size]
            ys[start: start + N * size] = np.concatenate([blk[size:], blk[-size:]])
        return zs, ys


def _pattern(rows: np.ndarray, cols: np.ndarray, shape: tuple[int, int]) -> sp.csc_matrix:
    """A CSC matrix whose data number its entries ``1 … K`` in the order given (where each
    given entry sits in CSC order: ``data[position] − 1``)."""
    return sp.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                         shape=shape)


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
    qp_solver : {"daqp", "osqp"}
        The QP solver (see the module docstring). DAQP solves the QP exactly (to 1e-6) and
        took a ninth of OSQP's time at eps 1e-3 on the slew of ``bench/bench_mpc.py``
        (p99 of a solve 95 us against 0.88 ms).
    daqp : dict
        DAQP settings, with ``qp_solver="daqp"`` (default: DAQP's own).
    osqp : dict
        OSQP settings, with ``qp_solver="osqp"`` (default: eps_abs = eps_rel = 1e-3, no
        polishing). On the slew of bench_mpc 1e-3 takes half the ADMM iterations of 1e-4
        (median 125, p99 575 against 275 and 1200) with the same closed loop (settled in
        3.0 orbits, within 0.27° after 4); the QP's moves then meet the slew and magnitude
        bounds to 0.018 A (0.002 A at 1e-4) before the projection onto them. Polishing
        costs a factorization per solve and changes the commands by less than 1% of the
        limit.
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
        Per update: ``nu``, the QP solver's ``status``, ``iterations``, ``solve_seconds``,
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
                 polygon_sides: int = 8, qp_solver: str = "daqp", daqp: dict | None = None,
                 osqp: dict | None = None, relinearize: float = 1.0, **options):
        super().__init__(**options)
        self.relinearize = number("relinearize", relinearize, nonnegative=True)
        self.horizon = count("horizon", horizon, maximum=4096)
        self.slew_rate_limit = optional_number("slew_rate_limit", slew_rate_limit, positive=True)
        first_iterations = count("first_iterations", first_iterations, maximum=100)
        polygon_sides = count("polygon_sides", polygon_sides, minimum=3, maximum=360)
        qp_solver = choice("qp_solver", qp_solver, QP_SOLVERS)
        for name, given in (("daqp", daqp), ("osqp", osqp)):
            if given is not None and not isinstance(given, Mapping):
                raise ValueError(f"{name} = {given!r} must be a mapping of "
                                 f"{name.upper()} settings")
            if given is not None and name != qp_solver:
                raise ValueError(f"{name} settings given with qp_solver = {qp_solver!r}")
        self.qp_solver = qp_solver
        self.solver_settings = dict((daqp if qp_solver == "daqp" else osqp) or {})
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
                        **self.qp_settings({"eps_abs": 1e-3, "eps_rel": 1e-3,
                                            "polishing": False}))
        self.first_iterations = int(first_iterations)
        self.model = self.averaged_model()
        self._cols = [SPIN_INPUTS.index(n) for n in self.inputs]
        self._fixed_cols = [k for k in range(len(SPIN_INPUTS)) if k not in self._cols]
        self.history: list[dict] = []
        self._plan = None

    def qp_settings(self, osqp_defaults: Mapping) -> dict:
        """The keywords of this controller's :class:`LTVQP`: the solver and its settings
        (the user's over ``osqp_defaults`` for OSQP, the user's alone for DAQP).

        Parameters
        ----------
        osqp_defaults : mapping
            OSQP settings the user's override.

        Returns
        -------
        dict
            ``solver`` and the settings.
        """
        defaults = dict(osqp_defaults) if self.qp_solver == "osqp" else {}
        return {"solver": self.qp_solver, **defaults, **self.solver_settings}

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
        self._stages = None        # (grid point of stage 0, linearization points, models)
        self.linearizations = 0
        if hasattr(self, "qp"):
            self.qp.reset_warm_start()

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
        xm[:, :3] /= np.sqrt(np.einsum("ji,ji->j", xm[:, :3], xm[:, :3]))[:, None]
        u_full = np.repeat(self.full_input(np.zeros(len(self.inputs)))[None], len(u_bar), 0)
        u_full[:, self._cols] = u_bar
        F, G, c = self.stage_models(nu, xm, u_full)
        # inputs not controlled (a fixed program) enter the drift
        fixed = self._fixed_cols
        d = c + np.einsum("jik,jk->ji", G[:, :, fixed], u_full[:, fixed]) if fixed else c
        return F, G[:, :, self._cols], d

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
        mm = u_full.shape[1]
        # stages on the grid of the updates (nu = k h): an update a little off the grid
        # (the plant's samples fall between its points) predicts with the grid's stages
        grid = round(nu / h)
        if self._stages is None:
            self._stages = (grid, np.zeros((N, n)), np.zeros((N, mm)),
                            np.zeros((N, n, n + mm + 1)), np.zeros(N, bool))
        start, x_lin, u_lin, E, valid = self._stages
        # the kept stages moved to this update's horizon: stage j was stage j + shift
        old = np.arange(N) + (grid - start)
        inside = (old >= 0) & (old < N)
        old = np.where(inside, old, 0)
        x_lin, u_lin, E, valid = x_lin[old], u_lin[old], E[old], valid[old] & inside
        moved = (np.max(np.abs(xm - x_lin) / self.qp.x_scale, axis=1) > self.relinearize) | \
            (np.max(np.abs(u_full - u_lin), axis=1) > self.relinearize * self.current_limit)
        todo = np.flatnonzero(~valid | moved)
        if len(todo):
            A, B, c = np.empty((len(todo), n, n)), np.empty((len(todo), n, mm)), \
                np.empty((len(todo), n))
            for i, j in enumerate(todo):
                f, A[i], B[i] = self.model.evaluate((grid + j + 0.5) * h, xm[j], u_full[j])
                c[i] = f - A[i] @ xm[j] - B[i] @ u_full[j]
            # the exact zero-order-hold discretization, one exponential per new stage; one
            # that overflows leaves the new stages not finite and not kept: the QP then fails
            # and the update falls back (previous plan, saturated LQR), as for any failed
            # solve, and the next update linearizes them again
            try:
                Phi, Gam, d = discretize(A, B, c, h)
                finite = True
            except ValueError:
                Phi, Gam, d = (np.full_like(a, np.nan) for a in (A, B, c))
                finite = False
            E[todo, :, :n], E[todo, :, n:n + mm], E[todo, :, -1] = Phi, Gam, d
            x_lin[todo], u_lin[todo], valid[todo] = xm[todo], u_full[todo], finite
            self.linearizations += len(todo)
        self._stages = (grid, x_lin, u_lin, E, valid)
        return E[:, :, :n], E[:, :, n:n + mm], E[:, :, -1]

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
        u_bar = np.asarray(u_bar, float)
        planned = np.hypot(u_bar[:, ic], u_bar[:, js]) > 1e-6
        angles = np.where(planned, np.arctan2(u_bar[:, js], u_bar[:, ic]), 0.0)
        return _polytope_rows(list(names), self.polygon_sides, angles)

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
        """How many updates of the run ended with each QP solver status.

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
