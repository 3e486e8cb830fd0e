"""Physics of the TwoBarTether FMU against the two-bar paper (Pelaez et al., "Two-bar model
for the dynamics and stability of electrodynamic tethers"), the spec (two_bar.md) and
independent derivations. Everything goes through the built FMU (FMPy): Jacobians are the
FMU's directional derivatives, trajectories its Co-Simulation integrator."""

from __future__ import annotations

import subprocess
import sys

import fmpy
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import spintether_fmu
from spintether_fmu.cosim.published import (FIG2A_CRITICAL, FIG2A_MASS_RATIOS,
                                            PROSEDS_CRITICAL, PROSEDS_LATERAL_FREQUENCIES,
                                            PROSEDS_PERIODIC_SOLUTION, uniform_first_order)
from spintether_fmu.fmi import ExtractedFMU, FMIError

STATES = ["theta1", "phi1", "theta2", "phi2",
          "theta1_rate", "phi1_rate", "theta2_rate", "phi2_rate"]
DERIVATIVES = [f"der({n})" for n in STATES]
INPUTS = ["eps1", "eps2"]
# (theta, phi)(nu) -> (theta, -phi)(nu + pi) acts on the state as P
P_MIRROR = np.diag([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0])

PROSEDS_ROUNDED = dict(Lambda=1 / 3, delta1=0.49, delta2=0.098)          # the paper's digits
PROSEDS_EXACT = dict(Lambda=1 / 3, delta1=10 / 20.4, delta2=2 / 20.4)    # 10 kg, 2 kg, 20.4 kg


def uniform(delta, inclination):
    """Uniform conductive tether (spec): Lambda = 1/2, delta1 = delta2 = delta/2, f_e = 1/2."""
    return dict(Lambda=0.5, delta1=delta / 2, delta2=delta / 2, fe2=0.5,
                inclination=inclination)


@pytest.fixture(scope="module")
def fmu():
    handle = ExtractedFMU(spintether_fmu.fmu_path("TwoBarTether"))
    yield handle
    handle.close()


@pytest.fixture(scope="module")
def fmu_file():
    return str(spintether_fmu.fmu_path("TwoBarTether"))


def omega2_paper(Lam, d1, d2):
    """Paper eq. (9)."""
    return np.sqrt(3 * (6 + 2 * d2 + Lam * d2) * ((3 * d2 + 2 * d1) * Lam + 3 * d2 + 6)
                   / (Lam * (1 - Lam) * (3 * d2**2 + (12 + 4 * d1) * d2 + 12 * d1)))


def critical_Lambda_paper(d1, d2):
    """Paper eq. (10)."""
    return (-d2 - 3 + np.sqrt(3 * d2**2 + 12 * d2 + 9 + d1 * d2 + 3 * d1)) / (2 * d2 + d1)


def linearization(fmu, parameters, nu=0.0, x=None, inputs=None):
    """A = d der / d x and B = d der / d (eps1, eps2) from fmi2GetDirectionalDerivative."""
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(parameters, start_time=nu)
        if x is not None:
            inst.set_states(x)
        if inputs:
            inst.set(inputs)
        return inst.jacobian(DERIVATIVES, STATES), inst.jacobian(DERIVATIVES, INPUTS)


def free_frequencies(fmu, parameters):
    """The four eps = 0 frequencies (per omega) about the local vertical, ascending."""
    A, _ = linearization(fmu, parameters)
    lam = np.linalg.eigvals(A)
    assert np.max(np.abs(lam.real)) < 1e-9 * np.max(np.abs(lam)), "not a centre"
    return np.sort(np.abs(lam.imag))[::2]


def first_order_periodic_solution(fmu, parameters, eps1_weight=1.0, eps2_weight=0.0):
    """The O(eps) periodic solution x = eps (x0 + Re(X e^{i nu})) of x' = A x + b(nu) eps,
    b = d der / d eps at the vertical, by harmonic balance. b(nu) = b0 + bc c nu + bs s nu
    exactly (the field is), sampled at nu = 0, pi/2, pi, 3pi/2. Returns x(nu) / eps."""
    A, _ = linearization(fmu, parameters)
    b = {}
    for k in range(4):
        nu = k * np.pi / 2
        _, B = linearization(fmu, parameters, nu=nu)
        b[k] = B @ [eps1_weight, eps2_weight]
    b0, bc, bs = (b[0] + b[2]) / 2, (b[0] - b[2]) / 2, (b[1] - b[3]) / 2
    x0 = np.linalg.solve(A, -b0)
    X = np.linalg.solve(1j * np.eye(8) - A, bc - 1j * bs)
    return lambda nu: x0[:, None] + np.real(X[:, None] * np.exp(1j * np.atleast_1d(nu)))


