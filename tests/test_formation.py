"""TetheredFormation (spec formation.md, thesis tethered-formation-likins-pringle): the
rigid-body theory of spintether_fmu.formation and the five-body FMU.

Published numbers are quoted with their thesis lines (Lnnnn). Long runs use the FMU's own
Co-Simulation integrator in communication steps of 1/120 orbit; the 60-orbit run is marked
slow, and its assertions also run on a 6-orbit run in the default suite.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu import formation as fm
from spintether_fmu.cosim.published import (FORMATION_HALF_CONE_ANGLE_DEG,
                                            FORMATION_INERTIA_RATIO, FORMATION_INERTIAS_KG_KM2)

REF = fm.THESIS_CASES["reference"]
WC = fm.orbit_rate(8.0e6)
ORBIT = 2.0 * math.pi / WC                           # s
#: Phi in degrees as printed by the thesis (cosim.published: eq. 4.41, L3215-3223; L3295;
#: L3355; L3417)
PUBLISHED_PHI_DEG = {case: p.value for case, p in FORMATION_HALF_CONE_ANGLE_DEG.items()}
#: I_t, I_a of the reference formation (kg m^2; thesis eqs. 4.36-4.37, L3175-3186)
PUBLISHED_INERTIAS = tuple(v * 1e6 for v in FORMATION_INERTIAS_KG_KM2.values)
GEOMETRY = ("mass_sat", "mass_end", "length_L", "side_D")
TENSIONS = [f"tension_{fm.BODIES[i]}_{fm.BODIES[j]}" for i, j in fm.TETHERS]
LP_OUTPUTS = ["lp_axis_error", "axis_1", "axis_2", "axis_3", "energy", "angular_momentum_1",
              "angular_momentum_2", "angular_momentum_3", "triangle_normal_error",
              "axis_normal_angle", "n_slack", *TENSIONS]


def geometry(case: dict) -> tuple[float, float, float, float]:
    return tuple(case[k] for k in GEOMETRY)


def case_phi(case: dict) -> float:
    return fm.half_cone_angle(fm.inertia_ratio(*geometry(case)), case["spin_ratio"])


# ---- rigid-body theory --------------------------------------------------------------------

def test_inertias_reproduce_thesis():
    """I_t = 330,000 and I_a = 20,000 kg km^2 for the reference formation (L3175-3186)."""
    i_t, i_a = fm.inertias(*geometry(REF))
    assert i_t == pytest.approx(PUBLISHED_INERTIAS[0], rel=1e-12)
    assert i_a == pytest.approx(PUBLISHED_INERTIAS[1], rel=1e-12)


def test_inertia_ratio_reproduces_thesis():
    """k_t = -0.9394 (L3201-3211), to the printed 4 decimals."""
    assert round(fm.inertia_ratio(*geometry(REF)), 4) == FORMATION_INERTIA_RATIO.value


@pytest.mark.parametrize("case", PUBLISHED_PHI_DEG)
def test_half_cone_angles_reproduce_thesis(case):
    """The four published half-cone angles, to the printed 4 decimals (1e-4 deg)."""
    phi = case_phi(fm.THESIS_CASES[case])
    assert math.degrees(phi) == pytest.approx(PUBLISHED_PHI_DEG[case], abs=5e-5)


def test_reference_axis_is_1_8486_deg_from_nadir():
    """90 deg - Phi = 1.8486 deg for the reference case (L3223)."""
    assert 90.0 - math.degrees(case_phi(REF)) == pytest.approx(1.8486, abs=5e-5)


@pytest.mark.parametrize("k_t", [-0.9394, -0.5, 0.3, 0.9])
def test_half_cone_angle_spin_sign_symmetry(k_t):
    """Phi(nu) + Phi(-nu) = 180 deg, and Phi = 90 deg only for nu = 0 (L2578-2618)."""
    limit = 4 * abs(k_t) / abs(1 + k_t)
    for nu in np.linspace(-0.99 * limit, 0.99 * limit, 21):
        total = fm.half_cone_angle(k_t, nu) + fm.half_cone_angle(k_t, -nu)
        assert total == pytest.approx(math.pi, abs=1e-13)
        at_nadir = abs(fm.half_cone_angle(k_t, nu) - math.pi / 2) < 1e-12
        assert at_nadir == (abs(nu) < 1e-12)


def test_no_equilibrium_beyond_cos_phi_one():
    """|(1 + k_t) nu / (4 k_t)| > 1 has no Likins-Pringle equilibrium: a clear error."""
    with pytest.raises(ValueError, match="spin_ratio"):
        fm.half_cone_angle(-0.9394, 70.0)


def _rigid_linearization(k_t: float, spin_ratio: float) -> np.ndarray:
    """Eigenvalues (over omega_c) of an axisymmetric rigid body's attitude about the LP
    equilibrium, derived independently of the thesis's polynomial: state (axis s, angular
    momentum H) in the orbit frame, s' = (w - Omega) x s, H' = tau - Omega x H,
    tau = 3 omega_c^2 (I_a - I_t)(s.c3)(c3 x s); complex-step Jacobian."""
    i_t, i_a = 1.0, 1.0 + k_t
    phi = fm.half_cone_angle(k_t, spin_ratio)
    om = np.array([0.0, -1.0, 0.0])                  # omega_c = 1
    c3 = np.array([0.0, 0.0, 1.0])
    s = fm.lp_axis(phi)
    w = spin_ratio * s + om
    x0 = np.concatenate([s, i_t * w + (i_a - i_t) * (w @ s) * s])

    def cross(a, b):
        return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                         a[0] * b[1] - a[1] * b[0]])

    def f(x):
        s, h = x[:3], x[3:]
        w = (h - (i_a - i_t) * (h @ s) / i_a * s) / i_t
        tau = 3.0 * (i_a - i_t) * (s @ c3) * cross(c3, s)
        return np.concatenate([cross(w - om, s), tau - cross(om, h)])

    assert np.abs(f(x0.astype(complex))).max() < 1e-12          # it is an equilibrium
    jac = np.array([np.imag(f(x0 + 1e-30j * np.eye(6)[j])) / 1e-30 for j in range(6)]).T
    return np.linalg.eigvals(jac)


@pytest.mark.parametrize("case", PUBLISHED_PHI_DEG)
def test_stability_polynomial_matches_direct_linearization(case):
    """The modal frequencies from b1, b2 equal the imaginary parts of the eigenvalues of a
    direct linearization of the rigid-body equations (to 1e-9)."""
    c = fm.THESIS_CASES[case]
    k_t = fm.inertia_ratio(*geometry(c))
    eig = _rigid_linearization(k_t, c["spin_ratio"])
    assert np.abs(eig.real).max() < 1e-9
    measured = np.sort(np.abs(eig.imag))[-4:][::2]          # the two +-pairs
    assert fm.is_linearly_stable(k_t, case_phi(c))
    assert measured == pytest.approx(fm.modal_frequencies(k_t, case_phi(c)), rel=1e-9)


def test_unstable_equilibrium_is_reported_unstable():
    """A short, slowly spinning formation (k_t = 0.905, Phi = 74.7 deg) violates b1 > 0;
    the direct linearization has an eigenvalue with positive real part."""
    k_t = fm.inertia_ratio(200.0, 10.0, 10e3, 10e3)
    phi = fm.half_cone_angle(k_t, 0.5)
    assert not fm.is_linearly_stable(k_t, phi)
    assert _rigid_linearization(k_t, 0.5).real.max() > 0.1
    with pytest.raises(ValueError):
        fm.modal_frequencies(k_t, phi)


@pytest.mark.long
def test_minimum_spin_from_statics_is_stricter_than_thesis_estimate():
    """Thesis section 4.2 (L3124-3132): nu_min ~ sqrt(2) omega_c for m_e/m_s = 0.5. The
    full five-body statics need more: 1.5548 omega_c (a triangle side unloads); and spin
    faster than 3.3477 omega_c tilts the axis so far that an end tether unloads."""
    assert fm.approximate_minimum_spin_ratio(200.0, 100.0) == pytest.approx(math.sqrt(2))
    lo, hi = fm.taut_spin_range(*geometry(REF))
    assert lo == pytest.approx(-1.5548, abs=1e-4)
    assert hi == pytest.approx(-3.3477, abs=1e-4)
    assert abs(lo) > fm.approximate_minimum_spin_ratio(200.0, 100.0)
    assert fm.minimum_tension(*geometry(REF), 1.0001 * lo) > 0.0
    assert fm.minimum_tension(*geometry(REF), 0.9999 * lo) < 0.0
    # the spin sign does not matter (Phi -> 180 deg - Phi mirrors the formation)
    assert fm.minimum_tension(*geometry(REF), -1.0001 * lo) > 0.0
    assert fm.minimum_tension(*geometry(REF), -0.9999 * lo) < 0.0


def test_static_tensions_balance_every_body():
    """The static tensions, with the gravity gradient, centrifugal and Coriolis forces,
    give each of the five bodies exactly its centripetal acceleration (15 equations, 9
    unknowns: the bipyramid is statically determinate and the LP equilibrium consistent)."""
    phi, nu = case_phi(REF), REF["spin_ratio"] * WC
    theta = 0.7
    T = fm.lp_static_tensions(*geometry(REF), REF["spin_ratio"], theta)
    s2 = fm.lp_axis(phi)
    c1 = np.array([1.0, 0.0, 0.0])
    b3 = np.cross(c1, s2)
    e1 = math.cos(theta) * c1 + math.sin(theta) * np.cross(s2, c1)
    e3 = math.cos(theta) * b3 + math.sin(theta) * np.cross(s2, b3)
    b = fm.body_positions(REF["length_L"], REF["side_D"])
    rho = b[:, :1] * e1 + b[:, 1:2] * s2 + b[:, 2:] * e3
    m = np.array([100.0, 100.0, 200.0, 200.0, 200.0])
    force = np.zeros((5, 3))
    for k, (i, j) in enumerate(fm.TETHERS):
        e = (rho[j] - rho[i]) / np.linalg.norm(rho[j] - rho[i])
        force[i] += T[k] * e
        force[j] -= T[k] * e
    vel = nu * np.cross(s2, rho)
    om = np.array([0.0, -WC, 0.0])
    hill = (-2.0 * np.cross(om, vel) - np.cross(om, np.cross(om, rho))
            + WC**2 * (3.0 * rho[:, 2:] * np.array([0.0, 0.0, 1.0]) - rho))
    accel = hill + force / m[:, None]
    assert accel == pytest.approx(nu * np.cross(s2, vel), abs=1e-12)


def test_tether_modes_are_stiff():
    """The nine elastic modes span 6.3-62.6 rad/s for E = 1e5 N/m (spec: ~20-60 rad/s),
    five orders of magnitude above omega_c = 8.8e-4 rad/s."""
    w = fm.tether_mode_frequencies(*geometry(REF), 1e5)
    assert w.size == 9 and w.min() > 6.0 and w.max() == pytest.approx(62.6, abs=0.1)
    assert w.min() / WC > 7e3


# ---- the FMU: declaration, initialization, errors -------------------------------------

def _slave(parameters: dict):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from spintether_fmu import fmu_path

    path = str(fmu_path("TetheredFormation"))
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                  modelIdentifier="TetheredFormation", instanceName="t")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if parameters:
        s.setReal([vr[k] for k in parameters], list(parameters.values()))
    return s, vr


@pytest.mark.parametrize("case", PUBLISHED_PHI_DEG)
def test_fmu_calculated_parameters_reproduce_thesis(case):
    """The FMU's I_t, I_a, k_t and Phi reproduce the published numbers; its b1, b2 and
    modal frequencies equal the Python helpers'."""
    c = fm.THESIS_CASES[case]
    s, vr = _slave(c)
    try:
        s.exitInitializationMode()
        names = ["inertia_transverse", "inertia_axial", "k_t", "half_cone_angle",
                 "stability_b1", "stability_b2", "axis_mode_freq_low", "axis_mode_freq_high"]
        got = dict(zip(names, s.getReal([vr[n] for n in names])))
    finally:
        s.freeInstance()
    i_t, i_a = fm.inertias(*geometry(c))
    assert got["inertia_transverse"] == pytest.approx(i_t, rel=1e-14)
    assert got["inertia_axial"] == pytest.approx(i_a, rel=1e-14)
    if case == "reference":
        assert (got["inertia_transverse"], got["inertia_axial"]) == PUBLISHED_INERTIAS
        assert round(got["k_t"], 4) == FORMATION_INERTIA_RATIO.value
    assert math.degrees(got["half_cone_angle"]) == pytest.approx(PUBLISHED_PHI_DEG[case],
                                                                 abs=5e-5)
    k_t, phi = got["k_t"], got["half_cone_angle"]
    assert (got["stability_b1"], got["stability_b2"]) == pytest.approx(
        fm.stability_coefficients(k_t, phi), rel=1e-14)
    assert (got["axis_mode_freq_low"], got["axis_mode_freq_high"]) == pytest.approx(
        fm.modal_frequencies(k_t, phi), rel=1e-13)


