"""Parameter sweeps with continuation, on a local process pool or a Dask cluster.

A sweep is a set of *chains*: lines through the parameter grid along which each point
starts from its neighbour's solution (continuation). Chains are independent, so they are
the unit of parallel work: each worker process takes one chain at a time and streams back
one record per point. A worker keeps its instantiated FMUs from chain to chain.

Reliability: a point that raises is recorded with ``status = "failed"`` and the chain
continues from the last good point. A worker that crashes (e.g. a segmentation fault in
native code) or exceeds ``timeout`` seconds on a point is killed if needed and replaced;
that point is recorded as ``"crashed"`` or ``"timeout"`` and the rest of its chain is
resubmitted from the last good point. The sweep always returns one record per point.

With ``scheduler=`` (a Dask scheduler address or a ``distributed.Client``) the chains are
Dask tasks instead (optional dependency: ``pip install 'spintether-fmu[dask]'``). A chain
task that fails (``KilledWorker`` after a crash) or does not finish in time is re-run point
by point, each point its own task without continuation, so the failing point is isolated
and reported; a hung task is reported as ``"timeout"`` and cancelled (Dask cannot kill a
running thread: its worker stays busy until the point ends).
"""

from __future__ import annotations

import itertools
import math
import multiprocessing as mp
import os
import time
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import wait

import numpy as np

from spintether_fmu.checks import choice, count, describe_value, number

from .stability import ConvergenceError, Flow, FlowError, label_modes, periodic_orbit

__all__ = ["PeriodicOrbitProblem", "SweepResult", "grid_chains", "sweep"]


# ---- the work of one point ---------------------------------------------------------------