# ------------------------------------------------------------------ eps = 0 frequencies

def test_free_frequencies_proseds_match_paper(fmu):
    """ProSEDS (Lambda = 1/3, delta1 = 0.49, delta2 = 0.098; paper, text after eq. 10):
    frequencies sqrt(3), 2 (rigid librations) and omega2 ~ 8.81, omega4 ~ 8.87 within the
    printed digits; omega2 equals eq. (9) and omega4 = sqrt(1 + omega2^2) to 1e-10."""
    for params in (PROSEDS_ROUNDED, PROSEDS_EXACT):
        w = free_frequencies(fmu, params)
        w2 = omega2_paper(params["Lambda"], params["delta1"], params["delta2"])
        np.testing.assert_allclose(w, [np.sqrt(3), 2, w2, np.sqrt(1 + w2**2)], rtol=1e-10)
        w2_printed, w4_printed = PROSEDS_LATERAL_FREQUENCIES.values     # 8.81, 8.87
        assert abs(w[2] - w2_printed) < 0.005 and abs(w[3] - w4_printed) < 0.005, w


def test_free_frequencies_follow_eq9_for_delta1_01_delta2_05(fmu):
    """delta1 = 0.1, delta2 = 0.5 (paper Fig. 2a) at several Lambda: the FMU's frequencies
    are sqrt(3), 2, eq. (9) omega2 and sqrt(1 + omega2^2) to 1e-10."""
    for Lam in (0.2, 1 / 3, 0.5, 0.8):
        w = free_frequencies(fmu, dict(Lambda=Lam, delta1=0.1, delta2=0.5))
        w2 = omega2_paper(Lam, 0.1, 0.5)
        np.testing.assert_allclose(w, [np.sqrt(3), 2, w2, np.sqrt(1 + w2**2)], rtol=1e-10)


@pytest.mark.parametrize("delta", [0.4, 1.0, 2.5])
def test_free_frequencies_uniform_tether_formula(fmu, delta):
    """Uniform tether: omega2 = sqrt(3 (5 delta + 24)(11 delta + 24) / (delta (7 delta + 48)))
    (paper, text after Fig. 2), omega4 = sqrt(1 + omega2^2), to 1e-10."""
    w = free_frequencies(fmu, uniform(delta, 0.3))
    w2 = np.sqrt(3 * (5 * delta + 24) * (11 * delta + 24) / (delta * (7 * delta + 48)))
    np.testing.assert_allclose(w, [np.sqrt(3), 2, w2, np.sqrt(1 + w2**2)], rtol=1e-10)


@pytest.mark.parametrize("d1, d2, Lam_star, w2_star, w4_star, digits", [
    (10 / 20.4, 2 / 20.4, *PROSEDS_CRITICAL.values, 3),         # ProSEDS, unrounded deltas
    (*FIG2A_MASS_RATIOS.values, *FIG2A_CRITICAL.values, 2),     # paper, Fig. 2a case
])
def test_critical_length_ratio(fmu, d1, d2, Lam_star, w2_star, w4_star, digits):
    """Lambda* (eq. 10) minimizes omega2 and omega4: the minimum of the FMU's omega2(Lambda)
    is at eq. (10)'s Lambda* (to 1e-5) and Lambda*, omega2*, omega4* match the paper's
    printed values (ProSEDS 0.475, 8.437, 8.496; delta1 = 0.1, delta2 = 0.5: 0.466, 9.42,
    9.47) within their last digit."""
    res = minimize_scalar(lambda L: free_frequencies(fmu, dict(Lambda=L, delta1=d1,
                                                               delta2=d2))[2],
                          bounds=(0.2, 0.8), method="bounded", options={"xatol": 1e-7})
    assert abs(res.x - critical_Lambda_paper(d1, d2)) < 1e-5
    w = free_frequencies(fmu, dict(Lambda=res.x, delta1=d1, delta2=d2))
    assert abs(res.x - Lam_star) <= 0.5e-3
    half_ulp = 0.5 * 10.0**-digits
    assert abs(w[2] - w2_star) <= half_ulp and abs(w[3] - w4_star) <= half_ulp, w
    # omega4 is minimal at the same Lambda (omega4^2 = 1 + omega2^2)
    for dL in (-1e-3, 1e-3):
        assert free_frequencies(fmu, dict(Lambda=res.x + dL, delta1=d1, delta2=d2))[3] > w[3]


