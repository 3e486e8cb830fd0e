"""Physics of the OneBarTether FMU (rigid dumbbell, Pelaez et al. 2000 = the two-bar paper's
Ref. 8): its equations against the literature form, its eps = 0 linearization, its
first-order periodic solution, conservation and symmetry, and the rigid limit of the
TwoBarTether FMU. Everything goes through the built FMUs (FMPy)."""

from __future__ import annotations

import subprocess
import sys

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import spintether_fmu
from spintether_fmu.fmi import ExtractedFMU

STATES = ["theta", "phi", "theta_rate", "phi_rate"]
DERIVATIVES = [f"der({n})" for n in STATES]


@pytest.fixture(scope="module")
def fmu():
    handle = ExtractedFMU(spintether_fmu.fmu_path("OneBarTether"))
    yield handle
    handle.close()


@pytest.fixture(scope="module")
def fmu_file():
    return str(spintether_fmu.fmu_path("OneBarTether"))


def literature_rhs(nu, x, eps, inc):
    """Pelaez et al. (2000) one-bar equations, phi positive toward the orbital angular
    momentum (the two-bar paper's convention), typed independently of the derivation:
      theta'' - 2 (1 + theta') phi' tan phi + 3 s theta c theta
          = -eps [ci + tan phi si (2 s nu c theta - c nu s theta)]
      phi'' + s phi c phi [(1 + theta')^2 + 3 c^2 theta] = eps si (c theta c nu + 2 s theta s nu)
    """
    th, ph, thd, phd = x
    si, ci, snu, cnu = np.sin(inc), np.cos(inc), np.sin(nu), np.cos(nu)
    thdd = (2 * (1 + thd) * phd * np.tan(ph) - 3 * np.sin(th) * np.cos(th)
            - eps * (ci + np.tan(ph) * si * (2 * snu * np.cos(th) - cnu * np.sin(th))))
    phdd = (-np.sin(ph) * np.cos(ph) * ((1 + thd) ** 2 + 3 * np.cos(th) ** 2)
            + eps * si * (np.cos(th) * cnu + 2 * np.sin(th) * snu))
    return np.array([thd, phd, thdd, phdd])


def test_equations_are_the_literature_form(fmu):
    """fmi2GetDerivatives equals the literature one-bar equations (typed in this test) to
    1e-13 at random states, times, currents and inclinations; with current modulation the
    current is eps (1 + k cos 2(nu - nu_peak))."""
    rng = np.random.default_rng(4)
    for _ in range(6):
        inc, nu, eps = rng.uniform(0, np.pi), rng.uniform(-5, 5), rng.normal(0, 0.5)
        k, peak = rng.uniform(0, 1), rng.uniform(0, 3)
        x = 0.6 * rng.standard_normal(4)
        with fmu.instantiate("ModelExchange") as inst:
            inst.initialize(dict(inclination=inc, current_modulation=k,
                                 current_modulation_peak=peak), start_time=nu)
            inst.set(dict(eps=eps))
            inst.set_states(x)
            ours = inst.derivatives()
        eps_now = eps * (1 + k * np.cos(2 * (nu - peak)))
        np.testing.assert_allclose(ours, literature_rhs(nu, x, eps_now, inc), rtol=1e-13,
                                   atol=1e-13)


def test_free_librations_sqrt3_and_2(fmu):
    """eps = 0: the linearization about the local vertical (directional derivatives) has
    the classical gravity-gradient frequencies sqrt(3) (in-plane) and 2 (out-of-plane) to
    1e-12, any inclination."""
    for inc in (0.0, 0.7):
        with fmu.instantiate("ModelExchange") as inst:
            inst.initialize(dict(inclination=inc))
            A = inst.jacobian(DERIVATIVES, STATES)
        w = np.sort(np.abs(np.linalg.eigvals(A).imag))[::2]
        np.testing.assert_allclose(w, [np.sqrt(3), 2], rtol=1e-12)


def test_first_order_periodic_solution(fmu_file):
    """From the literature equations at O(eps): theta'' + 3 theta = -eps ci and phi'' + 4 phi
    = eps si c nu, so theta = -(eps/3) ci, phi = (eps/3) si c nu. Started there, the FMU stays
    within O(eps^2): max deviation / eps^2 agrees to 2 % at eps = 0.01 and 0.02 (i = 45 deg,
    two orbits) and is below 1."""
    inc = np.pi / 4
    ratio = []
    for eps in (0.01, 0.02):
        start = dict(inclination=inc, eps=eps, theta=-eps * np.cos(inc) / 3,
                     phi=eps * np.sin(inc) / 3, theta_rate=0.0, phi_rate=0.0,
                     cs_tolerance=1e-12)
        r = fmpy.simulate_fmu(fmu_file, fmi_type="CoSimulation", start_values=start,
                              stop_time=4 * np.pi, output_interval=0.02, output=["theta", "phi"])
        nu = r["time"]
        dev = max(np.max(np.abs(r["theta"] + eps * np.cos(inc) / 3)),
                  np.max(np.abs(r["phi"] - eps * np.sin(inc) / 3 * np.cos(nu))))
        ratio.append(dev / eps**2)
    assert ratio[0] < 1.0
    assert abs(ratio[1] / ratio[0] - 1) < 0.02, ratio


