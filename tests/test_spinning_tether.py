"""SpinningTether (issue 3): the full attitude model of the spinning electrodynamic tether
(spec: spinning_tether.md; slides: spinning-edt-spin-plane-dynamics)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from spintether_fmu import spinning
from spintether_fmu.fmi import FMIError
from spinning_helpers import (DEG, EXAMPLE_MASSES, extracted,
                              field_direction, full_regular_rhs, kepler_true_anomaly,
                              orbit_normal, run_cs, spin_normal, tether_direction, zenith)

MODEL = "SpinningTether"
ANGLES = ["theta", "beta", "phi", "spin_rate"]
KB = ["kB_x", "kB_y", "kB_z"]


def _kB(r):
    return np.c_[r["kB_x"], r["kB_y"], r["kB_z"]]


# -- parameters ------------------------------------------------------------------------------

@pytest.mark.parametrize("length", [100.0, 1000.0, 20000.0])
def test_eps_per_ampere_is_the_spec_example_for_any_length(length):
    """Spec, "Electrodynamic torque": m_S = 100, m_B = 20, m_t = 10 kg, I0 = 1 A give
    eps = 0.3333 for any L; the FMU's calculated parameters equal the Python constructors
    and I_c equals the reduced-mass form L^2 ((m_S + m_t/2)(m_B + m_t/2)/m - m_t/6)."""
    names = ["eps_per_ampere", "inertia_c", "mean_motion", "torque_scale"]
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(dict(EXAMPLE_MASSES, length=length, semi_major_axis=7.0e6))
        eps, ic, n, scale = inst.get(names)
    assert round(eps, 4) == 0.3333
    assert eps == pytest.approx(spinning.eps_per_ampere(100.0, 20.0, 10.0), rel=1e-14)
    m = 130.0
    assert ic == pytest.approx(length ** 2 * (105.0 * 25.0 / m - 10.0 / 6.0), rel=1e-13)
    assert n == pytest.approx(np.sqrt(3.986004418e14 / 7.0e6 ** 3), rel=1e-14)
    assert scale == pytest.approx(n * n * ic, rel=1e-14)


def test_equal_end_masses_feel_no_electrodynamic_torque_with_uniform_current():
    """C_I = I0 L^2 (m_S - m_B)/(2m) = 0 for m_S = m_B: the current is allowed and the torque
    is zero; a bare-tether profile (current_gradient = 2) gives C_I = I0 L^2/6 instead."""
    out = ["eps_per_ampere", "torque_ed_x", "torque_ed_y", "torque_ed_z"]
    equal = dict(mass_S=50.0, mass_B=50.0, mass_tether=10.0, beta0=1.0, phi0=0.7)
    r = run_cs(MODEL, equal, [0.0, 0.5], out, inputs=dict(current=5.0))
    assert np.all(np.array([r[n] for n in out]) == 0.0)
    r = run_cs(MODEL, dict(equal, current_gradient=2.0), [0.0, 0.5], out,
               inputs=dict(current=5.0))
    ic = spinning.inertia_c(50.0, 50.0, 10.0, 1.0)
    assert r["eps_per_ampere"][0] == pytest.approx(
        (1.0 / 6.0) * 8.0e15 / (ic * 3.986004418e14), rel=1e-13)
    assert np.max(np.abs(np.c_[r["torque_ed_x"], r["torque_ed_z"]])) > 0.1


@pytest.mark.parametrize("bad, words", [
    (dict(eccentricity=1.0), ["eccentricity", "1"]),
    (dict(length=0.0), ["length"]),
    (dict(mass_tether=-1.0), ["mass_tether"]),
    (dict(current_gradient=3.0), ["current_gradient"]),
    (dict(mass_S=0.0, mass_tether=0.0), ["mass_S", "inertia"]),
])
def test_invalid_parameters_are_rejected_with_a_message(bad, words):
    """e >= 1, L <= 0, negative masses, a current profile that changes sign along the
    tether, and all the mass at one end (I_c = 0) are refused, naming the variable."""
    with extracted(MODEL).instantiate() as inst:
        with pytest.raises(FMIError) as info:
            inst.initialize(bad)
    text = str(info.value)
    print(text)
    for word in words:
        assert word in text


# -- orbit -------------------------------------------------------------------------------------

def test_true_anomaly_follows_keplers_equation_also_from_a_later_start():
    """The integrated nu equals Kepler's equation (tau = E - e sin E) to 1e-8 over 3 orbits
    at e = 0.75, also when the FMU starts at tau = 1.3 (nu then starts from Kepler)."""
    for start in (0.0, 1.3):
        times = start + np.linspace(0.0, 6 * np.pi, 31)
        r = run_cs(MODEL, dict(spin_rate0=5.0), times, ["nu", "true_anomaly"])
        nu = kepler_true_anomaly(times, 0.75)
        assert np.max(np.abs(r["nu"] - nu)) < 1e-8
        wrapped = (r["true_anomaly"] - nu + np.pi) % (2 * np.pi) - np.pi
        assert np.max(np.abs(wrapped)) < 1e-8
        assert np.all((r["true_anomaly"] >= 0.0) & (r["true_anomaly"] < 2 * np.pi))


# -- regular form vs the slides' Euler form -----------------------------------------------------

def _euler_rhs(tau, y, inc, e, eps):
    """The slides' attitude equations in (theta, beta, phi, Omega) with M = M_g + M_e."""
    th, be, ph, Om, nu = y
    i = tether_direction(th, be, ph)
    k = spin_normal(th, be)
    j = np.cross(k, i)
    u = zenith(nu, inc)
    ar = (1 + e * np.cos(nu)) / (1 - e * e)
    b = field_direction(u)
    M = 3 * ar ** 3 * (i @ u) * np.cross(i, u) + eps * ar ** 3 * ((i @ b) * i - b)
    mj = M @ j
    return [-mj / Om * np.sin(ph) / np.sin(be), -mj / Om * np.cos(ph),
            Om + mj / Om * np.sin(ph) / np.tan(be), M @ k,
            (1 + e * np.cos(nu)) ** 2 / (1 - e * e) ** 1.5]


