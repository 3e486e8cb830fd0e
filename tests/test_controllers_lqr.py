"""The LQR machinery of spintether_fmu.controllers.lqr: Riccati solutions against python-control's, the
affine periodic recursion against a dense finite-horizon solve, the FMU linearization
(ModelView) against finite differences, and the current bounds the controllers send."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spintether_fmu.controllers.lqr import SpinAxisLQR
from spintether_fmu.controllers.riccati import discretize, lqr_gain, periodic_lqr
from spintether_fmu.controllers.spin import SPIN_INPUTS, bound_command, project_current
from spintether_fmu.cosim.stability import ModelView

DEG = math.pi / 180
#: the spinning-tether case of the closed loops: i = 50°, e = 0.2, Ω = 30, normal 20° from
#: the orbit normal (θ = 0, β = 70°)
CASE = dict(inclination=50 * DEG, eccentricity=0.2, spin_rate=30.0, theta_ref=0.0,
            beta_ref=70 * DEG, current_limit=10.0)


@pytest.fixture(scope="module")
def averaged():
    lin = ModelView("SpinPlaneAveraged",
                    dict(inclination=CASE["inclination"], eccentricity=0.2, spin_rate0=30.0,
                         theta0=0.0, beta0=70 * DEG), inputs=SPIN_INPUTS)
    yield lin
    lin.close()


def test_fmu_jacobians_match_central_differences(averaged):
    """∂f/∂x and ∂f/∂u of SpinPlaneAveraged from fmi2GetDirectionalDerivative equal
    central differences of its right-hand side (step 1e-6) to 1e-8."""
    x = averaged.initial_state()
    u = np.array([0.7, -1.3, 2.1])
    f, A, B = averaged.evaluate(0.9, x, u)
    h = 1e-6
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        fd = (averaged.evaluate(0.9, x + e, u)[0] - averaged.evaluate(0.9, x - e, u)[0]) / (2 * h)
        assert np.allclose(A[:, j], fd, atol=1e-8, rtol=1e-7)
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        fd = (averaged.evaluate(0.9, x, u + e)[0] - averaged.evaluate(0.9, x, u - e)[0]) / (2 * h)
        assert np.allclose(B[:, j], fd, atol=1e-9, rtol=1e-7)


def test_lqr_gain_equals_care_solution(averaged):
    """lqr_gain on the FMU's frozen linearization at a commanded normal (tangent states k,
    inputs cos 2φ, sin 2φ): X equals control.care's stabilizing solution and
    K = R⁻¹BᵀX, to 1e-9 relative."""
    x = np.concatenate([[0.0, -math.sin(70 * DEG), math.cos(70 * DEG)], [30.0]])
    _, A, B = averaged.evaluate(1.3, x, np.zeros(3))
    A, B = A[:3, :3], B[:3, 1:]
    Q, R = np.eye(3) / DEG ** 2, np.eye(2) / 100.0
    K, X = lqr_gain(A, B, Q, R)
    X_care, _, _ = control.care(A, B, Q, R)
    assert np.allclose(X, X_care, rtol=1e-9, atol=0)
    assert np.allclose(K, np.linalg.solve(R, B.T @ X_care), rtol=1e-9, atol=1e-9)


def test_frozen_design_gains_are_care_gains_at_every_grid_point():
    """SpinAxisLQR(design="frozen") schedules, at each ν of its grid, the gain
    R⁻¹BᵀX of control.care on the FMU's (A, B) there (checked at 4 grid points)."""
    ctrl = SpinAxisLQR(design="frozen", updates_per_orbit=8,
                       inputs=("current_cos2phi", "current_sin2phi"), **CASE)
    for j in (0, 2, 5, 7):
        A, B, _ = ctrl.design_model[j]
        X, _, _ = control.care(A, B, ctrl.Q, ctrl.R)
        assert np.allclose(ctrl.gain.K[j], np.linalg.solve(ctrl.R, B.T @ X), rtol=1e-8,
                           atol=1e-8)


def test_periodic_lqr_with_constant_matrices_is_dlqr():
    """With Φ_j = Φ, Γ_j = Γ for all j, the periodic recursion converges to control.dlqr's
    gain and DARE solution (a random unstable 4-state, 2-input system) to 1e-9."""
    rng = np.random.default_rng(7)
    Phi = np.eye(4) + 0.3 * rng.standard_normal((4, 4))
    Gam = rng.standard_normal((4, 2))
    Q, R = np.diag([1.0, 2.0, 0.5, 1.0]), np.diag([0.3, 1.0])
    K, v, P, s, sweeps, change = periodic_lqr(np.repeat(Phi[None], 5, 0),
                                              np.repeat(Gam[None], 5, 0), Q, R)
    K_ref, P_ref, _ = control.dlqr(Phi, Gam, Q, R)
    assert change < 1e-10
    for j in range(5):
        assert np.allclose(K[j], K_ref, rtol=1e-9, atol=1e-9)
        assert np.allclose(P[j], P_ref, rtol=1e-9, atol=1e-9)
    assert np.allclose(v, 0) and np.allclose(s, 0)


