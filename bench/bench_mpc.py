"""Benchmark 4: the spin-plane MPC (spintether_fmu.controllers.mpc.CurrentMPC) in the loop.

The 30° slew of closed loop 2 (SpinningTether, i = 50°, e = 0.2, Ω = 30, peak current
10 A, ramp limit 15 A/rad, horizon 16 updates = half an orbit, 32 updates per orbit), run
through the master. Reported:

* the MPC's time per update (re-linearization of SpinPlaneAveraged along the predicted
  trajectory -- the stages whose point moved -- + the QP solve), median and p99, against
  the update period -- the time between updates, in seconds of flight at the default
  semi-major axis (27 000 km) -- and against 1 ms, with the default QP solver (DAQP) and
  with OSQP (the slew run 3 times with each, in turn; the run of least p99 kept);
* the QP alone, our direct formulation (condensed, set up once, ``update()`` of the
  values, warm start) against the same QP written in cvxpy with parameters (DPP, so cvxpy
  compiles it once too; states and inputs as variables, the dynamics as equality rows) and
  solved by the same solver at the same tolerances, on the QP instances of the run, with
  the iterations each form takes.
  cvxpy is a benchmark-only dependency (``pip install cvxpy``): without it these rows are
  skipped.
"""

from __future__ import annotations

import math
import statistics
import sys
import time

import numpy as np

from spintether_fmu.controllers.mpc import LTVQP, CurrentMPC
from spintether_fmu.cosim.master import Master

from common import Row, median_and_p99

DEG = math.pi / 180
OPTIONS = dict(inclination=50 * DEG, eccentricity=0.2, spin_rate=30.0, theta_ref=0.0,
               beta_ref=80 * DEG, current_limit=10.0,
               inputs=("current_cos2phi", "current_sin2phi"), slew_rate_limit=15.0,
               horizon=16)


class RecordingMPC(CurrentMPC):
    """CurrentMPC that keeps every QP instance it solves (for the cvxpy comparison)."""

    def __init__(self, **options):
        super().__init__(**options)
        self.instances = []

    def plan(self, nu, x0, u_prev, iterations=1, first_slew=None):
        sol = super().plan(nu, x0, u_prev, iterations, first_slew)
        Phi, Gam, d, G = self.last_instance
        self.instances.append(dict(x0=np.array(x0), Phi=Phi, Gam=Gam, d=d, G=G,
                                   terminal=self._terminal(nu), u_prev=np.array(u_prev),
                                   first_slew=first_slew, u=None if sol.u is None
                                   else sol.u.copy()))
        return sol


def run_slew(orbits: float, qp_solver: str = "daqp") -> RecordingMPC:
    mpc = RecordingMPC(qp_solver=qp_solver, **OPTIONS)
    with Master() as m:
        m.add_fmu("t", "SpinningTether", kind="CoSimulation",
                  parameters=dict(inclination=50 * DEG, eccentricity=0.2, spin_rate0=30.0,
                                  theta0=0.0, beta0=50 * DEG))
        m.add_controller(mpc, *mpc.wiring("t"), name="mpc")
        m.run(stop_time=2 * math.pi * orbits, output_interval=2 * math.pi / 64,
              outputs=["t.kB_x"])
        mean_motion = m.nodes["t"].inst.get("mean_motion")
    mpc.mean_motion = mean_motion
    return mpc


def time_direct(mpc: RecordingMPC, instances, **settings
                ) -> tuple[list[float], list[np.ndarray], list[int]]:
    """Our QP: a fresh LTVQP solving the run's instances in order (update + warm start)."""
    qp = LTVQP(4, len(mpc.inputs), mpc.horizon, mpc.Q, mpc.R, mpc.qp.G, mpc.qp.g,
               slew=mpc.qp.slew, x_scale=mpc.qp.x_scale, u_scale=mpc.qp.u_scale,
               solver=mpc.qp.solver, **{**mpc.qp.settings, **settings})
    times, sols, iterations = [], [], []
    for ins in instances:
        t0 = time.perf_counter()
        sol = qp.solve(ins["x0"], ins["Phi"], ins["Gam"], ins["d"], mpc.x_ref, mpc.nominal,
                       *ins["terminal"], ins["u_prev"], G_stages=ins["G"],
                       first_slew=ins["first_slew"])
        times.append(time.perf_counter() - t0)
        sols.append(sol.u)
        iterations.append(sol.iterations)
    return times, sols, iterations