def test_regular_form_agrees_with_the_slides_euler_angle_form():
    """Away from sin(beta) = 0 and Omega = 0 the FMU (regular form in iB, h) and the slides'
    Euler-angle equations (independent numpy code) give the same theta, beta, phi, Omega
    over one orbit with gravity gradient and current (i = 50 deg, e = 0.3, Omega = 10,
    eps = 0.1): agreement to 1e-7."""
    inc, e, current = 50 * DEG, 0.3, 0.3
    p = dict(inclination=inc, eccentricity=e, theta0=30 * DEG, beta0=100 * DEG,
             phi0=20 * DEG, spin_rate0=10.0)
    times = np.linspace(0.0, 2 * np.pi, 41)
    r = run_cs(MODEL, p, times, ANGLES + ["eps_per_ampere"], inputs=dict(current=current),
               tolerance=1e-12)
    eps = r["eps_per_ampere"][0] * current
    ref = solve_ivp(_euler_rhs, [0, times[-1]], [30 * DEG, 100 * DEG, 20 * DEG, 10.0, 0.0],
                    args=(inc, e, eps), t_eval=times, method="DOP853", rtol=1e-12,
                    atol=1e-12)
    th, be, ph, Om, _ = ref.y
    assert np.min(np.sin(be)) > 0.5          # the Euler form stays regular on this arc
    wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(wrap(r["theta"] - th))) < 1e-7
    assert np.max(np.abs(r["beta"] - be)) < 1e-7
    assert np.max(np.abs(wrap(r["phi"] - ph))) < 1e-7
    assert np.max(np.abs(r["spin_rate"] - Om)) < 1e-7


