"""SpinPlaneAveraged (issue 3): the spin-averaged (fast-spin) spin-plane model, checked
against the full model SpinningTether and the slides' three cases (spec:
spinning_tether.md, "Averaged (fast-spin) model" and "Published cases to reproduce")."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from spintether_fmu import spinning
from spintether_fmu.cosim.published import SLIDES_CASES as PUBLISHED_CASES
from spintether_fmu.cosim.published import SPIN_PLANE_ORBIT
from spintether_fmu.fmi import FMIError
from spinning_helpers import (DEG, angle_between, averaged_rhs, extracted, run_cs,
                              spin_normal)

AVERAGED, FULL = "SpinPlaneAveraged", "SpinningTether"
KB = ["kB_x", "kB_y", "kB_z"]
SLIDES_ORBIT = dict(inclination=SPIN_PLANE_ORBIT.values[0] * DEG,       # 50 deg
                    eccentricity=SPIN_PLANE_ORBIT.values[1])            # 0.75


def _kB(r):
    return np.c_[r["kB_x"], r["kB_y"], r["kB_z"]]


# -- the averaged equations are the phi-average of the full ones ------------------------------

@pytest.mark.long
def test_electrodynamic_harmonics_that_survive_the_spin_average_symbolically():
    """Symbolic phi-average of M_e/eps = (iB . b) iB - b, iB = cos phi e1 + sin phi e2,
    weighted by the current harmonics cos m phi, sin m phi: only m = 0 and m = 2 give a
    nonzero average; m = 0 gives -(1/2) P b - (kB . b) kB (its kB part spins the tether up
    or down), m = 2 gives (1/4)(b1 e1 - b2 e2) and (1/4)(b1 e2 + b2 e1), normal to kB."""
    phi, b1, b2, b3 = sp.symbols("phi b1 b2 b3", real=True)
    c, s = sp.cos(phi), sp.sin(phi)
    ib = b1 * c + b2 * s
    M = sp.Matrix([ib * c - b1, ib * s - b2, -b3])          # components on (e1, e2, kB)

    def average(weight):
        return (M * weight).applyfunc(
            lambda f: sp.simplify(sp.integrate(sp.expand(f), (phi, 0, 2 * sp.pi)) / (2 * sp.pi)))

    assert average(1) == sp.Matrix([-b1 / 2, -b2 / 2, -b3])
    assert average(sp.cos(2 * phi)) == sp.Matrix([b1 / 4, -b2 / 4, 0])
    assert average(sp.sin(2 * phi)) == sp.Matrix([b2 / 4, b1 / 4, 0])
    for m in (1, 3, 4):
        assert average(sp.cos(m * phi)) == sp.zeros(3, 1)
        assert average(sp.sin(m * phi)) == sp.zeros(3, 1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_averaged_fmu_rhs_is_the_phi_average_of_the_full_fmu_rhs(seed):
    """At a random spin-plane state, orbit point, tilted rotating dipole and current
    I(phi) = I0 + Ic cos 2phi + Is sin 2phi (+ harmonics 1, 3, 4 that must average out):
    the mean over 32 spin phases of the full FMU's dh/dtau, times dtau/dnu, equals the
    averaged FMU's d(Omega kB)/dnu to 1e-12 (32-point quadrature is exact for these
    trigonometric polynomials). The full FMU's output phi equals the quadrature phase."""
    rng = np.random.default_rng(seed)
    e, inc = rng.uniform(0.0, 0.8), rng.uniform(0.1, 3.0)
    theta, beta = rng.uniform(-np.pi, np.pi), rng.uniform(0.2, 2.9)
    Omega, nu = rng.choice([-1, 1]) * rng.uniform(5, 50), rng.uniform(-4, 12)
    I0, Ic, Is, I1, I3, I4 = rng.normal(size=6)
    params = dict(inclination=inc, eccentricity=e, dipole_tilt=0.2, dipole_ra0=1.0,
                  semi_major_axis=9.0e6, current_gradient=rng.uniform(-2, 2))
    k = spin_normal(theta, beta)
    e1 = np.array([np.cos(theta), np.sin(theta), 0.0])
    e2 = np.cross(k, e1)

    with extracted(AVERAGED).instantiate() as avg:
        avg.initialize(dict(params, theta0=theta, beta0=beta, spin_rate0=Omega))
        avg.setTime(nu)
        avg.set_states(np.r_[k, Omega])
        avg.set(dict(current=I0, current_cos2phi=Ic, current_sin2phi=Is))
        dk, dOmega = avg.derivatives()[:3], avg.derivatives()[3]
        tau = avg.get("tau")
    dh_dnu = dOmega * k + Omega * dk

    N = 32
    phis = 2 * np.pi * np.arange(N) / N
    total = np.zeros(3)
    with extracted(FULL).instantiate() as full:
        full.initialize(dict(params, theta0=theta, beta0=beta, spin_rate0=Omega))
        full.setTime(tau)
        for phi in phis:
            iB = np.cos(phi) * e1 + np.sin(phi) * e2
            full.set_states(np.r_[iB, Omega * k, nu, k])
            full.set(dict(current=I0 + Ic * np.cos(2 * phi) + Is * np.sin(2 * phi)
                          + I1 * np.cos(phi) + I3 * np.sin(3 * phi) + I4 * np.cos(4 * phi)))
            assert full.get("phi") == pytest.approx(phi, abs=1e-12)
            total += full.derivatives()[3:6]
    dtau_dnu = (1 - e * e) ** 1.5 / (1 + e * np.cos(nu)) ** 2
    expected = total / N * dtau_dnu
    assert np.allclose(dh_dnu, expected, rtol=0, atol=1e-12 * np.max(np.abs(expected)))