def test_fmu_spin_sign_symmetry():
    """The FMU's Phi for spin_ratio = +2 is 180 deg minus that for -2 (L2578-2618)."""
    values = []
    for nu in (-2.0, 2.0):
        s, vr = _slave({"spin_ratio": nu})
        try:
            s.exitInitializationMode()
            values.append(s.getReal([vr["half_cone_angle"]])[0])
        finally:
            s.freeInstance()
    assert values[0] + values[1] == pytest.approx(math.pi, abs=1e-14)


@pytest.mark.parametrize("parameters, name", [
    ({"spin_ratio": 70.0}, "spin_ratio"),         # |cos Phi| > 1: no equilibrium
    ({"length_L": 2e6}, "length_L"),              # not small against the orbit
    ({"mass_end": 3.125}, "k_t"),                 # m_e L^2 = m_s D^2: I_a = I_t
    ({"mass_sat": -1.0}, "mass_sat"),             # declared range
])
def test_fmu_rejects_inconsistent_parameters(parameters, name, capsys):
    """Parameters without an equilibrium, or a formation not small against its orbit, make
    initialization fail with a logged message naming the variable."""
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException):
        s, _ = _slave(parameters)
        try:
            s.exitInitializationMode()
        finally:
            s.freeInstance()
    assert name in capsys.readouterr().out
    # the simulate helper reports the same reason in its exception
    from spintether_fmu.fmi import FMIError

    with pytest.raises(FMIError, match=name):
        fm.simulate(parameters, 1.0, 1.0, ["energy"])