@dataclass
class PeriodicOrbitProblem:
    """The periodic orbit and Floquet multipliers of ``model`` at a grid point.

    A grid point is a dict of parameter and input values (added to ``parameters``). With
    continuation the guess and Newton's first Jacobian are extrapolated from the chain's
    last three orbits and shooting Jacobians (quadratic; Broyden updates after it), so a
    point inside a chain costs one or two Newton runs plus the final finite differences.

    A point where Newton fails is approached in halves from the chain's last point
    (``subdivisions`` levels); after ``max_failures`` failed points in a row the rest of
    the chain is reported as failed without trying. ``modes`` = (basis, names) labels each
    multiplier by the unforced normal mode its eigenvector continues
    (:func:`spintether_fmu.cosim.stability.label_modes`). ``fixed_step``, ``order``, ``tolerance`` and
    ``fd_step`` are those of :class:`spintether_fmu.cosim.stability.Flow`.

    Parameters
    ----------
    model : str
        The model identifier (or ``.fmu`` path) of the FMU.
    period : float
        The orbit's period ``T`` (FMU time units).
    parameters : dict
        Parameter and input values common to all points (a point's values override them).
    symmetry : sequence of float, optional
        The diagonal of a half-period symmetry ``P`` (see
        :func:`spintether_fmu.cosim.stability.periodic_orbit`).
    guess : sequence of float, optional
        The start of Newton's method at a chain's first point (default zeros).
    fixed_step, order, tolerance, fd_step
        The integrator settings and difference step of the flow.
    scheme : {"central", "forward"}
        Finite differences of the monodromy.
    newton_tol : float
        Convergence of the shooting (scaled residual).
    max_iter : int
        Newton steps at most per solve.
    modes : (numpy.ndarray, list of str), optional
        ``(basis, names)`` to label the multipliers by.
    keep_orbit : bool
        Keep the orbit's start state in the record (``x0``).
    subdivisions : int
        Levels of halving the step from the chain's last point when Newton fails.
    max_failures : int
        Failed points in a row after which the rest of the chain fails without trying.

    Examples
    --------
    >>> import math
    >>> from spintether_fmu.cosim.sweep import PeriodicOrbitProblem
    >>> problem = PeriodicOrbitProblem("OneBarTether", 2 * math.pi,
    ...                                {"inclination": math.radians(45)},
    ...                                symmetry=(1, -1, 1, -1), fixed_step=math.pi / 20,
    ...                                order=10)
    >>> record, seed = problem({"eps": 0.01}, None)
    >>> abs(record["determinant"] - 1) < 1e-6, record["multipliers"].shape
    (True, (4,))
    >>> problem.close()
    """
    model: str
    period: float
    parameters: Mapping[str, float] = field(default_factory=dict)
    symmetry: Sequence[float] | None = None
    guess: Sequence[float] | None = None
    fixed_step: float | None = None
    order: int | None = None
    tolerance: float = 1e-10
    fd_step: float | None = None
    scheme: str = "central"
    newton_tol: float = 1e-11
    max_iter: int = 15
    modes: tuple | None = None
    keep_orbit: bool = True
    subdivisions: int = 3
    max_failures: int = 2

    def flow(self) -> Flow:
        """The problem's flow, made on first use in each process.

        Returns
        -------
        spintether_fmu.cosim.stability.Flow
            One instantiated FMU, reused by every later point (it lives on this object
            and is not pickled: a worker process makes its own).

        Raises
        ------
        ValueError
            Bad integrator settings for the model.
        FileNotFoundError
            An unknown model.
        """
        flow = self.__dict__.get("_flow")
        if flow is None:
            flow = self.__dict__["_flow"] = Flow(
                self.model, fixed_step=self.fixed_step, order=self.order,
                tolerance=self.tolerance, fd_step=self.fd_step)
        return flow

    def close(self) -> None:
        """Free the problem's FMU instance (a later point makes a new one)."""
        flow = self.__dict__.pop("_flow", None)
        if flow is not None:
            flow.close()

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_flow", None)
        return state

    def _solve(self, flow, point, seed, depth):
        # natural-parameter continuation; a failed step is retried in halves from the
        # last solved point (up to 2^depth sub-steps)
        flow.set({**self.parameters, **point}, replace=True)
        values = np.array([point[k] for k in sorted(point)], float)
        guess, jac = self._predict(values, seed, flow.n)
        try:
            orbit = periodic_orbit(flow, self.period, guess, symmetry=self.symmetry,
                                   jacobian=jac, scheme=self.scheme, tol=self.newton_tol,
                                   max_iter=self.max_iter)
            return orbit, values, seed
        except ConvergenceError:
            if depth == 0 or not seed:
                raise
        last = dict(zip(sorted(point), seed["history"][-1][0]))
        middle = {k: 0.5 * (point[k] + last[k]) for k in point}
        orbit, mvalues, _ = self._solve(flow, middle, seed, depth - 1)
        seed = self._next_seed(seed, mvalues, orbit)
        return self._solve(flow, point, seed, depth - 1)

    def _next_seed(self, seed, values, orbit):
        jacobian = orbit.half_map if orbit.half_map is not None else orbit.monodromy
        history = ((seed or {}).get("history", []) + [(values, orbit.x0, jacobian)])[-3:]
        return {"history": history}

    def __call__(self, point: Mapping[str, float], seed: dict | None
                 ) -> tuple[dict, dict]:
        """Solve one grid point: its periodic orbit, monodromy and multipliers.

        Parameters
        ----------
        point : dict
            Parameter and input values of the point, by name (added to ``parameters``).
        seed : dict or None
            What the chain's previous point returned (continuation data: the last up to
            three orbits and shooting Jacobians, and the count of failures in a row), or
            None at a chain's start.

        Returns
        -------
        record : dict
            ``multipliers`` (by decreasing modulus), ``residual``, ``iterations``,
            ``runs``, ``seconds`` (wall time, s), ``determinant`` (``det M``), with
            ``keep_orbit`` ``x0``, with ``modes`` ``labels`` (one per multiplier).
        seed : dict
            The seed of the chain's next point.

        Raises
        ------
        spintether_fmu.cosim.stability.ConvergenceError
            Newton fails (also after the subdivisions), or ``max_failures`` points
            failed before this one.
        spintether_fmu.cosim.stability.FlowError
            A trajectory fails.
        ValueError
            A name the model does not have, or a value that is not a number.
        """
        if seed and seed.get("failures", 0) >= self.max_failures:
            raise ConvergenceError(f"continuation lost: {seed['failures']} points in a row "
                                   "failed before this one")
        flow = self.flow()
        t = time.perf_counter()
        runs = flow.runs
        orbit, values, seed = self._solve(flow, point, seed, self.subdivisions)
        seconds = time.perf_counter() - t
        record = {"multipliers": orbit.multipliers, "residual": orbit.residual,
                  "iterations": orbit.iterations, "runs": flow.runs - runs, "seconds": seconds,
                  "determinant": orbit.determinant}
        if self.keep_orbit:
            record["x0"] = orbit.x0
        if self.modes is not None:
            basis, names = self.modes
            lam, vec = np.linalg.eig(orbit.monodromy)
            labels = label_modes(vec, np.asarray(basis), names)
            order = np.lexsort((-lam.imag, -np.abs(lam)))
            record["multipliers"] = lam[order]
            record["labels"] = [labels[k] for k in order]
        return record, self._next_seed(seed, values, orbit)

    def _predict(self, values, seed, n):
        """Guess and Newton Jacobian at ``values``: the chain's last (up to three) orbits
        and shooting Jacobians extrapolated by the Lagrange polynomial through them, in
        the coordinate along the chain's last step (quadratic: the guess is off by
        O(Δ³) and Newton's first Jacobian by O(Δ³), so a point costs one or two Newton
        runs before the final differences)."""
        default = np.zeros(n) if self.guess is None else np.asarray(self.guess, float)
        if not seed:
            return default, None
        hist = seed["history"]
        if len(hist) == 1:
            return hist[-1][1], hist[-1][2]
        d = hist[-1][0] - hist[-2][0]
        if not d @ d > 0:
            return hist[-1][1], hist[-1][2]
        tau = [float((h[0] - hist[-1][0]) @ d) / float(d @ d) for h in hist]
        target = float((values - hist[-1][0]) @ d) / float(d @ d)
        if len(set(np.round(tau, 12))) < len(tau):   # repeated points: use the last two
            hist, tau = hist[-2:], tau[-2:]
        weights = [math.prod((target - tau[m]) / (tau[k] - tau[m])
                             for m in range(len(tau)) if m != k) for k in range(len(tau))]
        guess = sum(w * h[1] for w, h in zip(weights, hist))
        jacobian = sum(w * h[2] for w, h in zip(weights, hist))
        return guess, jacobian


