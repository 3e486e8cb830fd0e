"""The MPC QP of spintether_fmu.controllers.mpc against an independent dense solve (SciPy), its
consistency with the LQR whose Riccati solution is its terminal cost, and the handling of
QPs the solvers (DAQP, the default, and OSQP) do not solve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from spintether_fmu.controllers.lqr import SpinAxisLQR
from spintether_fmu.controllers.mpc import LTVQP, CurrentMPC, current_polytope

DEG = math.pi / 180
CASE = dict(inclination=50 * DEG, eccentricity=0.2, spin_rate=30.0, theta_ref=0.0,
            beta_ref=80 * DEG, current_limit=10.0, plant="averaged",
            inputs=("current_cos2phi", "current_sin2phi"))
TIGHT = dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True)
#: each solver at settings that solve the QP to 1e-6 or better (DAQP's defaults)
EXACT = {"daqp": {"solver": "daqp"}, "osqp": {"solver": "osqp", **TIGHT}}
#: an iteration limit of 1, in each solver's words
ONE_ITERATION = {"daqp": {"iter_limit": 1}, "osqp": {"max_iter": 1}}


def dense_solution(x0, Phi, Gam, d, r, u_ref, Q, R, P_N, s_N, G_stages, g, slew, u_prev):
    """The same QP written in the inputs only (states eliminated: x_j = S_j u + w_j),
    ``min ½u'Hu + f'u`` subject to ``C u <= b``, solved by SciPy's SLSQP with the exact
    gradients. Returns (u, cost, cost function)."""
    N, n, m = Gam.shape
    S, w = [np.zeros((n, N * m))], [np.asarray(x0, float)]
    for j in range(N):
        Sj = Phi[j] @ S[-1]
        Sj[:, j * m:(j + 1) * m] += Gam[j]
        S.append(Sj)
        w.append(Phi[j] @ w[-1] + d[j])
    H, f, c = np.zeros((N * m, N * m)), np.zeros(N * m), 0.0
    for j in range(N + 1):
        W = Q if j < N else P_N
        e = w[j] - r
        H += 2 * S[j].T @ W @ S[j]
        f += 2 * S[j].T @ W @ e
        c += e @ W @ e
    f += 2 * S[N].T @ s_N
    c += 2 * s_N @ (w[N] - r)
    Rbar = np.kron(np.eye(N), R)
    uref = np.tile(u_ref, N)
    H += 2 * Rbar
    f += -2 * Rbar @ uref
    c += uref @ Rbar @ uref
    rows, b = [], []
    for j in range(N):
        sel = np.zeros((m, N * m))
        sel[:, j * m:(j + 1) * m] = np.eye(m)
        rows.append(G_stages[j] @ sel)
        b.append(g)
        diff = sel.copy()
        if j > 0:
            diff[:, (j - 1) * m:j * m] -= np.eye(m)
        rows += [diff, -diff]
        b += [np.full(m, slew) + (np.asarray(u_prev) if j == 0 else 0.0),
              np.full(m, slew) - (np.asarray(u_prev) if j == 0 else 0.0)]
    C, b = np.vstack(rows), np.concatenate(b)

    def cost(u):
        return 0.5 * u @ H @ u + f @ u + c

    res = minimize(cost, np.tile(u_prev, N), jac=lambda u: H @ u + f, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda u: b - C @ u,
                                 "jac": lambda u: -C}],
                   options={"ftol": 1e-13, "maxiter": 2000})
    # SLSQP may stop at the rounding floor with "positive directional derivative": accept
    # its point when it is feasible (the comparison below is the real check)
    assert res.success or (res.status == 8 and np.max(C @ res.x - b) < 1e-10), res.message
    return res.x.reshape(N, m), res.fun, cost


@pytest.mark.parametrize("solver", sorted(EXACT))
def test_qp_equals_dense_scipy_solution_random_instance(solver):
    """A random 3-state, 2-input, 5-stage instance with active magnitude and slew
    constraints and non-unit variable scaling: DAQP and OSQP (tight tolerances) and SLSQP on
    the condensed dense QP give the same inputs to 1e-6 and the same cost to 1e-8
    relative."""
    rng = np.random.default_rng(11)
    N, n, m = 5, 3, 2
    Phi = np.array([np.eye(n) + 0.2 * rng.standard_normal((n, n)) for _ in range(N)])
    Gam = 0.5 * rng.standard_normal((N, n, m))
    d = 0.1 * rng.standard_normal((N, n))
    Q, R = np.diag([4.0, 1.0, 2.0]), np.diag([0.1, 0.2])
    P_N, s_N = 3 * np.eye(n), np.array([0.1, -0.2, 0.05])
    names = ["current_cos2phi", "current_sin2phi"]
    G, g = current_polytope(names, 1.0, 8)
    qp = LTVQP(n, m, N, Q, R, G, g, slew=0.5, x_scale=[0.5, 2.0, 1.0], u_scale=[3.0, 0.7],
               **EXACT[solver])
    x0, r, u_prev = np.array([2.0, -1.0, 0.5]), np.zeros(n), np.array([0.2, -0.1])
    sol = qp.solve(x0, Phi, Gam, d, r, np.zeros(m), P_N, s_N, u_prev)
    assert sol.status == "solved"
    u_ref, J_ref, cost = dense_solution(x0, Phi, Gam, d, r, np.zeros(m), Q, R, P_N, s_N,
                                        np.repeat(G[None], N, 0), g, 0.5, u_prev)
    assert np.max(np.abs(sol.u - u_ref)) < 1e-6
    assert cost(sol.u.ravel()) == pytest.approx(J_ref, rel=1e-8)
    assert sol.objective == pytest.approx(J_ref, rel=1e-8)
    # the predicted states are the model's response to the planned inputs
    x = x0
    for j in range(N):
        x = Phi[j] @ x + Gam[j] @ sol.u[j] + d[j]
        assert np.allclose(sol.x[j + 1], x, atol=1e-7)
    # the slew constraint is active somewhere, and so is the magnitude polygon
    moves = np.abs(np.diff(np.vstack([u_prev, sol.u]), axis=0))
    assert np.max(moves) > 0.5 - 1e-6
    assert np.max(G @ sol.u.T) > g[0] - 1e-6


@pytest.fixture(scope="module", params=["daqp", "osqp"])
def slew_mpc(request):
    mpc = CurrentMPC(horizon=4, slew_rate_limit=15.0, qp_solver=request.param, **CASE)
    yield mpc
    mpc.close()


def test_spin_mpc_qp_equals_dense_solution(slew_mpc):
    """The QP of the first update of a 30° slew (prediction model linearized from
    SpinPlaneAveraged, horizon 4, slew-limited): OSQP with tight tolerances on the same
    instance and SLSQP on the dense condensed form agree to 1e-6 A; the controller's own
    solve to 1e-6 A with DAQP (exact), to 0.05 A with OSQP (its eps 1e-3)."""
    mpc = slew_mpc
    mpc.reset(0.0)
    x0 = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    u0 = mpc.update(0.0, x0)
    Phi, Gam, d, G = mpc.last_instance
    P_N, s_N = mpc._terminal(0.0)
    step = 15.0 * mpc.h
    tight = LTVQP(4, 2, 4, mpc.Q, mpc.R, mpc.qp.G, mpc.qp.g, slew=step,
                  x_scale=mpc.qp.x_scale, u_scale=mpc.qp.u_scale, solver="osqp", **TIGHT)
    sol = tight.solve(x0, Phi, Gam, d, mpc.x_ref, mpc.nominal, P_N, s_N, np.zeros(2),
                      G_stages=G)
    u_dense, _, _ = dense_solution(x0, Phi, Gam, d, mpc.x_ref, mpc.nominal, mpc.Q, mpc.R, P_N,
                                s_N, G, mpc.qp.g, step, np.zeros(2))
    assert np.max(np.abs(sol.u - u_dense)) < 1e-6
    assert np.max(np.abs(u0 - u_dense[0])) < (1e-6 if mpc.qp_solver == "daqp" else 0.05)
    assert mpc.history[-1]["status"] == "solved"


@pytest.mark.parametrize("solver", sorted(EXACT))
def test_unconstrained_mpc_first_move_equals_periodic_lqr(solver):
    """On the LQR's own design model (the averaged FMU discretized about the commanded
    normal) with bounds that do not bind, the MPC QP with the LQR's Riccati cost-to-go as
    terminal cost makes the LQR's move (Bellman's principle), to 1e-7 A."""
    lqr = SpinAxisLQR(**CASE)
    Phi, Gam, d = lqr.design_model          # deviation form δx+ = Φ δx + Γ δu + d
    N, j0 = 6, 5
    idx = [(j0 + k) % lqr.gain.N for k in range(N)]
    xs = lqr.x_ref[:3]
    Phi_h, Gam_h = Phi[idx], Gam[idx]
    d_abs = np.array([d[j] + xs - Phi[j] @ xs for j in idx])   # absolute form
    G, g = current_polytope(lqr.inputs, 1e6, 8)
    qp = LTVQP(3, 2, N, lqr.Q, lqr.R, G, g, slew=None, x_scale=[DEG] * 3, u_scale=10.0,
               **EXACT[solver])
    jN = (j0 + N) % lqr.gain.N
    x0 = xs + np.array([0.01, -0.02, 0.005])
    sol = qp.solve(x0, Phi_h, Gam_h, d_abs, xs, np.zeros(2), lqr.gain.P[jN],
                   lqr.gain.s[jN], np.zeros(2))
    assert sol.status == "solved"
    assert np.allclose(sol.u[0], lqr.gain.control(j0 * lqr.h, x0), atol=1e-7)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_the_solver_is_set_up_once_and_updated(solver):
    """Successive updates reuse one solver (setup once, update() of the values, OSQP's
    sparsity fixed) and warm-start it."""
    mpc = CurrentMPC(horizon=4, qp_solver=solver, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    mpc.update(0.0, x)
    solver, nnz = mpc.qp._solver, mpc.qp._A.nnz
    for j in range(1, 4):
        mpc._u = mpc.update(j * mpc.h, x)
        mpc.updates.append((j * mpc.h, mpc._u))
    assert mpc.qp._solver is solver and mpc.qp._A.nnz == nnz
    assert [h["status"] for h in mpc.history] == ["solved"] * 4
    mpc.close()


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_infeasible_qp_is_reported(solver):
    """An input already outside the magnitude polygon by more than one slew step has no
    feasible move: the solver reports 'primal infeasible' and no plan is returned."""
    G, g = current_polytope(["current_cos2phi", "current_sin2phi"], 1.0, 8)
    qp = LTVQP(2, 2, 3, np.eye(2), np.eye(2), G, g, slew=0.1, solver=solver)
    Phi, Gam, d = np.repeat(np.eye(2)[None], 3, 0), np.repeat(np.eye(2)[None], 3, 0), \
        np.zeros((3, 2))
    sol = qp.solve(np.zeros(2), Phi, Gam, d, np.zeros(2), np.zeros(2), np.eye(2), np.zeros(2),
                   u_prev=np.array([3.0, 0.0]))
    assert sol.status == "primal infeasible" and sol.u is None


def _run_updates(mpc, x, nu, count):
    sent = []
    for _ in range(count):
        mpc._u = mpc.update(nu, x)
        mpc.updates.append((nu, mpc._u))
        sent.append(mpc._u.copy())
        nu += mpc.h
    return sent, nu


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_controller_falls_back_when_the_limit_drops_below_reach(solver):
    """A current limit lowered mid-run below what one slew step can reach makes the QP
    infeasible: the MPC sends its previous plan's next input cut to the new limit (the
    magnitude bound wins over the slew bound), from which the next QP is feasible again;
    every command meets the new limit."""
    mpc = CurrentMPC(horizon=4, slew_rate_limit=15.0, qp_solver=solver, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    _, nu = _run_updates(mpc, x, 0.0, 6)             # ramp up toward the slew target
    assert math.hypot(*mpc._u) > 5.0
    mpc.set_current_limit(0.3)
    sent, _ = _run_updates(mpc, x, nu, 4)
    last = mpc.history[-4:]
    assert (last[0]["status"], last[0]["source"]) == ("primal infeasible", "previous plan")
    assert [h["source"] for h in last[1:]] == ["qp"] * 3
    assert all(math.hypot(*u) <= 0.3 * (1 + 1e-12) for u in sent)
    mpc.close()


@pytest.mark.long
@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_controller_uses_up_its_plan_then_the_saturated_lqr(solver):
    """The solver failing at every update from some point on (iteration limit 1, set by
    LTVQP.update_settings): the MPC follows the rest of its last plan (horizon − 1
    updates), then the saturated LQR, each command within the magnitude and slew
    bounds."""
    mpc = CurrentMPC(horizon=4, slew_rate_limit=15.0, qp_solver=solver, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    _, nu = _run_updates(mpc, x, 0.0, 3)
    mpc.qp.update_settings(**ONE_ITERATION[solver])
    before = mpc._u.copy()
    sent, _ = _run_updates(mpc, x, nu, 6)
    last = mpc.history[-6:]
    assert {h["status"] for h in last} == {"maximum iterations reached"}
    assert [h["source"] for h in last] == ["previous plan"] * 3 + ["saturated LQR"] * 3
    prev = before
    for u in sent:
        assert math.hypot(*u) <= 10.0 * (1 + 1e-12)
        assert np.max(np.abs(u - prev)) <= 15.0 * mpc.h * (1 + 1e-12)
        prev = u
    mpc.close()


@pytest.mark.long
@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_iteration_limit_falls_back(solver):
    """The solver stopped after 1 iteration ('maximum iterations reached'): the controller
    sends the saturated LQR command (no plan yet), within the bound."""
    mpc = CurrentMPC(horizon=4, qp_solver=solver, **{solver: ONE_ITERATION[solver]}, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    u = mpc.update(0.0, x)
    h = mpc.history[-1]
    assert h["status"] == "maximum iterations reached" and h["source"] == "saturated LQR"
    assert math.hypot(*u) <= 10.0 * (1 + 1e-12)
    lqr = mpc.lqr.lqr_command(0.0, x)
    assert math.hypot(*lqr) > 10.0           # the LQR alone would exceed it
    mpc.close()


def _scalar_instance(qp, x0=2.0, Phi=1.0):
    """The docstring's scalar integrator x+ = x + u, |u| <= 0.5, over qp.N stages."""
    N = qp.N
    return qp.solve([x0], np.full((N, 1, 1), Phi), np.ones((N, 1, 1)), np.zeros((N, 1)),
                    0.0, 0.0, [[1.0]], [0.0], [0.0])


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_data_that_are_not_finite_are_reported_and_not_solved(solver):
    """A stage model that overflowed (NaN in Phi) gives the status 'data not finite' and no
    plan, without reaching the solver (set up or updated with it); the next finite instance
    is solved from a cold start."""
    qp = LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5], solver=solver)
    bad = _scalar_instance(qp, Phi=math.nan)
    assert (bad.status, bad.status_val, bad.u, bad.x) == ("data not finite", 0, None, None)
    assert math.isnan(bad.objective) and qp._solver is None
    good = _scalar_instance(qp)
    assert good.status == "solved" and np.allclose(good.u.ravel(), [-0.5, -0.5], atol=1e-5)
    bad = _scalar_instance(qp, Phi=math.inf)
    assert bad.status == "data not finite" and qp._last_z is None