def test_jacobi_integral_conserved_over_100_orbits(fmu_file):
    """eps = 0: the Jacobi integral (phi'^2 + c^2 phi theta'^2)/2 - (3 c^2 phi c^2 theta -
    s^2 phi)/2 is constant over 100 orbits to 1e-8 of the libration energy (h + 3/2)."""
    r = fmpy.simulate_fmu(fmu_file, fmi_type="CoSimulation", stop_time=200 * np.pi,
                          start_values=dict(theta=0.3, phi=-0.2, theta_rate=0.1,
                                            phi_rate=0.2, cs_tolerance=1e-12),
                          output_interval=2 * np.pi, output=["jacobi"])
    h = r["jacobi"]
    expected = 0.5 * (0.2**2 + np.cos(0.2) ** 2 * 0.1**2) - 0.5 * (
        3 * np.cos(0.2) ** 2 * np.cos(0.3) ** 2 - np.sin(0.2) ** 2)
    assert h[0] == pytest.approx(expected, rel=1e-14)
    assert np.max(np.abs(h - h[0])) < 1e-8 * (h[0] + 1.5)


def test_energy_balance(fmu):
    """d jacobi / d nu = power_electrodynamic (the Lorentz work) exactly, from the FMU's
    directional derivative of jacobi along x', to 1e-12."""
    rng = np.random.default_rng(9)
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(dict(inclination=0.9, current_modulation=0.5), start_time=1.1)
        inst.set(dict(eps=0.4))
        for _ in range(3):
            inst.set_states(0.4 * rng.standard_normal(4))
            dh = inst.directional_derivative(["jacobi"], STATES, inst.derivatives())[0]
            assert dh == pytest.approx(inst.get("power_electrodynamic"), rel=1e-12)


def test_half_period_mirror_symmetry(fmu):
    """(theta, phi)(nu) -> (theta, -phi)(nu + pi) maps solutions to solutions:
    x'(nu + pi, P x) = P x'(nu, x), P = diag(1, -1, 1, -1), to 1e-14."""
    P = np.diag([1.0, -1.0, 1.0, -1.0])
    x = np.array([0.2, 0.3, -0.4, 0.1])
    out = []
    for t, state in ((0.8, x), (0.8 + np.pi, P @ x)):
        with fmu.instantiate("ModelExchange") as inst:
            inst.initialize(dict(inclination=0.6, current_modulation=0.4), start_time=t)
            inst.set(dict(eps=0.7))
            inst.set_states(state)
            out.append(inst.derivatives())
    np.testing.assert_allclose(out[1], P @ out[0], rtol=0, atol=1e-14)


def test_two_bar_model_reduces_to_one_bar_on_straight_configurations(fmu):
    """Rigid limit, through both FMUs: for a straight two-bar tether (theta2 = theta1,
    phi2 = phi1, equal rates) with a non-uniform mass and current distribution,
    jacobi_two = I_O jacobi_one, and the virtual work of a rigid rotation,
    Q_theta1 + Q_theta2 (resp. phi), equals I_O Q_theta (resp. phi) of the one-bar model
    with eps = (C/3)(eps1 L^2 + (eps2/fe2) L (1 - L) + eps2 (1 - L)^2) / I_O, where
    I_O = int s^2 dm / (m_B L^2) and C = 3 + delta1 + delta2 (to 1e-13)."""
    L, d1, d2, fe2, inc, nu = 0.3, 0.7, 0.2, 0.35, 0.8, 1.7
    eps1, eps2 = 0.4, 0.15
    I_O = d1 * L**2 / 3 + d2 * (L**2 + L * (1 - L) + (1 - L) ** 2 / 3) + 1
    eps = (3 + d1 + d2) / 3 * (eps1 * L**2 + eps2 / fe2 * L * (1 - L)
                               + eps2 * (1 - L) ** 2) / I_O
    q, qd = np.array([0.25, -0.3]), np.array([0.2, -0.1])
    two = ExtractedFMU(spintether_fmu.fmu_path("TwoBarTether"))
    try:
        with two.instantiate("ModelExchange") as inst:
            inst.initialize(dict(Lambda=L, delta1=d1, delta2=d2, fe2=fe2, inclination=inc),
                            start_time=nu)
            inst.set(dict(eps1=eps1, eps2=eps2))
            inst.set_states(np.concatenate([q, q, qd, qd]))
            h2, Qt1, Qp1, Qt2, Qp2 = inst.get(["jacobi", "Q_theta1", "Q_phi1", "Q_theta2",
                                              "Q_phi2"])
    finally:
        two.close()
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(dict(inclination=inc), start_time=nu)
        inst.set(dict(eps=eps))
        inst.set_states(np.concatenate([q, qd]))
        h1, Qt, Qp = inst.get(["jacobi", "Q_theta", "Q_phi"])
    assert h2 == pytest.approx(I_O * h1, rel=1e-13)
    assert Qt1 + Qt2 == pytest.approx(I_O * Qt, rel=1e-13)
    assert Qp1 + Qp2 == pytest.approx(I_O * Qp, rel=1e-13)