# -- tracking the full model ------------------------------------------------------------------

def _tracking_error(theta0, beta0, Omega, orbits=20):
    """Largest angle [deg] between the full and averaged kB at every perigee and apogee
    (tau = nu = pi N) over `orbits` orbits, both started at perigee with phi0 = 0."""
    p = dict(SLIDES_ORBIT, theta0=theta0, beta0=beta0, spin_rate0=float(Omega))
    times = np.pi * np.arange(2 * orbits + 1)
    full = run_cs(FULL, dict(p, phi0=0.0), times, KB, tolerance=1e-10)
    avg = run_cs(AVERAGED, p, times, KB, tolerance=1e-10)
    return np.degrees(np.max(angle_between(_kB(full), _kB(avg))))


def test_averaged_model_tracks_the_full_model_for_fast_spin():
    """Omega = 50, e = 0.75, 20 orbits (1000 spins): the averaged kB stays within 0.2 deg of
    the full model's from the slides' start (theta0 = 0, beta0 = 51 deg; measured 0.05 deg)
    and within 6 deg from a start far from equilibrium (60 deg, 30 deg; measured 4.4 deg),
    while that spin plane itself moves by ~80 deg."""
    err_slides = _tracking_error(0.0, 51 * DEG, 50)
    err_far = _tracking_error(60 * DEG, 30 * DEG, 50)
    print(f"Omega = 50: tracking error {err_slides:.3f} deg (slides' start), "
          f"{err_far:.3f} deg (far start)")
    assert err_slides < 0.2
    assert err_far < 6.0
    times = np.pi * np.arange(41)
    moved = run_cs(AVERAGED, dict(SLIDES_ORBIT, theta0=60 * DEG, beta0=30 * DEG,
                                  spin_rate0=50.0), times, KB)
    k = _kB(moved)
    assert np.degrees(np.max(angle_between(k, np.tile(k[0], (len(k), 1))))) > 60


def test_averaging_error_grows_as_the_spin_slows():
    """Spec caveat: at e = 0.75 the fast-spin assumption fails near perigee when
    Omega^2 < K(0) = 192. From (60 deg, 30 deg) over 20 orbits the tracking error is below
    5 deg at Omega = 64 (measured 1.9), below 20 deg at Omega = 32 (measured 11.6) and at
    least halves from 32 to 64, while at Omega = 16 and 8 the full model does not follow
    the averaged one at all (errors > 20 deg; measured 128 and 153 deg)."""
    errors = {Om: _tracking_error(60 * DEG, 30 * DEG, Om) for Om in (8, 16, 32, 64)}
    print("tracking error over 20 orbits [deg]: "
          + ", ".join(f"Omega = {Om}: {err:.2f}" for Om, err in errors.items()))
    assert errors[64] < 5.0
    assert errors[64] < 0.5 * errors[32]
    assert errors[32] < 20.0
    assert min(errors[16], errors[8]) > 20.0


# -- the slides' three cases ---------------------------------------------------------------------