def test_hinge_damping_damps_only_the_lateral_modes(fmu):
    """With the hinge damper (README: torque on the relative rotation of the bars), the
    rigid-bar modes (eigenvectors {1,0,1,0}, {0,1,0,1}: no relative rotation) keep the
    frequencies sqrt(3), 2 undamped to 1e-10, and the lateral modes decay; with the default
    hinge_damping = 0 the paper's model is recovered (all four modes undamped)."""
    A, _ = linearization(fmu, dict(PROSEDS_EXACT, hinge_damping=0.05))
    lam = np.linalg.eigvals(A)
    rigid = [l for l in lam
             if abs(abs(l.imag) - np.sqrt(3)) < 1e-6 or abs(abs(l.imag) - 2) < 1e-6]
    assert len(rigid) == 4
    assert max(abs(l.real) for l in rigid) < 1e-10
    lateral = [l for l in lam if abs(l.imag) > 5]
    assert len(lateral) == 4 and max(l.real for l in lateral) < -1e-3, lateral


# ------------------------------------------------------------------ periodic solution

def test_first_order_periodic_solution_uniform_tether(fmu):
    """Uniform tether, first order (paper eqs. 16-19, spec): theta1 = -eps 4(d+3)/(11d+24) ci,
    phi1 = +eps 4(d+3)/(11d+24) si cnu, theta2 = -eps (4/3)(d+3)/(5d+24) ci,
    phi2 = +eps (4/3)(d+3)/(5d+24) si cnu, from the FMU's Jacobians, to 1e-9."""
    nu = np.linspace(0, 2 * np.pi, 9)
    for delta, inc in [(1.0, np.pi / 4), (0.4, 0.3)]:
        x = first_order_periodic_solution(fmu, uniform(delta, inc), 1.0, 1.0)(nu)
        first = uniform_first_order(delta, inc)          # paper eqs. (16)-(19), order ε
        const = np.ones_like(nu)
        expected = np.array([first[("theta1", 0, "cos")] * const,
                             first[("phi1", 1, "cos")] * np.cos(nu),
                             first[("theta2", 0, "cos")] * const,
                             first[("phi2", 1, "cos")] * np.cos(nu)])
        np.testing.assert_allclose(x[:4], expected, atol=1e-9)


def test_first_order_periodic_solution_proseds(fmu):
    """ProSEDS, first order (paper eqs. 12-15): theta1 = -0.11867 ci eps1,
    phi1 = 0.11867 si cnu eps1 (printed digits, with the paper's rounded deltas), and no
    O(eps1) term in theta2, phi2 (the inert bar hangs along the local vertical)."""
    inc = 0.6
    x = first_order_periodic_solution(fmu, dict(PROSEDS_ROUNDED, inclination=inc))
    theta1, phi1_amp = x(0.0)[0, 0] / np.cos(inc), x(0.0)[1, 0] / np.sin(inc)
    theta1_term, phi1_term = (t for t in PROSEDS_PERIODIC_SOLUTION if t.power == 1)
    theta1_printed = theta1_term.printed[0] * theta1_term.scale       # -0.11867
    phi1_printed = phi1_term.printed[0] * phi1_term.scale             # 0.11867
    assert abs(theta1 - theta1_printed) < 0.5e-5 and abs(phi1_amp - phi1_printed) < 0.5e-5
    nu = np.linspace(0, 2 * np.pi, 7)
    assert np.max(np.abs(x(nu)[[2, 3, 6, 7]])) < 1e-10