def test_initial_state_is_rigid_rotation_at_equilibrium():
    """t = 0: the axis is on the LP axis (to the 1e-6 rad the centre of mass's cross-track
    offset tilts its orbit frame), 1.8486 deg from nadir; the unstretched start has no
    tension; the pre-tensioned start carries the five-body static tensions (the C statics,
    with exact gravity, agree with the Python gravity-gradient statics to 1%)."""
    out = ["lp_axis_error", "off_nadir_angle", "axis_normal_angle", "n_slack", *TENSIONS]
    r0 = fm.simulate({}, 1.0, 1.0, out)
    r1 = fm.simulate({"pretension_fraction": 1.0}, 1.0, 1.0, out)
    assert r0["lp_axis_error"][0] < 1e-6 and r1["lp_axis_error"][0] < 1e-6
    assert math.degrees(r0["off_nadir_angle"][0]) == pytest.approx(1.8486, abs=1e-4)
    assert r0["axis_normal_angle"][0] < 1e-12
    assert max(r0[t][0] for t in TENSIONS) < 1e-6          # N: only rounding stretch
    static = fm.lp_static_tensions(*geometry(REF), REF["spin_ratio"], 0.0)
    fmu = np.array([r1[t][0] for t in TENSIONS])
    assert fmu == pytest.approx(static, rel=0.01)
    assert r1["n_slack"][0] == 0