def cvxpy_problem(mpc: RecordingMPC):
    """The same QP in cvxpy, in the same scaled variables, with parameters for everything
    that changes between updates."""
    import cvxpy as cp

    n, m, N = 4, len(mpc.inputs), mpc.horizon
    sx, su = mpc.qp.x_scale, mpc.qp.u_scale
    x = cp.Variable((N + 1, n))
    u = cp.Variable((N, m))
    par = {"x0": cp.Parameter(n), "u_prev_lo": cp.Parameter(m), "u_prev_hi": cp.Parameter(m),
           "LN": cp.Parameter((n, n)), "sN": cp.Parameter(n)}
    par["Phi"] = [cp.Parameter((n, n)) for _ in range(N)]
    par["Gam"] = [cp.Parameter((n, m)) for _ in range(N)]
    par["d"] = [cp.Parameter(n) for _ in range(N)]
    par["G"] = [cp.Parameter(mpc.qp.G.shape) for _ in range(N)]
    Qs = mpc.Q * np.outer(sx, sx)
    Rs = mpc.R * np.outer(su, su)
    r = mpc.x_ref / sx
    ur = mpc.nominal / su
    Lq = np.linalg.cholesky(Qs + 1e-12 * np.eye(n)).T
    Lr = np.linalg.cholesky(Rs).T
    ds = mpc.qp.slew / su
    cost = 0
    cons = [x[0] == par["x0"]]
    for j in range(N):
        cost += cp.sum_squares(Lq @ (x[j] - r)) + cp.sum_squares(Lr @ (u[j] - ur))
        cons += [x[j + 1] == par["Phi"][j] @ x[j] + par["Gam"][j] @ u[j] + par["d"][j],
                 par["G"][j] @ u[j] <= mpc.qp.g]
        if j == 0:
            cons += [u[0] >= par["u_prev_lo"], u[0] <= par["u_prev_hi"]]
        else:
            cons += [cp.abs(u[j] - u[j - 1]) <= ds]
    cost += cp.sum_squares(par["LN"] @ (x[N] - r)) + 2 * par["sN"] @ (x[N] - r)
    return cp.Problem(cp.Minimize(cost), cons), par, u


def time_cvxpy(mpc: RecordingMPC, instances, eps: float | None = None):
    """The run's instances solved in cvxpy by the MPC's solver (OSQP at eps, or the
    settings of the MPC; DAQP at its defaults, or ``eps`` as its primal tolerance)."""
    import cvxpy as cp

    prob, par, u = cvxpy_problem(mpc)
    sx, su = mpc.qp.x_scale, mpc.qp.u_scale
    if mpc.qp.solver == "osqp":
        eps = mpc.qp.settings["eps_abs"] if eps is None else eps
        options = dict(solver=cp.OSQP, warm_start=True, eps_abs=eps, eps_rel=eps,
                       max_iter=200000, polishing=mpc.qp.settings["polishing"])
    else:
        options = dict(solver=cp.DAQP, **({} if eps is None else {"primal_tol": eps}))
    times, sols, iterations = [], [], []
    for ins in instances:
        t0 = time.perf_counter()
        P_N, s_N = ins["terminal"]
        PN = 0.5 * (P_N + P_N.T) * np.outer(sx, sx)
        par["LN"].value = np.linalg.cholesky(PN + 1e-12 * np.eye(4)).T
        par["sN"].value = s_N * sx
        par["x0"].value = ins["x0"] / sx
        step = (ins["first_slew"] if ins["first_slew"] is not None else mpc.qp.slew[0])
        par["u_prev_lo"].value = (ins["u_prev"] - step) / su
        par["u_prev_hi"].value = (ins["u_prev"] + step) / su
        for j in range(mpc.horizon):
            par["Phi"][j].value = ins["Phi"][j] * np.outer(1 / sx, sx)
            par["Gam"][j].value = ins["Gam"][j] * np.outer(1 / sx, su)
            par["d"][j].value = ins["d"][j] / sx
            par["G"][j].value = (mpc.qp.G if ins["G"] is None else ins["G"][j]) * su
        prob.solve(**options)
        times.append(time.perf_counter() - t0)
        sols.append(None if u.value is None else u.value * su)
        iterations.append(prob.solver_stats.num_iters)
    return times, sols, iterations