def test_daqp_starts_from_the_previous_working_set():
    """DAQP keeps its working set between solves: the same instance again takes fewer
    active-set iterations (at most 1: the working set is already optimal) with the same
    solution; after reset_warm_start it takes as many as the first solve."""
    rng = np.random.default_rng(3)
    N, n, m = 6, 3, 2
    Phi = np.array([np.eye(n) + 0.2 * rng.standard_normal((n, n)) for _ in range(N)])
    Gam, d = 0.5 * rng.standard_normal((N, n, m)), 0.1 * rng.standard_normal((N, n))
    G, g = current_polytope(["current_cos2phi", "current_sin2phi"], 1.0, 8)
    qp = LTVQP(n, m, N, np.eye(n), 0.1 * np.eye(m), G, g, slew=0.3)
    args = (np.array([2.0, -1.0, 0.5]), Phi, Gam, d, np.zeros(n), np.zeros(m), 3 * np.eye(n),
            np.zeros(n), np.zeros(m))
    first = qp.solve(*args)
    again = qp.solve(*args)
    qp.reset_warm_start()
    cold = qp.solve(*args)
    assert first.status == again.status == cold.status == "solved"
    assert first.iterations >= 4 and again.iterations <= 1
    assert cold.iterations == first.iterations
    assert np.allclose(again.u, first.u, atol=1e-9) and np.allclose(cold.u, first.u, atol=1e-9)