def test_small_current_stays_on_first_order_solution(fmu_file, fmu):
    """Started on the first-order periodic solution, a simulation at small eps stays within
    O(eps^2) of it for two orbits: max deviation / eps^2 is the same (to 2 %) at eps = 0.01
    and 0.02 (uniform tether, delta = 1, i = 45 deg) and below 1."""
    params = uniform(1.0, np.pi / 4)
    xp = first_order_periodic_solution(fmu, params, 1.0, 1.0)
    ratio = []
    for eps in (0.01, 0.02):
        start = dict(params, eps1=eps, eps2=eps, cs_tolerance=1e-12,
                     **dict(zip(STATES, eps * xp(0.0)[:, 0])))
        r = fmpy.simulate_fmu(fmu_file, fmi_type="CoSimulation", start_values=start,
                              stop_time=4 * np.pi, output_interval=0.02, output=STATES[:4])
        ref = eps * xp(r["time"])
        dev = max(np.max(np.abs(r[n] - ref[k])) for k, n in enumerate(STATES[:4]))
        ratio.append(dev / eps**2)
    assert ratio[0] < 1.0
    assert abs(ratio[1] / ratio[0] - 1) < 0.02, ratio


# ------------------------------------------------------------------ conservation, balance

def test_jacobi_integral_conserved_over_100_orbits(fmu_file):
    """eps = 0, no damping: the Jacobi integral is constant over 100 orbits to 1e-8 of the
    oscillation energy (h - h_vertical), with Co-Simulation tolerance 1e-12; the ProSEDS
    value at the vertical is -(3/2) int x^2 dm = -(3/2)(delta1 L^2/3 + delta2 (L^2 + L(1-L)
    + (1-L)^2/3) + 1)."""
    x0 = dict(theta1=0.05, phi1=-0.04, theta2=0.08, phi2=0.03, theta1_rate=0.02,
              phi1_rate=0.05, theta2_rate=-0.1, phi2_rate=0.2)
    r = fmpy.simulate_fmu(fmu_file, fmi_type="CoSimulation",
                          start_values=dict(x0, cs_tolerance=1e-12), stop_time=200 * np.pi,
                          output_interval=2 * np.pi, output=["jacobi"])
    L, d1, d2 = PROSEDS_EXACT["Lambda"], PROSEDS_EXACT["delta1"], PROSEDS_EXACT["delta2"]
    h_vertical = -1.5 * (d1 * L**2 / 3 + d2 * (L**2 + L * (1 - L) + (1 - L) ** 2 / 3) + 1)
    h = r["jacobi"]
    assert r["time"][-1] == pytest.approx(200 * np.pi)
    assert np.max(np.abs(h - h[0])) < 1e-8 * (h[0] - h_vertical)
    zero = fmpy.simulate_fmu(fmu_file, stop_time=0.1, output=["jacobi"])
    assert zero["jacobi"][0] == pytest.approx(h_vertical, rel=1e-14)


def test_energy_balance_with_current_and_damping(fmu):
    """d jacobi / d nu = power_electrodynamic - power_dissipated (Lorentz work and hinge
    dissipation, README), exactly: the FMU's directional derivative of jacobi along x'
    equals the two power outputs to 1e-12, at random states with current, modulation and
    damping."""
    rng = np.random.default_rng(5)
    params = dict(PROSEDS_EXACT, inclination=0.5, hinge_damping=0.3, current_modulation=0.4,
                  fe2=0.4)
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(params, start_time=0.7)
        inst.set(dict(eps1=0.3, eps2=-0.2))
        for _ in range(3):
            inst.set_states(0.3 * rng.standard_normal(8))
            xdot = inst.derivatives()
            dh = inst.directional_derivative(["jacobi"], STATES, xdot)[0]
            p_ed, p_d = inst.get(["power_electrodynamic", "power_dissipated"])
            assert p_d > 0
            assert dh == pytest.approx(p_ed - p_d, rel=1e-12, abs=1e-14)


# ------------------------------------------------------------------ Jacobian, symmetries