def test_periodic_affine_lqr_equals_long_horizon_dense_solution():
    """The periodic gain and feed-forward (K_j, v_j) of an affine periodic system
    (period 3, drift d_j) give the first move of the finite-horizon LQ problem over 10
    periods solved as one dense least-squares problem in the inputs (independent of the
    recursion; the closed loop contracts 20x per period, so the truncation is 1e-13), to
    1e-8."""
    rng = np.random.default_rng(3)
    N, n, m = 3, 3, 2
    Phi = np.array([np.eye(n) + 0.4 * rng.standard_normal((n, n)) for _ in range(N)])
    Gam = rng.standard_normal((N, n, m))
    d = rng.standard_normal((N, n))
    Q, R = np.eye(n), 0.5 * np.eye(m)
    K, v, _, _, _, _ = periodic_lqr(Phi, Gam, Q, R, d)
    x0 = rng.standard_normal(n)
    T = 10 * N                      # horizon; terminal cost Q (as the recursion's start)
    # states x_1..x_T as affine functions of the inputs: x = S u + w
    S = np.zeros((T * n, T * m))
    w = np.zeros(T * n)
    x_free, blocks = x0.copy(), []
    for t in range(T):
        j = t % N
        blocks = [Phi[j] @ b for b in blocks] + [Gam[j]]
        x_free = Phi[j] @ x_free + d[j]
        for k, b in enumerate(blocks):
            S[t * n:(t + 1) * n, k * m:(k + 1) * m] = b
        w[t * n:(t + 1) * n] = x_free
    # minimize Σ x_t'Q x_t (t = 0..T) + u'Ru: least squares in u
    Lq, Lr = np.linalg.cholesky(Q).T, np.linalg.cholesky(R).T
    big_q = np.kron(np.eye(T), Lq)
    M = np.vstack([big_q @ S, np.kron(np.eye(T), Lr)])
    rhs = np.concatenate([-big_q @ w, np.zeros(T * m)])
    u = np.linalg.lstsq(M, rhs, rcond=None)[0]
    assert np.allclose(u[:m], -K[0] @ x0 - v[0], atol=1e-8)


def test_spin_axis_design_is_stabilizing_and_periodic():
    """SpinAxisLQR's periodic design on the averaged FMU: the Riccati iteration converges
    (relative change < 1e-10), the closed-loop monodromy over one orbit has all multipliers
    inside the unit circle, and the gain table is periodic (j and j + N agree)."""
    ctrl = SpinAxisLQR(inputs=("current_cos2phi", "current_sin2phi"), **CASE)
    g = ctrl.gain
    assert g.change < 1e-10
    assert np.max(np.abs(g.closed_loop_multipliers)) < 1e-3
    assert g.index(0.3) == g.index(0.3 + 2 * math.pi)
    assert np.array_equal(g.control(0.3, ctrl.x_ref[:3]),
                          g.control(0.3 + 6 * math.pi, ctrl.x_ref[:3]))


def test_discretize_is_exact_for_a_double_integrator():
    """ZOH of x'' = u + c over h: Φ = [[1, h], [0, 1]], Γ = [h²/2, h], d = c [h²/2, h]."""
    h, c = 0.3, 0.7
    Phi, Gam, d = discretize([[0, 1], [0, 0]], [[0], [1]], [0, c], h)
    assert np.allclose(Phi, [[1, h], [0, 1]], atol=1e-15)
    assert np.allclose(Gam[:, 0], [h * h / 2, h], atol=1e-15)
    assert np.allclose(d, [c * h * h / 2, c * h], atol=1e-15)