#: (theta0 [deg], beta0 [deg], Omega) of the slides' cases I, II, III
SLIDES_CASES = {name: (c.theta0_deg, c.beta0_deg, c.spin_rate)
                for name, c in PUBLISHED_CASES.items()}


def _slides_case(label, orbits=40):
    th, be, Om = SLIDES_CASES[label]
    times = 2 * np.pi * np.arange(orbits + 1)
    r = run_cs(AVERAGED, dict(SLIDES_ORBIT, theta0=th * DEG, beta0=be * DEG, spin_rate0=Om),
               times, KB + ["spin_rate"], tolerance=1e-12)
    k = _kB(r)
    return np.degrees(angle_between(k, np.tile(spin_normal(th * DEG, be * DEG), (len(k), 1))))


def test_slides_case_I_stays_near_its_start():
    """Slides, case I (theta0 = 0, beta0 = 51 deg, Omega = +8; 'stable equilibrium'): over
    40 orbits the spin-plane normal stays within 2.5 deg of its start (measured 2.0 deg)."""
    dev = _slides_case("I")
    print(f"case I: max deviation {dev.max():.2f} deg")
    assert dev.max() < 2.5


def test_slides_case_II_departs_from_its_start():
    """Slides, case II (same spin plane, Omega = -8; 'unstable equilibrium'): the normal
    departs by more than 30 deg within 5 orbits (measured 42.7 deg at orbit 4), although it
    starts at the same place as case I."""
    dev = _slides_case("II")
    print(f"case II: deviation per orbit {np.round(dev[:8], 2)} deg")
    assert dev[:6].max() > 30.0
    assert dev[1] < 10.0         # slow start: it leaves a (near-)equilibrium


def test_slides_case_III_returns_after_two_orbits():
    """Slides, case III (theta0 = 37.79 deg, beta0 = -123.55 deg, Omega = 8; 'periodic
    orbit'): the one-orbit map takes the normal ~61 deg away and the next orbit brings it
    back, within 0.1 deg after every even number of orbits up to 40 (a period-2 orbit of the
    one-orbit map; measured <= 0.02 deg)."""
    dev = _slides_case("III")
    print(f"case III: odd orbits {dev[1::2].min():.1f}-{dev[1::2].max():.1f} deg, "
          f"even orbits max {dev[2::2].max():.3f} deg")
    assert dev[2::2].max() < 0.1
    assert dev[1::2].min() > 50.0


def test_vector_form_matches_the_slides_theta_beta_equations():
    """The FMU's regular vector form dkB/dnu = -(Kt/2 Omega)(kB . i_O)(kB x i_O) and the
    slides' (theta, beta) equations with P, S, F (independent numpy code) agree to 1e-8
    over 3 orbits of case III (beta stays away from 0 and pi there)."""
    inc, e = SLIDES_ORBIT["inclination"], SLIDES_ORBIT["eccentricity"]
    th0, be0, Om = SLIDES_CASES["III"]
    th0, be0 = th0 * DEG, be0 * DEG

    def slides(nu, y):
        th, be = y
        Kt = 3 * (1 + e * np.cos(nu)) / (1 - e * e) ** 1.5
        P = np.cos(nu) * np.sin(th) - np.cos(inc) * np.cos(th) * np.sin(nu)
        S = np.sin(inc) * np.sin(nu)
        F = np.cos(nu) * np.cos(th) + np.cos(inc) * np.sin(nu) * np.sin(th)
        return [0.5 * Kt / Om / np.sin(be) * ((S * S - P * P) / 2 * np.sin(2 * be)
                                               - S * P * np.cos(2 * be)),
                0.5 * Kt / Om * F * (S * np.cos(be) + P * np.sin(be))]

    times = np.linspace(0, 6 * np.pi, 61)
    ref = solve_ivp(slides, [0, times[-1]], [th0, be0], t_eval=times, method="DOP853",
                    rtol=1e-12, atol=1e-12)
    assert np.min(np.abs(np.sin(ref.y[1]))) > 0.3
    r = run_cs(AVERAGED, dict(SLIDES_ORBIT, theta0=th0, beta0=be0, spin_rate0=Om), times, KB,
               tolerance=1e-12)
    assert np.max(np.abs(_kB(r) - spin_normal(*ref.y).T)) < 1e-8
    vec = solve_ivp(averaged_rhs, [0, times[-1]], spin_normal(th0, be0), t_eval=times,
                    args=(inc, e, Om), method="DOP853", rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(_kB(r) - vec.y.T)) < 1e-8