def _evaluate(problem: Callable, point: dict, seed):
    """One point, never raising: (record, seed for the next point)."""
    t = time.perf_counter()
    try:
        record, new_seed = problem(point, seed)
        record = {"status": "ok", **record}
    except (ConvergenceError, FlowError, ArithmeticError, ValueError, RuntimeError,
            np.linalg.LinAlgError) as exc:
        record = {"status": "failed", "error": f"{type(exc).__name__}: {exc}"}
        # the next point starts from the last good one; count the failures in a row
        new_seed = {**seed, "failures": seed.get("failures", 0) + 1} \
            if isinstance(seed, dict) else seed
    record.setdefault("wall", time.perf_counter() - t)
    return record, new_seed


def _run_chain(problem, items, seed=None):
    """Evaluate a chain in order (used by Dask tasks and in-process sweeps)."""
    out = []
    for index, point in items:
        record, seed = _evaluate(problem, point, seed)
        out.append((index, record))
    return out


# ---- the grid ----------------------------------------------------------------------------

def grid_chains(axes: Mapping[str, Sequence[float]], along: str | None = None
                ) -> list[list[dict]]:
    """The Cartesian grid of ``axes`` as chains for :func:`sweep`.

    Parameters
    ----------
    axes : dict of str to sequence of float
        The grid's axes: parameter or input name to its values.
    along : str, optional
        The continuation axis: one chain per combination of the other axes, running
        through ``along`` in the order given (start where the solution is known, e.g. at
        zero current). None: every point is its own chain.

    Returns
    -------
    list of list of dict
        The chains, each a list of point dicts ``{name: float}``.

    Raises
    ------
    ValueError
        ``along`` is not an axis, an axis name is not a non-empty string, or an axis is
        empty or not a sequence of numbers.

    Examples
    --------
    >>> from spintether_fmu.cosim.sweep import grid_chains
    >>> grid_chains({"inclination": [0.5, 1.0], "eps": [0.0, 0.1]}, along="eps")
    [[{'inclination': 0.5, 'eps': 0.0}, {'inclination': 0.5, 'eps': 0.1}], [{'inclination': 1.0, 'eps': 0.0}, {'inclination': 1.0, 'eps': 0.1}]]
    """
    names = list(axes)
    if along is not None and (not isinstance(along, str) or along not in axes):
        raise ValueError(f"along = {describe_value(along)} is not one of the axes {names}")
    for name in names:
        if not isinstance(name, str) or not name:
            raise ValueError(f"axis name {describe_value(name)} must be a non-empty string")
        values = axes[name]
        if isinstance(values, (str, bytes, Mapping)) or not hasattr(values, "__len__") or \
                np.ndim(values) != 1:
            raise ValueError(f"axis {name!r} = {describe_value(values)} must be a sequence "
                             "of numbers")
        if len(values) == 0:
            raise ValueError(f"axis {name!r} has no values")
        for v in values:
            number(f"axis {name!r} value", v)
    others = [n for n in names if n != along]
    chains = []
    for combo in itertools.product(*(axes[n] for n in others)):
        base = dict(zip(others, map(float, combo)))
        if along is None:
            chains.append([base])
        else:
            chains.append([{**base, along: float(v)} for v in axes[along]])
    return chains