def test_directional_derivatives_match_central_differences(fmu):
    """d der / d (x, eps) from fmi2GetDirectionalDerivative (complex step) equals central
    finite differences (step 1e-5, Richardson-extrapolated) to 1e-7 of each row's largest
    entry, at random states with every term active (current, modulation, damping)."""
    rng = np.random.default_rng(11)
    params = dict(PROSEDS_EXACT, inclination=0.9, hinge_damping=0.2, current_modulation=0.3)
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(params, start_time=1.3)
        u0 = np.array([0.4, 0.25])
        x0 = 0.3 * rng.standard_normal(8)
        inst.set(dict(zip(INPUTS, u0)))
        inst.set_states(x0)
        jac = np.hstack([inst.jacobian(DERIVATIVES, STATES),
                         inst.jacobian(DERIVATIVES, INPUTS)])

        def f(z):
            inst.set_states(z[:8])
            inst.set(dict(zip(INPUTS, z[8:])))
            return inst.derivatives()

        z0 = np.concatenate([x0, u0])
        fd = np.zeros_like(jac)
        for j in range(10):
            e = np.zeros(10)
            central = []
            for h in (1e-5, 0.5e-5):
                e[j] = h
                central.append((f(z0 + e) - f(z0 - e)) / (2 * h))
            fd[:, j] = (4 * central[1] - central[0]) / 3
    scale = np.max(np.abs(jac), axis=1, keepdims=True)
    assert np.all(np.abs(jac - fd) <= 1e-7 * scale), np.max(np.abs(jac - fd) / scale)


def test_half_period_mirror_symmetry_of_the_equations(fmu):
    """(theta, phi)(nu) -> (theta, -phi)(nu + pi) maps solutions to solutions (spec):
    x'(nu + pi, P x) = P x'(nu, x) at random states, with currents and modulation, to 1e-13."""
    rng = np.random.default_rng(3)
    params = dict(PROSEDS_EXACT, inclination=0.8, current_modulation=0.5, hinge_damping=0.1,
                  fe2=0.3)
    for nu in (0.4, 2.9):
        x = 0.4 * rng.standard_normal(8)
        out = []
        for t, state in ((nu, x), (nu + np.pi, P_MIRROR @ x)):
            with fmu.instantiate("ModelExchange") as inst:
                inst.initialize(params, start_time=t)
                inst.set(dict(eps1=0.6, eps2=0.3))
                inst.set_states(state)
                out.append(inst.derivatives())
        np.testing.assert_allclose(out[1], P_MIRROR @ out[0], rtol=0, atol=1e-13)


def test_half_period_mirror_maps_trajectories(fmu_file):
    """The mirror symmetry on trajectories: the solution from P x0 at nu0 + pi equals P times
    the solution from x0 at nu0, over one orbit, to 1e-9 (Co-Simulation, tolerance 1e-12)."""
    x0 = np.array([0.1, 0.05, -0.05, 0.12, 0.0, 0.1, 0.3, -0.2])
    params = dict(PROSEDS_EXACT, inclination=0.7, eps1=0.5, current_modulation=0.2,
                  cs_tolerance=1e-12)
    runs = []
    for nu0, x in ((0.3, x0), (0.3 + np.pi, P_MIRROR @ x0)):
        r = fmpy.simulate_fmu(fmu_file, fmi_type="CoSimulation", start_time=nu0,
                              stop_time=nu0 + 2 * np.pi, output_interval=np.pi / 8,
                              start_values=dict(params, **dict(zip(STATES, x))),
                              output=STATES)
        runs.append(np.array([r[n] for n in STATES]))
    np.testing.assert_allclose(runs[1], P_MIRROR @ runs[0], rtol=0, atol=1e-9)


def test_time_reversal_maps_eps_to_minus_eps(fmu):
    """(theta, phi)(nu) -> (-theta, -phi)(-nu) maps a solution at eps to one at -eps (spec):
    with x = (q, q'), x'(-nu, (-q, q'); -eps) = (q', -q'') where q'' = x'(nu, x; eps), to 1e-13
    (undamped: damping is not time-reversible)."""
    rng = np.random.default_rng(8)
    params = dict(PROSEDS_EXACT, inclination=1.1, current_modulation=0.3, fe2=0.7)
    R = np.diag([-1.0] * 4 + [1.0] * 4)
    for nu in (0.5, 2.0):
        x = 0.4 * rng.standard_normal(8)
        out = []
        for t, state, sign in ((nu, x, 1.0), (-nu, R @ x, -1.0)):
            with fmu.instantiate("ModelExchange") as inst:
                inst.initialize(params, start_time=t)
                inst.set(dict(eps1=0.5 * sign, eps2=0.2 * sign))
                inst.set_states(state)
                out.append(inst.derivatives())
        np.testing.assert_allclose(out[1], -R @ out[0], rtol=0, atol=1e-13)


# ------------------------------------------------------------------ geometry, domain

