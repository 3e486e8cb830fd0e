"""The MPC QP of spintether_fmu.controllers.mpc against an independent dense solve (SciPy), its
consistency with the LQR whose Riccati solution is its terminal cost, and the handling of
QPs OSQP does not solve."""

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


def test_qp_equals_dense_scipy_solution_random_instance():
    """A random 3-state, 2-input, 5-stage instance with active magnitude and slew
    constraints and non-unit variable scaling: OSQP (tight tolerances) and SLSQP on the
    condensed dense QP give the same inputs to 1e-6 and the same cost to 1e-8 relative."""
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
               **TIGHT)
    x0, r, u_prev = np.array([2.0, -1.0, 0.5]), np.zeros(n), np.array([0.2, -0.1])
    sol = qp.solve(x0, Phi, Gam, d, r, np.zeros(m), P_N, s_N, u_prev)
    assert sol.status == "solved"
    u_ref, J_ref, cost = dense_solution(x0, Phi, Gam, d, r, np.zeros(m), Q, R, P_N, s_N,
                                        np.repeat(G[None], N, 0), g, 0.5, u_prev)
    assert np.max(np.abs(sol.u - u_ref)) < 1e-6
    assert cost(sol.u.ravel()) == pytest.approx(J_ref, rel=1e-8)
    # the predicted states are the model's response to the planned inputs
    x = x0
    for j in range(N):
        x = Phi[j] @ x + Gam[j] @ sol.u[j] + d[j]
        assert np.allclose(sol.x[j + 1], x, atol=1e-7)
    # the slew constraint is active somewhere, and so is the magnitude polygon
    moves = np.abs(np.diff(np.vstack([u_prev, sol.u]), axis=0))
    assert np.max(moves) > 0.5 - 1e-6
    assert np.max(G @ sol.u.T) > g[0] - 1e-6


@pytest.fixture(scope="module")
def slew_mpc():
    mpc = CurrentMPC(horizon=4, slew_rate_limit=15.0, **CASE)
    yield mpc
    mpc.close()


def test_spin_mpc_qp_equals_dense_solution(slew_mpc):
    """The QP of the first update of a 30° slew (prediction model linearized from
    SpinPlaneAveraged, horizon 4, slew-limited): OSQP with tight tolerances on the same
    instance and SLSQP on the dense condensed form agree to 1e-6 A; the controller's own
    solve (OSQP eps 1e-4) to 0.05 A."""
    mpc = slew_mpc
    mpc.reset(0.0)
    x0 = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    u0 = mpc.update(0.0, x0)
    Phi, Gam, d, G = mpc.last_instance
    P_N, s_N = mpc._terminal(0.0)
    step = 15.0 * mpc.h
    tight = LTVQP(4, 2, 4, mpc.Q, mpc.R, mpc.qp.G, mpc.qp.g, slew=step,
                  x_scale=mpc.qp.x_scale, u_scale=mpc.qp.u_scale, **TIGHT)
    sol = tight.solve(x0, Phi, Gam, d, mpc.x_ref, mpc.nominal, P_N, s_N, np.zeros(2),
                      G_stages=G)
    u_dense, _, _ = dense_solution(x0, Phi, Gam, d, mpc.x_ref, mpc.nominal, mpc.Q, mpc.R, P_N,
                                s_N, G, mpc.qp.g, step, np.zeros(2))
    assert np.max(np.abs(sol.u - u_dense)) < 1e-6
    assert np.max(np.abs(u0 - u_dense[0])) < 0.05
    assert mpc.history[-1]["status"] == "solved"


def test_unconstrained_mpc_first_move_equals_periodic_lqr():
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
               **TIGHT)
    jN = (j0 + N) % lqr.gain.N
    x0 = xs + np.array([0.01, -0.02, 0.005])
    sol = qp.solve(x0, Phi_h, Gam_h, d_abs, xs, np.zeros(2), lqr.gain.P[jN],
                   lqr.gain.s[jN], np.zeros(2))
    assert sol.status == "solved"
    assert np.allclose(sol.u[0], lqr.gain.control(j0 * lqr.h, x0), atol=1e-7)


def test_osqp_is_set_up_once_and_updated():
    """Successive updates reuse one OSQP solver (setup once, update() of the values with
    the sparsity fixed) and warm-start it."""
    mpc = CurrentMPC(horizon=4, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    mpc.update(0.0, x)
    solver, nnz = mpc.qp._solver, mpc.qp._A.nnz
    for j in range(1, 4):
        mpc._u = mpc.update(j * mpc.h, x)
        mpc.updates.append((j * mpc.h, mpc._u))
    assert mpc.qp._solver is solver and mpc.qp._A.nnz == nnz
    assert [h["status"] for h in mpc.history] == ["solved"] * 4
    mpc.close()


def test_infeasible_qp_is_reported():
    """An input already outside the magnitude polygon by more than one slew step has no
    feasible move: OSQP reports 'primal infeasible' and no plan is returned."""
    G, g = current_polytope(["current_cos2phi", "current_sin2phi"], 1.0, 8)
    qp = LTVQP(2, 2, 3, np.eye(2), np.eye(2), G, g, slew=0.1)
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


def test_controller_falls_back_when_the_limit_drops_below_reach():
    """A current limit lowered mid-run below what one slew step can reach makes the QP
    infeasible: the MPC sends its previous plan's next input cut to the new limit (the
    magnitude bound wins over the slew bound), from which the next QP is feasible again;
    every command meets the new limit."""
    mpc = CurrentMPC(horizon=4, slew_rate_limit=15.0, **CASE)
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
def test_controller_uses_up_its_plan_then_the_saturated_lqr():
    """OSQP failing at every update from some point on (iteration limit 1): the MPC
    follows the rest of its last plan (horizon − 1 updates), then the saturated LQR, each
    command within the magnitude and slew bounds."""
    mpc = CurrentMPC(horizon=4, slew_rate_limit=15.0, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    _, nu = _run_updates(mpc, x, 0.0, 3)
    mpc.qp._solver.update_settings(max_iter=1)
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
def test_iteration_limit_falls_back():
    """OSQP stopped after 1 iteration ('maximum iterations reached'): the controller sends
    the saturated LQR command (no plan yet), within the bound."""
    mpc = CurrentMPC(horizon=4, osqp={"max_iter": 1}, **CASE)
    x = np.array([0.0, -math.sin(50 * DEG), math.cos(50 * DEG), 30.0])
    u = mpc.update(0.0, x)
    h = mpc.history[-1]
    assert h["status"] == "maximum iterations reached" and h["source"] == "saturated LQR"
    assert math.hypot(*u) <= 10.0 * (1 + 1e-12)
    lqr = mpc.lqr.lqr_command(0.0, x)
    assert math.hypot(*lqr) > 10.0           # the LQR alone would exceed it
    mpc.close()