@dataclass
class SweepResult:
    """One record per grid point, in chain order; ``points[k]`` is the grid point of
    ``records[k]``. Every record has ``status``: "ok", "failed", "crashed" or "timeout"
    (with ``error``).

    Parameters
    ----------
    points : list of dict
        The grid points, chain after chain.
    records : list of dict
        The problem's record of each point, with ``status`` (and ``error`` unless "ok";
        ``wall``: seconds, for the points evaluated without a crash or timeout).
    chains : list of list of dict
        The chains as run.
    wall_seconds : float
        Wall time of the whole sweep [s].
    workers : int
        Worker processes (1 in-process; Dask: the cluster's workers).
    backend : str
        "in-process", "processes" or "dask".

    Examples
    --------
    >>> from spintether_fmu.cosim.sweep import SweepResult
    >>> result = SweepResult([{"eps": 0.0}, {"eps": 0.1}],
    ...                      [{"status": "ok", "residual": 1e-13},
    ...                       {"status": "failed", "error": "ConvergenceError: ..."}],
    ...                      [[{"eps": 0.0}, {"eps": 0.1}]], 0.5, 1, "in-process")
    >>> result.ok(), result.values("residual")
    (array([ True, False]), [1e-13, nan])
    >>> result.failures()[0][0]
    {'eps': 0.1}
    """
    points: list
    records: list
    chains: list
    wall_seconds: float
    workers: int
    backend: str

    def ok(self) -> np.ndarray:
        """Which points succeeded.

        Returns
        -------
        numpy.ndarray
            Booleans, one per record: ``status == "ok"``.
        """
        return np.array([r["status"] == "ok" for r in self.records])

    def failures(self) -> list[tuple[dict, dict]]:
        """The points that did not succeed, with their records.

        Returns
        -------
        list of (dict, dict)
            ``(point, record)`` for each status other than "ok" (the record's ``error``
            says why).
        """
        return [(p, r) for p, r in zip(self.points, self.records) if r["status"] != "ok"]

    def chain_records(self, k: int) -> list[dict]:
        """The records of one chain.

        Parameters
        ----------
        k : int
            The chain's index in ``chains``.

        Returns
        -------
        list of dict
            Its records, in the chain's order.

        Raises
        ------
        IndexError
            No chain ``k``.
        """
        start = sum(len(c) for c in self.chains[:k])
        return self.records[start: start + len(self.chains[k])]

    def values(self, key: str, fill: object = np.nan) -> list:
        """One field of every record.

        Parameters
        ----------
        key : str
            The record field, e.g. ``"residual"`` or ``"multipliers"``.
        fill : object
            The value where a record lacks the field (e.g. a failed point).

        Returns
        -------
        list
            One value per record, in record order.
        """
        return [r.get(key, fill) for r in self.records]


# ---- local process pool --------------------------------------------------------------------

def _worker_main(conn) -> None:
    # the worker's loop: chains in, one message per point out. The problem arrives with
    # the worker's first chain and is kept (with the FMU instances it made) for the rest.
    problem = None
    while True:
        try:
            msg = conn.recv()
        except (EOFError, KeyboardInterrupt):
            return
        if msg[0] == "stop":
            return
        _, cid, sent, items, seed = msg
        if sent is not None:
            problem = sent
        for index, point in items:
            record, seed = _evaluate(problem, point, seed)
            conn.send(("point", cid, index, record, seed))
        conn.send(("done", cid))


class _Worker:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.task = None             # [cid, deque of items, seed]
        self.deadline = math.inf
        self.has_problem = False     # the problem is sent once per worker

    def kill(self) -> None:
        if self.process.is_alive():
            self.process.kill()      # our own child, by its handle
        self.process.join(5)
        self.conn.close()