def test_positions_and_bend_angle(fmu):
    """T = Lambda u1 and B = T + (1 - Lambda) u2 (per unit L) with
    u = (c phi c theta, -s phi, c phi s theta); bend_angle = angle(u1, u2); theta_tip,
    phi_tip are the angles of OB in the same convention."""
    q = np.array([0.3, -0.2, -0.1, 0.4])
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(PROSEDS_EXACT)
        inst.set_states(np.concatenate([q, np.zeros(4)]))
        out = inst.get(["T_x", "T_y", "T_z", "B_x", "B_y", "B_z", "bend_angle", "theta_tip",
                        "phi_tip"])
    u = [np.array([np.cos(p) * np.cos(t), -np.sin(p), np.cos(p) * np.sin(t)])
         for t, p in (q[:2], q[2:])]
    L = PROSEDS_EXACT["Lambda"]
    T, B = L * u[0], L * u[0] + (1 - L) * u[1]
    np.testing.assert_allclose(out[:6], np.concatenate([T, B]), atol=1e-15)
    assert out[6] == pytest.approx(np.arccos(u[0] @ u[1]), rel=1e-12)
    assert out[7] == pytest.approx(np.arctan2(B[2], B[0]), rel=1e-14)
    assert out[8] == pytest.approx(np.arcsin(-B[1] / np.linalg.norm(B)), rel=1e-14)


def test_matches_generated_numpy_reference(fmu):
    """The FMU's derivatives equal those of the numpy right-hand side generated from the same
    derivation (fmu_src/two_bar/reference_rhs.py), to 1e-12: the C build, the mass-matrix
    solve and the variable wiring add nothing."""
    reference = _reference_module()
    rng = np.random.default_rng(2)
    params = dict(PROSEDS_EXACT, inclination=0.4, fe2=0.35, hinge_damping=0.2,
                  current_modulation=0.6, current_modulation_peak=0.3)
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(params, start_time=2.2)
        inst.set(dict(eps1=0.3, eps2=0.1))
        x = 0.5 * rng.standard_normal(8)
        inst.set_states(x)
        ours = inst.derivatives()
    ref = reference.rhs(2.2, x, eps1=0.3, eps2=0.1, **params)
    np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-12)


def _reference_module():
    import importlib.util

    path = spintether_fmu.source_root() / "two_bar" / "reference_rhs.py"
    spec = importlib.util.spec_from_file_location("two_bar_reference_rhs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("name, value", [("Lambda", 1.0), ("Lambda", 0.0), ("delta1", -0.1),
                                         ("fe2", 0.0), ("current_modulation", 1.5)])
def test_out_of_range_parameter_is_rejected_by_name(fmu, name, value):
    """A parameter outside its declared range is an fmi2Error whose message names it."""
    with fmu.instantiate("ModelExchange") as inst:
        with pytest.raises(FMIError, match=name):
            inst.initialize({name: value})


def test_massless_tether_is_rejected(fmu):
    """delta1 = delta2 = 0 (singular mass matrix, README) fails initialization, naming both."""
    with fmu.instantiate("ModelExchange") as inst:
        with pytest.raises(FMIError, match="delta1.*delta2"):
            inst.initialize(dict(delta1=0.0, delta2=0.0))
    with fmu.instantiate("ModelExchange") as inst:   # one massless bar is allowed
        inst.initialize(dict(delta1=0.0, delta2=0.2))
        assert np.all(np.isfinite(inst.derivatives()))


@pytest.mark.parametrize("k", [1, 2])
def test_coordinate_singularity_is_a_discard_naming_the_angle(fmu, k):
    """cos(phi_k) = 0 (bar k along the orbit normal): fmi2GetDerivatives returns fmi2Discard
    with a message naming phi_k, never NaN."""
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize()
        x = np.zeros(8)
        x[2 * k - 1] = np.pi / 2
        inst.set_states(x)
        with pytest.raises(FMIError, match=f"phi{k}") as err:
            inst.derivatives()
        assert err.value.status == 2 or "Discard" in str(err.value)


@pytest.mark.slow
def test_generated_code_is_up_to_date():
    """derive.py re-derives the equations, re-runs its checks against the paper (Lagrangian,
    Q's, eqs. 2, 6, 9, linear matrix) and confirms the committed generated files are what
    it produces (about 30 s)."""
    script = spintether_fmu.source_root() / "two_bar" / "derive.py"
    result = subprocess.run([sys.executable, str(script), "--check"], capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "up to date" in result.stdout