def test_trajectory_through_beta_zero_runs_and_matches_the_vector_form():
    """A trajectory that passes exactly through beta = 0 (the Euler form's singularity):
    integrate the regular vector form backwards 0.4 from kB = k_I, start the FMU there and
    run through the pole; it runs without error, reaches beta < 1e-6 at the pole time and
    matches the reference kB to 1e-8 on both sides."""
    inc, e, Om = 50 * DEG, 0.2, 6.0
    y_pole = np.r_[tether_direction(0.0, 0.0, 0.4), Om * np.array([0.0, 0.0, 1.0]), 0.9]
    back = solve_ivp(full_regular_rhs, [0.0, -0.4], y_pole, args=(inc, e, 0.0),
                     method="DOP853", rtol=1e-13, atol=1e-13)
    y0 = back.y[:, -1]
    k0 = y0[3:6] / np.linalg.norm(y0[3:6])
    beta0 = np.arccos(k0[2])
    theta0 = np.arctan2(k0[0], -k0[1])
    e1 = np.array([np.cos(theta0), np.sin(theta0), 0.0])
    n0 = y0[:3] / np.linalg.norm(y0[:3])
    phi0 = np.arctan2(n0 @ np.cross(k0, e1), n0 @ e1)
    # the FMU starts at the tau whose Kepler anomaly is y0[6]
    E = 2 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(y0[6] / 2))
    t0 = E - e * np.sin(E)
    times = t0 + np.linspace(0.0, 0.8, 81)
    p = dict(inclination=inc, eccentricity=e, theta0=theta0, beta0=beta0, phi0=phi0,
             spin_rate0=np.linalg.norm(y0[3:6]))
    r = run_cs(MODEL, p, times, KB + ["beta", "theta", "phi"], tolerance=1e-12)
    ref = solve_ivp(full_regular_rhs, [times[0], times[-1]], y0, args=(inc, e, 0.0),
                    t_eval=times, method="DOP853", rtol=1e-13, atol=1e-13)
    kref = (ref.y[3:6] / np.linalg.norm(ref.y[3:6], axis=0)).T
    assert beta0 > 0.05
    assert np.min(r["beta"]) < 1e-6
    assert np.max(np.abs(_kB(r) - kref)) < 1e-8
    assert np.all(np.isfinite(r["theta"])) and np.all(np.isfinite(r["phi"]))


def test_spin_reversal_in_an_equatorial_orbit_keeps_kB_and_changes_the_sign_of_omega():
    """Equatorial orbit (i = 0), spin plane in the equator (beta = 0 exactly, the Euler
    singularity), constant current: the electrodynamic torque -eps (a/r)^3 k_I spins the
    tether down through Omega = 0 and up the other way. The regular form runs through both
    singularities; kB stays k_I (beta = 0), Omega changes sign continuously, and Omega and
    the tether angle phi match an independent planar integration
    (psi' = Omega, Omega' = -(K/2) sin 2(psi - nu) - eps (a/r)^3) to 1e-7."""
    e, current = 0.1, 3.0
    p = dict(inclination=0.0, eccentricity=e, theta0=0.0, beta0=0.0, phi0=0.3, spin_rate0=4.0)
    times = np.linspace(0.0, 4 * np.pi, 201)
    r = run_cs(MODEL, p, times, KB + ["beta", "phi", "spin_rate", "eps_per_ampere"],
               inputs=dict(current=current), tolerance=1e-12)
    eps = r["eps_per_ampere"][0] * current

    def planar(tau, y):
        psi, Om, nu = y
        ar = (1 + e * np.cos(nu)) / (1 - e * e)
        return [Om, -1.5 * ar ** 3 * np.sin(2 * (psi - nu)) - eps * ar ** 3,
                (1 + e * np.cos(nu)) ** 2 / (1 - e * e) ** 1.5]

    ref = solve_ivp(planar, [0, times[-1]], [0.3, 4.0, 0.0], t_eval=times, method="DOP853",
                    rtol=1e-13, atol=1e-13)
    assert ref.y[1].min() < -2.0 and ref.y[1].max() >= 4.0   # the spin did reverse
    assert np.max(np.abs(r["spin_rate"] - ref.y[1])) < 1e-7
    wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(wrap(r["phi"] - ref.y[0]))) < 1e-7
    assert np.all(r["kB_z"] == 1.0) and np.all(r["beta"] == 0.0)


def test_a_tether_at_rest_runs_and_its_spin_plane_output_stays_defined():
    """spin_rate0 = 0 (no spin plane yet, h = 0): the model runs through one orbit at
    e = 0.75 (the perigee's gravity gradient sets the tether rotating); at the start the
    outputs use kB from the attitude parameters and spin_rate = 0, and kB stays a unit
    vector."""
    times = np.linspace(0.0, 2 * np.pi, 9)
    r = run_cs(MODEL, dict(spin_rate0=0.0), times, KB + ["spin_rate", "beta", "jacobi"])
    assert r["spin_rate"][0] == 0.0
    assert np.allclose(_kB(r)[0], spin_normal(0.0, 51 * DEG), atol=1e-15)
    assert np.allclose(np.linalg.norm(_kB(r), axis=1), 1.0, atol=1e-14)
    assert np.max(np.abs(r["spin_rate"])) > 1.0
    assert all(np.all(np.isfinite(v)) for v in r.values())


# -- first integrals and the electrodynamic spin-up ---------------------------------------------