def _local_sweep(problem, chains, workers, timeout, start_method):
    ctx = mp.get_context(start_method or ("fork" if "fork" in mp.get_all_start_methods()
                                          else "spawn"))
    offsets = np.cumsum([0] + [len(c) for c in chains])
    records: list = [None] * int(offsets[-1])
    queue = deque((cid, deque((int(offsets[cid]) + k, p) for k, p in enumerate(chain)), None)
                  for cid, chain in enumerate(chains))
    pool = [_Worker(ctx) for _ in range(min(workers, len(chains)) or 1)]

    def lose_point(worker, status, error):
        # the worker died or hung on the first item of its task: report it, requeue the rest
        cid, items, seed = worker.task
        index, _ = items.popleft()
        records[index] = {"status": status, "error": error}
        if items:
            queue.appendleft((cid, items, seed))
        worker.task = None

    try:
        while queue or any(w.task for w in pool):
            for i, w in enumerate(pool):
                if w.task is None and queue:
                    if not w.process.is_alive():
                        w.kill()
                        w = pool[i] = _Worker(ctx)
                    cid, items, seed = queue.popleft()
                    w.task = [cid, items, seed]
                    w.conn.send(("chain", cid, None if w.has_problem else problem,
                                 list(items), seed))
                    w.has_problem = True
                    w.deadline = time.monotonic() + (timeout or math.inf)
            busy = [w for w in pool if w.task]
            now = time.monotonic()
            wait_for = min([w.deadline for w in busy] + [now + 3600]) - now
            ready = wait([w.conn for w in busy] + [w.process.sentinel for w in busy],
                         timeout=max(0.0, wait_for))
            for i, w in enumerate(pool):
                if not w.task:
                    continue
                died = False
                try:
                    while w.conn.poll():
                        msg = w.conn.recv()
                        if msg[0] == "point":
                            _, cid, index, record, seed = msg
                            records[index] = record
                            w.task[1].popleft()
                            w.task[2] = seed
                            w.deadline = time.monotonic() + (timeout or math.inf)
                        elif msg[0] == "done":
                            w.task = None
                            break
                except (EOFError, OSError):
                    died = True
                if w.task is None:
                    continue
                if died or (w.process.sentinel in ready and not w.process.is_alive()):
                    w.process.join(1)
                    code = w.process.exitcode
                    why = (f"signal {-code}" if code is not None and code < 0
                           else f"exit code {code}")
                    lose_point(w, "crashed", f"worker process died ({why})")
                    w.kill()
                    pool[i] = _Worker(ctx)
                elif time.monotonic() >= w.deadline:
                    lose_point(w, "timeout", f"no result within {timeout:g} s; worker killed")
                    w.kill()
                    pool[i] = _Worker(ctx)
    finally:
        for w in pool:
            try:
                w.conn.send(("stop",))
            except (OSError, ValueError):
                pass
        for w in pool:
            w.process.join(2)
            if w.process.is_alive():
                w.kill()
    return records


# ---- Dask -------------------------------------------------------------------------------

def _dask_sweep(problem, chains, scheduler, timeout):
    from distributed import Client, wait as dask_wait

    client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
    try:
        offsets = np.cumsum([0] + [len(c) for c in chains])
        records: list = [None] * int(offsets[-1])
        items_of = [[(int(offsets[cid]) + k, p) for k, p in enumerate(chain)]
                    for cid, chain in enumerate(chains)]
        futures = {client.submit(_run_chain, problem, items, pure=False, retries=0): cid
                   for cid, items in enumerate(items_of)}
        budget = None if timeout is None else timeout * max(len(c) for c in chains)
        done, not_done = dask_wait(list(futures), timeout=budget)
        retry = []
        for fut in futures:
            if fut in done and fut.status == "finished":
                for index, record in fut.result():
                    records[index] = record
            else:
                retry.append(futures[fut])
                fut.cancel()
        # isolate the failing points: each point of a failed chain alone, no continuation
        singles = {client.submit(_run_chain, problem, [item], pure=False, retries=0): item[0]
                   for cid in retry for item in items_of[cid]}
        if singles:
            done, _ = dask_wait(list(singles), timeout=timeout)
            for fut, index in singles.items():
                if fut in done and fut.status == "finished":
                    records[index] = fut.result()[0][1]
                elif fut in done:
                    exc = fut.exception()
                    status = "crashed" if type(exc).__name__ == "KilledWorker" else "failed"
                    records[index] = {"status": status,
                                      "error": f"{type(exc).__name__}: {exc}"}
                else:
                    fut.cancel()
                    records[index] = {"status": "timeout",
                                      "error": f"no result within {timeout:g} s"}
        return records, len(client.scheduler_info().get("workers", {}))
    finally:
        if client is not scheduler:
            client.close()


# ---- the entry point -------------------------------------------------------------------------