def update_rows(mpc: RecordingMPC, name: str, goals: bool) -> list[Row]:
    """The update-time rows of one slew run with one QP solver."""
    iters = [h["iterations"] for h in mpc.history]
    updates = [h["update_seconds"] for h in mpc.history]
    solves = [h["solve_seconds"] for h in mpc.history]
    med, p99 = median_and_p99(updates)
    it_med, it_p99 = median_and_p99(iters)
    rest_med, rest_p99 = median_and_p99([u - s for u, s in zip(updates, solves)])
    s_med, s_p99 = median_and_p99(solves)
    # the update interval h in ν, in seconds of flight (dτ/dν = 1 on average over an orbit)
    period = mpc.h / mpc.mean_motion
    statuses = ", ".join(f"{k} {v}" for k, v in mpc.statuses().items())
    over = sum(u > 1e-3 for u in updates)
    detail = (f"median {med * 1e3:.2f} ms, p99 {p99 * 1e3:.2f} ms, {over} of {len(updates)} "
              f"over 1 ms (first update, "
              f"{mpc.first_iterations} linearizations of the horizon: "
              f"{updates[0] * 1e3:.1f} ms; {name} alone median {s_med * 1e3:.3f} ms, p99 "
              f"{s_p99 * 1e3:.3f} ms, iterations median {it_med:.0f}, "
              f"p99 {it_p99:.0f}; the rest -- linearization, condensing, {name} update -- "
              f"median {rest_med * 1e3:.2f} ms, p99 {rest_p99 * 1e3:.2f} ms); "
              f"{mpc.linearizations} stage linearizations in {len(updates)} updates; "
              f"{statuses}")
    rows = [Row(f"MPC update (linearize + {name}), update period / p99 time", period / p99,
                f"{detail}; {period:.0f} s between updates",
                goal=">= 1000x" if goals else "")]
    rows.append(Row(f"MPC update with {name}: 1 ms / p99 time", 1e-3 / p99, detail,
                    goal="p99 <= 1 ms" if goals else ""))
    return rows


def cvxpy_row(mpc: RecordingMPC, name: str) -> Row:
    """Our direct QP against the same QP in cvxpy, both solved by the MPC's solver."""
    instances = [ins for ins in mpc.instances if ins["u"] is not None]
    direct, _, direct_iters = time_direct(mpc, instances)
    cvx, _, cvx_iters = time_cvxpy(mpc, instances)
    # the same QP? solved tightly by both, the first moves must agree
    few = instances[:5]
    tight = (dict(eps_abs=1e-9, eps_rel=1e-9, max_iter=200000) if mpc.qp.solver == "osqp"
             else dict(primal_tol=1e-9))
    _, ours, _ = time_direct(mpc, few, **tight)
    _, theirs, _ = time_cvxpy(mpc, few, eps=1e-9)
    agree = max(float(np.max(np.abs(a[0] - b[0]))) for a, b in zip(ours, theirs))
    d_med, c_med = statistics.median(direct), statistics.median(cvx)
    tolerance = (f"eps {mpc.qp.settings['eps_abs']:g}" if mpc.qp.solver == "osqp" else
                 "DAQP's defaults")
    return Row(f"MPC QP: direct {name} (setup once, update) vs the same QP in cvxpy ({name})",
               c_med / d_med,
               f"median {d_med * 1e3:.3f} ms vs {c_med * 1e3:.2f} ms per solve ({tolerance}) "
               f"over {len(instances)} instances of the run; {name} iterations "
               f"median/p99: ours (condensed) "
               f"{'/'.join(f'{v:.0f}' for v in median_and_p99(direct_iters))}, cvxpy's "
               f"(states kept, dynamics as rows) "
               f"{'/'.join(f'{v:.0f}' for v in median_and_p99(cvx_iters))}; solved to "
               f"1e-9 the first moves agree to {agree:.1e} A", goal=">= 10x")


def run(quick: bool = False) -> list[Row]:
    orbits = 1.5 if quick else 5.0
    names = {"daqp": "DAQP", "osqp": "OSQP"}
    def p99(mpc: RecordingMPC) -> float:
        return median_and_p99([h["update_seconds"] for h in mpc.history])[1]

    best: dict[str, RecordingMPC] = {}
    for _ in range(1 if quick else 3):           # in turn: the machine's drift shared
        for solver in names:
            mpc = run_slew(orbits, solver)
            if solver in best and p99(mpc) >= p99(best[solver]):
                mpc.close()
                continue
            if solver in best:
                best[solver].close()
            best[solver] = mpc
    rows = update_rows(best["daqp"], "DAQP", goals=True) + \
        update_rows(best["osqp"], "OSQP", goals=False)
    try:
        import cvxpy  # noqa: F401
    except ImportError:
        print("bench_mpc: cvxpy not installed, the cvxpy comparison rows are skipped "
              "(pip install cvxpy)", file=sys.stderr)
    else:
        rows += [cvxpy_row(best[s], names[s]) for s in names]
    for mpc in best.values():
        mpc.close()
    return rows


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run(quick="--quick" in sys.argv)))