def test_tension_is_continuous_at_the_slack_taut_switch():
    """Why the FMU has no event indicators (README, Model Exchange): with the default
    undamped tethers the tension is continuous where a tether goes slack or taut. The
    unstretched start (every tether at its rest length) scaled about the centre of mass by
    1 + e stretches every tether by e l0 (e > 0: T = E e l0 on each, from the FMU's
    tension outputs, to 1e-6 and the 1e-5 N of the start's rounding) or slackens it
    (e < 0: T = 0), so T(e) -> 0 from both sides as e -> 0: a kink, nothing discrete. The
    FMU declares numberOfEventIndicators = 0."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    from spintether_fmu import fmu_path

    path = str(fmu_path("TetheredFormation"))
    md = read_model_description(path)
    assert md.numberOfEventIndicators == 0
    vr = {v.name: v.valueReference for v in md.modelVariables}
    positions = [f"r_{b}_{k}" for b in fm.BODIES for k in (1, 2, 3)]
    m = FMU2Model(guid=md.guid, unzipDirectory=extract(path),
                  modelIdentifier="TetheredFormation", instanceName="kink")
    m.instantiate()
    try:
        m.setupExperiment(startTime=0.0)
        m.enterInitializationMode()
        m.exitInitializationMode()
        m.newDiscreteStates()
        m.enterContinuousTimeMode()
        x = np.array(m.getReal([vr[n] for n in positions])).reshape(5, 3)
        masses = np.array([REF["mass_end"]] * 2 + [REF["mass_sat"]] * 3)
        centre = masses @ x / masses.sum()
        stiffness = m.getReal([vr["stiffness"]])[0]
        n = md.numberOfContinuousStates
        import ctypes

        buffer = (ctypes.c_double * n)()
        m.getContinuousStates(buffer, n)
        base = np.array(buffer)
        rest = {k: (REF["side_D"] if k < 3 else
                    math.sqrt(REF["length_L"] ** 2 / 4 + REF["side_D"] ** 2 / 3))
                for k in range(9)}
        for e in (1e-8, 1e-6, -1e-8, -1e-6):
            moved = base.copy()
            moved[:15] = (centre + (1 + e) * (x - centre)).ravel()
            m.setContinuousStates((ctypes.c_double * n)(*moved), n)
            tension = np.array(m.getReal([vr[t] for t in TENSIONS]))
            expected = np.array([stiffness * max(e, 0.0) * rest[k] for k in range(9)])
            np.testing.assert_allclose(tension, expected, rtol=1e-6, atol=1e-5)  # N
    finally:
        m.freeInstance()


def test_damping_dissipates_and_never_pushes():
    """With the taut-only dashpot (c = 200 N s/m, the unstretched start's axial ringing)
    energy only decreases, and no tension is negative although E dl + c dl/dt would be."""
    r = fm.simulate({"damping": 200.0}, 20.0, 0.01, ["energy", "n_slack", *TENSIONS],
                    tolerance=1e-9)
    de = np.diff(r["energy"])
    assert np.all(de < 1e-6)               # J per 0.01 s; rounding only
    assert r["energy"][-1] < r["energy"][0] - 1e-5
    assert min(r[t].min() for t in TENSIONS) >= 0.0


@pytest.mark.long
def test_energy_conserved_through_slack_events():
    """The thesis's unstretched start rings the undamped tethers slack and taut (some
    tether slack at most samples); over 1000 s at cs_tolerance 1e-10 energy and angular
    momentum are still conserved to 2e-5 J and 0.05 kg m^2/s (6e-10 and 1.4e-9 of the
    spin's)."""
    r = fm.simulate({}, 1000.0, 10.0, ["energy", "n_slack", "angular_momentum_1",
                                       "angular_momentum_2", "angular_momentum_3"],
                    tolerance=1e-10)
    assert np.mean(r["n_slack"] > 0) > 0.5
    assert np.ptp(r["energy"]) < 2e-5
    for k in (1, 2, 3):
        assert np.ptp(r[f"angular_momentum_{k}"]) < 0.05


# ---- long runs --------------------------------------------------------------------------

def _lp_checks(r: dict, orbits: float):
    """Assertions on a run started at the LP equilibrium (reference, pre-tensioned,
    damping 0), shared by the 6-orbit and 60-orbit runs."""
    assert r["time"][-1] >= orbits * ORBIT - 1.0
    # stays at the LP axis: a bounded 3.5e-6 rad wobble (no growth over 60 orbits)
    assert r["lp_axis_error"].max() < 1e-5
    assert r["triangle_normal_error"].max() < 1e-5
    # conservation, against the spin's kinetic energy and angular momentum
    i_a = fm.inertias(*geometry(REF))[1]
    nu = REF["spin_ratio"] * WC
    e_spin, h_spin = 0.5 * i_a * nu**2, i_a * abs(nu)
    assert np.ptp(r["energy"]) < 1e-8 * e_spin
    for k in (1, 2, 3):
        assert np.ptp(r[f"angular_momentum_{k}"]) < 1e-8 * h_spin
    # above the minimum spin: every tether taut, tensions positive
    assert r["n_slack"].max() == 0
    assert min(r[t].min() for t in TENSIONS) > 0.5


@pytest.fixture(scope="module")
def lp_run_6():
    return fm.simulate({"pretension_fraction": 1.0}, 6 * ORBIT, ORBIT / 120, LP_OUTPUTS,
                       tolerance=1e-8)


@pytest.mark.long
def test_stays_at_lp_axis_and_conserves_6_orbits(lp_run_6):
    """6 orbits from the LP equilibrium: within 1e-5 rad of the LP axis; energy and
    angular momentum conserved to 1e-8 of the spin's; no tether slack (the fast version
    of the 60-orbit test)."""
    _lp_checks(lp_run_6, 6)


@pytest.mark.long
def test_lp_run_is_converged(lp_run_6):
    """The same 2 orbits at a 10x tighter tolerance: the spin axis agrees to 1e-8 rad and
    the tensions to 1e-3 N, so the 1e-8 runs are converged for these claims."""
    tight = fm.simulate({"pretension_fraction": 1.0}, 2 * ORBIT, ORBIT / 120,
                        ["axis_1", "axis_2", "axis_3", *TENSIONS], tolerance=1e-9)
    n = tight["time"].size
    for k in (1, 2, 3):
        assert np.abs(tight[f"axis_{k}"] - lp_run_6[f"axis_{k}"][:n]).max() < 1e-8
    for t in TENSIONS:
        assert np.abs(tight[t] - lp_run_6[t][:n]).max() < 1e-3


@pytest.mark.slow
def test_stays_at_lp_axis_and_conserves_60_orbits():
    """60 orbits (the thesis's reference-case horizon, L3242-3244) from the LP
    equilibrium: the same claims as the 6-orbit test (about 1.5 min)."""
    r = fm.simulate({"pretension_fraction": 1.0}, 60 * ORBIT, ORBIT / 120, LP_OUTPUTS,
                    tolerance=1e-8)
    _lp_checks(r, 60)


def _frequencies(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Two frequencies of y(t) = c0 + sum_k a_k cos(w_k t) + b_k sin(w_k t): coarse grid
    over (w1 < w2) in [0.5, 3], then least squares (linear amplitudes projected out)."""
    from scipy.optimize import least_squares

    def residual(w):
        X = np.stack([np.ones_like(t), np.cos(w[0] * t), np.sin(w[0] * t),
                      np.cos(w[1] * t), np.sin(w[1] * t)], axis=1)
        c, *_ = np.linalg.lstsq(X, y, rcond=None)
        return X @ c - y

    grid = np.arange(0.5, 3.0, 0.05)
    best = min(((a, b) for a in grid for b in grid if b > a + 0.04),
               key=lambda w: np.sum(residual(w) ** 2))
    return np.sort(least_squares(residual, best, x_scale=0.01).x)


@pytest.mark.long
def test_nadir_start_oscillates_at_rigid_modal_frequencies():
    """Started on nadir (Phi0 = 90 deg, 1.85 deg off the LP axis), the axis oscillates
    about the LP axis; both axis components, fitted over 4 orbits, show the two rigid-body
    modal frequencies (1.6759 and 1.9563 omega_c) within 1%."""
    phi = case_phi(REF)
    r = fm.simulate({"pretension_fraction": 1.0, "tilt0": math.pi / 2 - phi}, 4 * ORBIT,
                    ORBIT / 60, ["axis_1", "axis_2", "axis_3", "lp_axis_error"])
    axis = np.stack([r["axis_1"], r["axis_2"], r["axis_3"]], axis=1)
    s = fm.lp_axis(phi)
    off = np.cross([1.0, 0.0, 0.0], s)                  # in the c2-c3 plane, across s
    along_track, across = axis[:, 0], axis @ off
    offset = math.pi / 2 - phi
    # oscillation about the LP axis: bounded, centred on it
    assert r["lp_axis_error"].max() < 2.2 * offset
    assert abs(across.mean()) < 0.05 * offset and abs(along_track.mean()) < 0.05 * offset
    expected = fm.modal_frequencies(fm.inertia_ratio(*geometry(REF)), phi)
    for y in (along_track, across):
        measured = _frequencies(r["time"] * WC, y)
        assert measured == pytest.approx(expected, rel=0.01)


@pytest.mark.long
@pytest.mark.parametrize("factor, slack", [(0.93, True), (1.07, False)])
def test_slack_below_minimum_spin_only(factor, slack):
    """Started pre-tensioned at the LP equilibrium, a formation spinning 7% below the
    five-body minimum spin (1.5548 omega_c) has a slack tether within one spin period; 7%
    above it none goes slack."""
    nu = factor * fm.minimum_spin_ratio(*geometry(REF))
    period = 2.0 * math.pi / abs(nu * WC)
    r = fm.simulate({"pretension_fraction": 1.0, "spin_ratio": nu}, period, period / 200,
                    ["n_slack", *TENSIONS])
    assert (r["n_slack"].max() > 0) == slack
    assert min(r[t].min() for t in TENSIONS) >= 0.0
    if not slack:
        assert min(r[t].min() for t in TENSIONS) > 0.05      # N