def _periodic_orbit_and_monodromy(inst, x_guess, tol=1e-13):
    """Newton shooting for the 2 pi-periodic orbit; the monodromy matrix from the
    variational equations with the FMU's Jacobian (directional derivatives)."""
    def flow(x0):
        def f(t, z):
            inst.setTime(t)
            inst.set_states(z[:4])
            A = inst.jacobian(DERIVATIVES, STATES)
            return np.concatenate([inst.derivatives(), (A @ z[4:].reshape(4, 4)).ravel()])
        sol = solve_ivp(f, (0.0, 2 * np.pi), np.concatenate([x0, np.eye(4).ravel()]),
                        method="DOP853", rtol=1e-12, atol=1e-14)
        return sol.y[:4, -1], sol.y[4:, -1].reshape(4, 4)

    x = np.array(x_guess, dtype=float)
    for _ in range(8):
        xT, Phi = flow(x)
        step = np.linalg.solve(Phi - np.eye(4), x - xT)
        x += step
        if np.max(np.abs(step)) < tol:
            return x, flow(x)[1]
    raise AssertionError("shooting did not converge")


@pytest.mark.long
def test_floquet_multipliers_reproduce_ref8(fmu):
    """Ref. 8 (quoted in the two-bar paper before Fig. 6, and the spec):
    |lambda_{1,2}| = 1 + (pi/9) ci s^2 i eps^3 + O(eps^4), |lambda_{3,4}| = 1 - (pi/9) ci s^2 i
    eps^3. On the exact periodic orbit (shooting) at i = 45 deg: sigma = (|lambda| - 1)/eps^3
    is +-pi/9 ci s^2 i within 1e-3 relative at eps = 0.05 for all four multipliers, its
    deviation from it shrinks like eps^2 (factor 3-5 from eps = 0.1 to 0.05), and
    det(monodromy) = 1 (volume preserving flow) to 1e-12."""
    inc = np.pi / 4
    sigma0 = np.pi / 9 * np.cos(inc) * np.sin(inc) ** 2
    deviation = {}
    for eps in (0.05, 0.1):
        with fmu.instantiate("ModelExchange") as inst:
            inst.initialize(dict(inclination=inc))
            inst.set(dict(eps=eps))
            guess = [-eps * np.cos(inc) / 3, eps * np.sin(inc) / 3, 0.0, 0.0]
            _, Phi = _periodic_orbit_and_monodromy(inst, guess)
        assert np.linalg.det(Phi) == pytest.approx(1.0, abs=1e-12)
        sigma = np.sort((np.abs(np.linalg.eigvals(Phi)) - 1) / eps**3)
        expected = np.array([-sigma0, -sigma0, sigma0, sigma0])
        deviation[eps] = np.max(np.abs(sigma - expected))
        if eps == 0.05:
            assert deviation[eps] < 1e-3 * sigma0, (sigma, sigma0)
    assert 3 < deviation[0.1] / deviation[0.05] < 5, deviation


def test_tip_position(fmu):
    """B = L u with u = (c phi c theta, -s phi, c phi s theta), per unit L."""
    th, ph = 0.4, -0.3
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize()
        inst.set_states([th, ph, 0.0, 0.0])
        B = inst.get(["B_x", "B_y", "B_z"])
    np.testing.assert_allclose(B, [np.cos(ph) * np.cos(th), -np.sin(ph),
                                   np.cos(ph) * np.sin(th)], atol=1e-15)


@pytest.mark.long
def test_generated_code_is_up_to_date():
    """one_bar/derive.py re-derives the equations, checks them against the literature form
    and the two-bar rigid limit, and confirms the committed generated files (a few s)."""
    script = spintether_fmu.source_root() / "one_bar" / "derive.py"
    result = subprocess.run([sys.executable, str(script), "--check"], capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "up to date" in result.stdout