def test_jacobi_integral_is_conserved_over_100_orbits_for_a_circular_orbit():
    """Spec: for e = 0 and no current J = |h|^2/2 - k_O . h - (3/2)(iB . i_O)^2 is
    conserved. Over 100 orbits (Omega0 = 5, generic attitude, cs_tolerance 1e-10) the drift
    of the FMU's jacobi stays below 1e-7 (J0 = 8.57; measured 2e-8), and |iB| - 1 below
    1e-7."""
    p = dict(eccentricity=0.0, theta0=40 * DEG, beta0=70 * DEG, phi0=1.0, spin_rate0=5.0)
    times = np.linspace(0.0, 200 * np.pi, 101)
    r = run_cs(MODEL, p, times, ["jacobi", "iB_norm_error", "h_axial"], tolerance=1e-10)
    drift = np.max(np.abs(r["jacobi"] - r["jacobi"][0]))
    print(f"Jacobi J0 = {r['jacobi'][0]:.6f}, max drift over 100 orbits {drift:.2e}")
    assert drift < 1e-7
    assert np.max(np.abs(r["iB_norm_error"])) < 1e-7
    assert np.max(np.abs(r["h_axial"])) < 1e-6


def _spin_averaged_rate(p, current, tau, Omega):
    """Omega averaged over one spin period from tau: removes the gravity-gradient
    oscillation of Omega at twice the spin frequency, amplitude ~ K/(4 Omega)."""
    ts = np.r_[0.0, tau + np.linspace(0.0, 2 * np.pi / abs(Omega), 33)]
    r = run_cs(MODEL, p, ts, ["spin_rate"], inputs=dict(current=current), tolerance=1e-11)
    return np.mean(r["spin_rate"][1:-1])


@pytest.mark.parametrize("e, Omega, rel", [(0.0, 50.0, 0.01), (0.3, 50.0, 0.01),
                                           (0.75, 100.0, 0.005)])
def test_constant_current_changes_the_spin_rate_by_the_spec_formula(e, Omega, rel):
    """Spec: with the spin plane in the orbit plane (theta = 0, beta = i) and a constant
    current, Delta Omega per orbit = -2 pi eps cos i/(1 - e^2)^(3/2) to first order in eps.
    Measured apogee to apogee on the spin-averaged Omega, minus the run without current,
    at eps = 0.01: within 1 % at Omega = 50 (e = 0, 0.3; measured 0.1-0.4 %) and 0.5 % at
    e = 0.75 for Omega = 100 (measured 0.02 %; at Omega = 50 the perigee passage is not
    adiabatic and the error is 3-5 %). A positive eps spins the tether down (cos i > 0),
    the opposite current spins it up."""
    inc = 50 * DEG
    p = dict(inclination=inc, eccentricity=e, theta0=0.0, beta0=inc, spin_rate0=Omega)
    eps = 0.01
    current = eps / spinning.eps_per_ampere(100.0, 20.0, 10.0)
    formula = spinning.spin_rate_change_per_orbit(eps, inc, e)

    def change(cur):
        return (_spin_averaged_rate(p, cur, 3 * np.pi, Omega)
                - _spin_averaged_rate(p, cur, np.pi, Omega))

    base = change(0.0)
    for sign in (1.0, -1.0):
        dOmega = change(sign * current) - base
        print(f"e = {e}, Omega = {Omega}: Delta Omega {dOmega:+.6f}, "
              f"formula {sign * formula:+.6f}, ratio {dOmega / (sign * formula):.5f}")
        assert dOmega == pytest.approx(sign * formula, rel=rel)
        assert np.sign(dOmega) == -sign