# -- integrals, spin-up, time variable, validation ------------------------------------------------

def test_averaged_jacobi_is_conserved_for_a_circular_orbit():
    """e = 0, no current: the spin average of J, Omega^2/2 - Omega k_O . kB - (3/4)(1 -
    (kB . i_O)^2), is conserved by the averaged flow: drift < 1e-7 over 100 orbits
    (measured 1.7e-8 at cs_tolerance 1e-10; J0 = 8.17)."""
    times = np.linspace(0, 200 * np.pi, 101)
    r = run_cs(AVERAGED, dict(eccentricity=0.0, theta0=40 * DEG, beta0=70 * DEG,
                              spin_rate0=5.0), times, ["jacobi", "spin_rate", "k_norm_error"])
    drift = np.max(np.abs(r["jacobi"] - r["jacobi"][0]))
    print(f"averaged Jacobi drift over 100 orbits {drift:.2e}")
    assert drift < 1e-7
    assert np.all(r["spin_rate"] == 5.0)
    assert np.max(np.abs(r["k_norm_error"])) < 1e-10


def test_constant_current_spin_rate_change_per_orbit_in_the_averaged_model():
    """Spin plane in the orbit plane, constant current: one orbit of the averaged model
    changes Omega by -2 pi eps cos i/(1 - e^2)^(3/2) (spec) up to the second-order effect
    of the spin-plane precession by the same current: the relative error is below 1e-3 at
    eps = 0.01 and roughly doubles at eps = 0.02 (it is first order in eps)."""
    inc, e = 50 * DEG, 0.75
    p = dict(inclination=inc, eccentricity=e, theta0=0.0, beta0=inc, spin_rate0=30.0)
    per_amp = spinning.eps_per_ampere(100.0, 20.0, 10.0)
    errors = []
    for eps in (0.01, 0.02, -0.01):
        r = run_cs(AVERAGED, p, [0, 2 * np.pi], ["spin_rate"], inputs=dict(current=eps / per_amp))
        dOmega = r["spin_rate"][1] - r["spin_rate"][0]
        formula = spinning.spin_rate_change_per_orbit(eps, inc, e)
        errors.append(abs(dOmega / formula - 1))
        assert np.sign(dOmega) == -np.sign(eps)
    print(f"relative error vs formula: {errors}")
    assert errors[0] < 1e-3
    assert 1.5 < errors[1] / errors[0] < 2.5


def test_tau_output_is_the_full_models_time_at_the_same_true_anomaly():
    """The averaged FMU's time is nu, the full FMU's is tau: the averaged output tau at
    nu equals the full model's tau at which its state nu reaches that value (to 1e-8)."""
    times = np.linspace(0, 4 * np.pi, 23)
    full = run_cs(FULL, dict(spin_rate0=5.0), times, ["nu"])
    avg = run_cs(AVERAGED, {}, np.r_[0.0, full["nu"][1:]], ["tau", "true_anomaly"])
    assert np.max(np.abs(avg["tau"] - times)) < 1e-8
    assert np.all((avg["true_anomaly"] >= 0) & (avg["true_anomaly"] < 2 * np.pi))


@pytest.mark.parametrize("bad, words", [
    (dict(spin_rate0=0.0), ["spin_rate0"]),
    (dict(eccentricity=1.2), ["eccentricity"]),
    (dict(mass_B=0.0, mass_tether=0.0), ["inertia"]),
])
def test_invalid_parameters_are_rejected_with_a_message(bad, words):
    """A tether that does not spin (the averaged equations divide by Omega), e >= 1 and
    I_c = 0 are refused with a message naming the variable."""
    with extracted(AVERAGED).instantiate() as inst:
        with pytest.raises(FMIError) as info:
            inst.initialize(bad)
    for word in words:
        assert word in str(info.value)


def test_a_state_without_spin_is_reported_not_turned_into_nan():
    """The averaged equations divide by Omega: a state with spin_rate = 0 set from outside
    makes fmi2GetDerivatives fail with a message naming spin_rate (never a NaN)."""
    with extracted(AVERAGED).instantiate() as inst:
        inst.initialize({})
        k = inst.states()[:3]
        inst.set_states(np.r_[k, 0.0])
        with pytest.raises(FMIError) as info:
            inst.derivatives()
    assert "spin_rate" in str(info.value)