def test_discretize_stacks_models_and_refuses_one_that_overflows():
    """A stack of models is discretized model by model (the MPC's new stages in one call);
    x' = 1000 x over one time unit (e^1000) is a ValueError naming the sample, with no
    numpy RuntimeWarning first (the fuzzer's SpinAxisLQR at e = 0.999999999 and at
    nominal_current = 1e6 overflowed inside scipy's expm before the design failed)."""
    import warnings

    h, c = 0.3, 0.7
    Phi, Gam, d = discretize([[[0, 1], [0, 0]], [[0, 0], [0, 0]]], [[[0], [1]], [[1], [0]]],
                             [[0, c], [c, 0]], h)
    assert np.allclose(Phi[0], [[1, h], [0, 1]], atol=1e-15)
    assert np.allclose(Phi[1], np.eye(2), atol=1e-15)
    assert np.allclose(Gam[1, :, 0], [h, 0], atol=1e-15)
    assert np.allclose(d[1], [c * h, 0], atol=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="h = 1"):
            discretize([[1000.0]], [[1.0]], [0.0], 1.0)


@pytest.mark.parametrize("keyword, value", [("eccentricity", 0.999999999),
                                            ("nominal_current", 1e6)])
def test_a_design_whose_sampled_model_overflows_is_refused_without_warnings(keyword, value):
    """SpinAxisLQR where the linearized spin-plane model grows past a double over one
    sample: the ValueError of a failed design (naming the design point), and no numpy
    RuntimeWarning from the matrix exponential before it."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match="no periodic LQR design"):
            SpinAxisLQR(**dict(CASE, **{keyword: value}))


amplitudes = st.lists(st.floats(-30, 30, allow_nan=False), min_size=3, max_size=3)


@settings(max_examples=200, deadline=None)
@given(u=amplitudes, prev=amplitudes, limit=st.floats(0.5, 20), step=st.floats(1e-3, 5))
def test_bound_command_respects_magnitude_and_slew(u, prev, limit, step):
    """The sent amplitudes have peak current |I0| + hypot(I_c, I_s) <= limit; when the
    previous ones were within the limit the change of each is <= the slew step too."""
    prev = project_current(np.array(prev), limit)
    out = bound_command(np.array(u), prev, limit, step)
    assert abs(out[0]) + math.hypot(out[1], out[2]) <= limit * (1 + 1e-12)
    # (to the rounding of a difference of numbers of the size of the limit)
    assert np.max(np.abs(out - prev)) <= step + 1e-14 * (1 + limit)


def test_bound_command_magnitude_wins_over_slew():
    """Previous amplitudes above a (lowered) limit: the magnitude bound is met at once."""
    out = bound_command(np.array([0.0, 8.0, 0.0]), np.array([0.0, 8.0, 0.0]), 2.0, 0.1)
    assert math.hypot(out[1], out[2]) <= 2.0 + 1e-12


@pytest.mark.parametrize("keyword, value", [("current_scale", 1e200), ("current_scale", 1e-200),
                                            ("pointing_scale", 1e-200),
                                            ("pointing_scale", 1e200)])
def test_weights_that_overflow_are_refused_by_name_without_a_numpy_warning(keyword, value):
    """A Bryson scale whose 1/scale² is not a positive finite double (the fuzzer's
    1e200) is a ValueError naming the scale, not numpy's RuntimeWarning then an error."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=keyword):
            SpinAxisLQR(**CASE, **{keyword: value})


@pytest.mark.parametrize("keyword, value, says", [
    ("fixed_inputs", {"a": 1.0}, "fixed_inputs: OneBarTether has no input 'a'"),
    ("nominal", {"epss": 0.1}, "nominal: OneBarTether has no input 'epss' (did you mean 'eps'"),
    ("parameters", {"inclinaton": 0.5}, "parameters: OneBarTether has no variable 'inclinaton'"),
    ("state_scales", {"thetta": 0.1}, "state_scales: OneBarTether has no state 'thetta'"),
    ("input_scales", {"eps": 0.1, "epss": 0.1},
     "input_scales: OneBarTether has no controlled input 'epss' (did you mean 'eps'"),
])
def test_periodic_orbit_lqr_refuses_names_the_model_lacks_by_keyword(keyword, value, says):
    """A name that is not the model's (the fuzzer's fixed_inputs={'a': 1.0}) is a ValueError
    naming the keyword, the kind of variable it takes and the close names, before any
    design work; a misspelt state_scales entry no longer falls back to the nominal
    silently, nor is an input_scales entry for no controlled input ignored."""
    from spintether_fmu.controllers.lqr import PeriodicOrbitLQR

    kwargs = dict(parameters={"inclination": 0.5}, nominal={"eps": 0.1},
                  bounds={"eps": [0.0, 0.2]}, samples=16, substeps=1,
                  orbit_period=2 * math.pi)
    if keyword == "nominal":
        kwargs["bounds"] = {"epss": [0.0, 0.2]}
    kwargs[keyword] = value
    with pytest.raises(ValueError) as info:
        PeriodicOrbitLQR("OneBarTether", **kwargs)
    assert says in str(info.value)