@pytest.mark.parametrize("kwargs, named", [
    ({"solver": "qpoases"}, "solver"), ({"solver": None}, "solver"),
    ({"solver": np.array([1.0, 2.0])}, "solver"),
    ({"iter_limt": 10}, "iter_limt"), ({"iter_limit": "many"}, "iter_limit"),
])
def test_ltvqp_refuses_an_unknown_solver_or_setting_by_name(kwargs, named):
    """An unknown solver (an array too: never compared element by element), a DAQP setting
    DAQP does not have (it would ignore it) or one of the wrong type: ValueError naming
    it."""
    with pytest.raises(ValueError, match=named):
        LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5], **kwargs)
    qp = LTVQP(1, 1, 2, [[1.0]], [[1.0]], [[1.0], [-1.0]], [0.5, 0.5])
    if "solver" not in kwargs:
        with pytest.raises(ValueError, match=named):
            qp.update_settings(**kwargs)


@pytest.mark.parametrize("kwargs, named", [
    ({"qp_solver": "cvxpy"}, "qp_solver"), ({"qp_solver": ["daqp"]}, "qp_solver"),
    ({"osqp": {"max_iter": 5}}, "osqp"),
    ({"qp_solver": "osqp", "daqp": {"iter_limit": 5}}, "daqp"), ({"daqp": [1]}, "daqp"),
])
def test_current_mpc_refuses_settings_of_another_solver_by_name(kwargs, named):
    """CurrentMPC: a solver not offered, or settings for the solver not chosen (they would
    be ignored): ValueError naming the keyword, before any FMU is loaded."""
    with pytest.raises(ValueError, match=named):
        CurrentMPC(horizon=4, **kwargs, **CASE)