def test_tilted_dipole_rotating_with_the_earth_gives_the_field_of_its_axis():
    """Tilted dipole option: at tau the dipole axis is u_m = (sin d cos a, sin d sin a,
    cos d), a = dipole_ra0 + (omega_E/omega_O) tau; the FMU's electrodynamic torque equals
    eps (a/r)^3 ((iB . b) iB - b), b = u_m - 3 (u_m . u) u, computed here."""
    tilt, ra0, e, inc = 0.19, 0.8, 0.2, 1.1
    p = dict(dipole_tilt=tilt, dipole_ra0=ra0, eccentricity=e, inclination=inc,
             semi_major_axis=8.0e6, beta0=0.9, theta0=0.2, phi0=2.0, spin_rate0=9.0)
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(p, start_time=2.5)
        inst.set(dict(current=2.0))
        eps = inst.get("eps_per_ampere") * 2.0
        ratio = inst.get("earth_rotation_ratio")
        x = inst.states()
        M = inst.get(["torque_ed_x", "torque_ed_y", "torque_ed_z"])
    assert ratio == pytest.approx(7.2921159e-5 / np.sqrt(3.986004418e14 / 8.0e6 ** 3))
    a = ra0 + ratio * 2.5
    um = [np.sin(tilt) * np.cos(a), np.sin(tilt) * np.sin(a), np.cos(tilt)]
    nu = x[6]
    assert nu == pytest.approx(kepler_true_anomaly(2.5, e)[0], abs=1e-12)
    u = zenith(nu, inc)
    b = field_direction(u, um)
    n = tether_direction(0.2, 0.9, 2.0)
    ar = (1 + e * np.cos(nu)) / (1 - e * e)
    assert np.allclose(M, eps * ar ** 3 * ((n @ b) * n - b), rtol=0, atol=1e-13)


def test_gravity_gradient_and_orbital_frame_outputs_match_the_spec_formulas():
    """Outputs at a generic point: M_g = K (iB . i_O)(iB x i_O), K = 3 ((1 + e cos nu)/(1 -
    e^2))^3, kB in the orbital frame (i_O, j_O = k_O x i_O, k_O), fast_spin_ratio =
    Omega^2/K, and the Euler angles in their canonical ranges for beta0 < 0."""
    e, inc = 0.6, 0.7
    p = dict(eccentricity=e, inclination=inc, theta0=2.9, beta0=-2.0, phi0=5.5, spin_rate0=-7.0)
    names = ["torque_gg_x", "torque_gg_y", "torque_gg_z", "kB_O_x", "kB_O_y", "kB_O_z",
             "fast_spin_ratio", "theta", "beta", "phi", "spin_rate"] + KB
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(p, start_time=0.4)
        x = inst.states()
        out = dict(zip(names, inst.get(names)))
    nu = x[6]
    u, kO = zenith(nu, inc), orbit_normal(inc)
    K = 3 * ((1 + e * np.cos(nu)) / (1 - e * e)) ** 3
    n = tether_direction(2.9, -2.0, 5.5)
    assert np.allclose([out["torque_gg_x"], out["torque_gg_y"], out["torque_gg_z"]],
                       K * (n @ u) * np.cross(n, u), atol=1e-13)
    k = spin_normal(2.9, -2.0)
    assert np.allclose([out[n_] for n_ in KB], k, atol=1e-14)
    assert np.allclose([out["kB_O_x"], out["kB_O_y"], out["kB_O_z"]],
                       [k @ u, k @ np.cross(kO, u), k @ kO], atol=1e-14)
    assert out["spin_rate"] == pytest.approx(-7.0, abs=1e-14)
    assert out["fast_spin_ratio"] == pytest.approx(49.0 / K)
    # (theta, beta, phi) ~ (theta + pi, -beta, phi + pi): canonical beta in [0, pi]
    assert out["beta"] == pytest.approx(2.0)
    assert out["theta"] == pytest.approx(2.9 - np.pi)
    assert out["phi"] == pytest.approx(5.5 + np.pi - 2 * np.pi)


def test_unit_norm_drift_stays_small_in_a_fast_spin_run():
    """The benchmark setting (Omega = 50, e = 0.75, 20 orbits, cs_tolerance 1e-8, i.e. 1000
    spins): the constraint-restoring terms keep |iB| - 1 below 1e-6 and h . iB below 1e-7
    (measured 1.6e-7 and 2.5e-9; without them |iB| - 1 grew linearly to 4e-5), and the
    spin-plane normal output is a unit vector."""
    times = np.linspace(0.0, 40 * np.pi, 21)
    r = run_cs(MODEL, {}, times, ["iB_norm_error", "h_axial"] + KB, tolerance=1e-8)
    print(f"|iB| - 1: {np.max(np.abs(r['iB_norm_error'])):.2e}, "
          f"h.iB: {np.max(np.abs(r['h_axial'])):.2e}")
    assert np.max(np.abs(r["iB_norm_error"])) < 1e-6
    assert np.max(np.abs(r["h_axial"])) < 1e-7
    assert np.allclose(np.linalg.norm(_kB(r), axis=1), 1.0, atol=1e-14)