def _checked_chains(chains) -> list[list[dict]]:
    """Chains as lists of point dicts {name: float}, every name and value checked."""
    if isinstance(chains, (str, bytes)) or not isinstance(chains, Sequence):
        raise TypeError(f"chains = {describe_value(chains)} must be a list of chains (lists "
                        "of point dicts) or a dict of axes")
    out = []
    for k, chain in enumerate(chains):
        if isinstance(chain, (str, bytes, Mapping)) or not isinstance(chain, Sequence):
            raise TypeError(f"chain #{k} = {describe_value(chain)} must be a list of point "
                            "dicts")
        points = []
        for point in chain:
            if not isinstance(point, Mapping):
                raise TypeError(f"chain #{k}: point {describe_value(point)} must be a dict "
                                "{name: value}")
            for name, value in point.items():
                if not isinstance(name, str) or not name:
                    raise ValueError(f"chain #{k}: name {describe_value(name)} must be a "
                                     "non-empty string")
                number(f"chain #{k}: {name}", value)
            points.append(dict(point))
        if points:
            out.append(points)
    return out


def sweep(problem: Callable, chains: Sequence[Sequence[Mapping[str, float]]] | Mapping,
          *, along: str | None = None, workers: int | None = None,
          scheduler: object | None = None,
          timeout: float | None = None, start_method: str | None = None) -> SweepResult:
    """Evaluate ``problem(point, seed) -> (record, seed)`` over a grid.

    Parameters
    ----------
    problem : picklable callable
        E.g. :class:`PeriodicOrbitProblem`. ``seed`` is what the previous point of the
        chain returned (None at a chain's start): continuation data.
    chains : list of chains (lists of point dicts), or a dict of axes
        A dict is expanded by :func:`grid_chains` with ``along``.
    along : str, optional
        With a dict of axes: the continuation axis (see :func:`grid_chains`).
    workers : int, optional
        Worker processes (default: the number of CPUs); 0 runs in this process (no crash
        or hang protection).
    scheduler : str or distributed.Client, optional
        Run on a Dask cluster instead.
    timeout : float, optional
        Seconds allowed per point (a slower point is recorded as "timeout").
    start_method : str, optional
        The :mod:`multiprocessing` start method of the worker processes ("fork" where
        available, else "spawn", by default).

    Returns
    -------
    SweepResult
        One record per point, in chain order.

    Raises
    ------
    TypeError, ValueError
        A bad argument (named in the message), before any worker starts.

    Examples
    --------
    The rigid tether's orbit continued in ε at inclination 45°, in this process:

    >>> import math
    >>> from spintether_fmu.cosim.sweep import PeriodicOrbitProblem, sweep
    >>> problem = PeriodicOrbitProblem("OneBarTether", 2 * math.pi,
    ...                                {"inclination": math.radians(45)},
    ...                                symmetry=(1, -1, 1, -1), fixed_step=math.pi / 20,
    ...                                order=10)
    >>> result = sweep(problem, {"eps": [0.0, 0.01, 0.02]}, along="eps", workers=0)
    >>> result.values("status"), result.backend
    (['ok', 'ok', 'ok'], 'in-process')
    >>> problem.close()
    """
    if not callable(problem):
        raise TypeError(f"problem = {describe_value(problem)} must be a callable "
                        "problem(point, seed) -> (record, seed)")
    if workers is not None:
        workers = count("workers", workers, minimum=0)
    if timeout is not None:
        timeout = number("timeout", timeout, positive=True)
    if start_method is not None:
        start_method = choice("start_method", start_method, mp.get_all_start_methods())
    if isinstance(chains, Mapping):
        chains = grid_chains(chains, along)
    chains = _checked_chains(chains)
    t = time.perf_counter()
    if scheduler is not None:
        records, n = _dask_sweep(problem, chains, scheduler, timeout)
        backend = "dask"
    elif workers == 0:
        offsets = np.cumsum([0] + [len(c) for c in chains])
        records = [None] * int(offsets[-1])
        for cid, chain in enumerate(chains):
            for index, record in _run_chain(problem, [(int(offsets[cid]) + k, p)
                                                      for k, p in enumerate(chain)]):
                records[index] = record
        n, backend = 1, "in-process"
    else:
        n = workers or os.cpu_count() or 1
        records = _local_sweep(problem, chains, n, timeout, start_method)
        backend = "processes"
    points = [p for chain in chains for p in chain]
    return SweepResult(points, records, chains, time.perf_counter() - t, n, backend)
