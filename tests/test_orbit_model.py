"""SpinningTetherOrbit (issue 18, part 1): the coupled orbit-attitude FMU of the spinning
electrodynamic tether (spec: orbital_maneuvering.md, spinning_tether.md).

The references are written from the spec's formulas (Gauss's equations in vector form, the
dipole field, J2, the spin average of the Lorentz force), not from model.c."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson
from scipy.optimize import minimize_scalar

from spintether_fmu import describe
from spintether_fmu.cosim.master import Master, SimulationError
from spintether_fmu.fmi import FMIError
from spintether_fmu.spinning_orbit import J2_EARTH, spinning_orbit_parameters
from spinning_helpers import extracted, run_cs

MODEL = "SpinningTetherOrbit"
MU = 3.986004418e14
R_E = 6378137.0
MU_M = 8.0e15
XYZ = "xyz"
STATES_R = [f"r_{a}" for a in XYZ]
STATES_V = [f"v_{a}" for a in XYZ]
INPUTS = ["current", "current_c_x", "current_c_y", "current_c_z", "current_cos2phi",
          "current_sin2phi"]


def _vec(inst, prefix):
    return np.array(inst.get([f"{prefix}_{a}" for a in XYZ]))


def _field(r):
    """B = (mu_m/r^3)(k_I - 3 (k_I . u) u), the spec's non-tilted dipole."""
    rn = np.linalg.norm(r)
    u = r / rn
    k = np.array([0.0, 0.0, 1.0])
    return MU_M / rn ** 3 * (k - 3.0 * u[2] * u)


def _j2_acceleration(r, j2=J2_EARTH):
    rn = np.linalg.norm(r)
    z2 = (r[2] / rn) ** 2
    f = -1.5 * j2 * MU * R_E ** 2 / rn ** 5
    return f * np.array([r[0] * (1 - 5 * z2), r[1] * (1 - 5 * z2), r[2] * (3 - 5 * z2)])


def _gauss(r, v):
    """The spec's Gauss vectors g_a, g_i, g_raan (da/dt = g_a . f, ...)."""
    rn, H = np.linalg.norm(r), np.cross(r, v)
    Hn = np.linalg.norm(H)
    hh = H / Hn
    a = 1.0 / (2.0 / rn - v @ v / MU)
    inc = math.acos(hh[2])
    node = np.array([-hh[1], hh[0], 0.0]) / math.sin(inc)
    cos_u, sin_u = node @ r / rn, np.cross(hh, node) @ r / rn
    return {"a": 2 * a * a / MU * v, "i": rn * cos_u / Hn * hh,
            "raan": rn * sin_u / (Hn * math.sin(inc)) * hh}


def _random_state(inst, rng, currents=True):
    """Perturbed orbit and attitude, random current harmonics (inside the domain)."""
    x = inst.states()
    x[:3] *= 1.0 + 0.02 * rng.standard_normal(3)
    x[3:6] *= 1.0 + 0.02 * rng.standard_normal(3)
    x[6:] += 0.05 * rng.standard_normal(len(x) - 6)
    inst.set_states(x)
    if currents:
        inst.set(dict(zip(INPUTS, rng.uniform(-1.0, 1.0, len(INPUTS)))))
    return x


# -- initialization ---------------------------------------------------------------------------

def test_initial_osculating_elements_are_the_parameters():
    """(a, e, i, RAAN, omega, nu) -> (r, v) at initialization and back through the outputs:
    a to 1e-6 m, the others to 1e-12 (a generic eccentric, inclined orbit); the altitude
    at perigee-distance p/(1 + e cos nu) - R_E."""
    p = spinning_orbit_parameters(altitude_km=900.0, eccentricity=0.05, inclination_deg=63.4,
                                  raan_deg=40.0, arg_perigee_deg=270.0, true_anomaly_deg=33.0)
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(p)
        got = dict(zip(["a", "e", "i", "raan", "w", "nu", "alt"], inst.get(
            ["semi_major_axis", "eccentricity", "inclination", "raan", "arg_perigee",
             "true_anomaly", "altitude"])))
    assert got["a"] == pytest.approx(p["semi_major_axis0"], abs=1e-6)
    for key, name in (("e", "eccentricity0"), ("i", "inclination0"), ("raan", "raan0"),
                      ("w", "arg_perigee0"), ("nu", "true_anomaly0")):
        assert got[key] == pytest.approx(p[name], abs=1e-12), key
    a, e, nu = p["semi_major_axis0"], p["eccentricity0"], p["true_anomaly0"]
    assert got["alt"] == pytest.approx(a * (1 - e * e) / (1 + e * math.cos(nu)) - R_E, abs=1e-6)


def test_an_initial_altitude_below_the_reentry_altitude_is_refused_by_name():
    """exitInitializationMode returns fmi2Error naming the elements and the bound."""
    with extracted(MODEL).instantiate() as inst:
        with pytest.raises(FMIError) as info:
            inst.initialize(dict(semi_major_axis0=R_E + 90e3))
    assert "reentry_altitude" in str(info.value) and "semi_major_axis0" in str(info.value)


# -- part 1 of the issue: the claims that tie the model down -----------------------------------

@pytest.mark.long
def test_without_current_and_j2_the_attitude_is_spinning_tethers_over_20_orbits():
    """Zero current, J2 off, same initial state (node and perigee on i_I, start at perigee):
    the propagated orbit is the Keplerian one, so iB and h equal SpinningTether's to 1e-9
    at every orbit over 20 orbits (both at cs_tolerance 1e-13)."""
    common = dict(theta0=0.3, beta0=1.0, phi0=0.4, spin_rate0=12.0, mass_S=100.0,
                  mass_B=20.0, mass_tether=10.0)
    a, e, inc = 7.1e6, 0.05, math.radians(60.0)
    times = 2 * math.pi * np.arange(21)
    names = [f"{s}_{ax}" for s in ("iB", "h") for ax in XYZ]
    ref = run_cs("SpinningTether", dict(common, semi_major_axis=a, eccentricity=e,
                                        inclination=inc), times, names, tolerance=1e-13)
    got = run_cs(MODEL, dict(common, semi_major_axis0=a, eccentricity0=e, inclination0=inc),
                 times, names, tolerance=1e-13)
    worst = max(float(np.max(np.abs(got[n] - ref[n]))) for n in names)
    assert worst < 1e-9, worst


@pytest.mark.parametrize("j2", [0.0, J2_EARTH])
def test_orbital_energy_rate_is_lorentz_power_over_mass(j2):
    """d(specific_energy)/dt = F . v/m (the energy includes the J2 potential, so J2 does no
    work): the exact directional derivative of specific_energy along the flow equals
    lorentz_power/(m omega_0) per unit tau to 1e-9 of |F v/m| at random states and
    currents; and over one orbit with a constant current, the energy change equals the
    integral of the recorded power (Simpson, 2001 points: the power oscillates with the
    spin far above its mean, so the trapezoid's O(h^2) error is 3e-4 there) to 1e-5."""
    rng = np.random.default_rng(3)
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(dict(j2=j2))
        states = [s.name for s in describe(MODEL).states]
        w0, m = inst.get(["mean_motion", "mass_total"])
        for _ in range(5):
            _random_state(inst, rng)
            dE = inst.jacobian(["specific_energy"], states)[0] @ inst.derivatives()
            power = inst.get("lorentz_power")
            scale = abs(power / (m * w0)) + 1e-300
            assert abs(dE - power / (m * w0)) < 1e-9 * scale + 1e-12 * abs(
                inst.get("specific_energy")), (dE, power / (m * w0))
    times = np.linspace(0.0, 2 * math.pi, 2001)
    run = run_cs(MODEL, dict(j2=j2, spin_rate0=5.0), times, ["specific_energy", "lorentz_power",
                                                             "mean_motion", "mass_total"],
                 inputs=dict(current_c_y=1.0, current=0.3), tolerance=1e-13)
    dE = run["specific_energy"][-1] - run["specific_energy"][0]
    work = simpson(run["lorentz_power"], x=times) / (run["mass_total"][0]
                                                        * run["mean_motion"][0])
    assert dE == pytest.approx(work, rel=1e-5)


@pytest.mark.parametrize("j2", [0.0, J2_EARTH])
def test_element_rates_are_gauss_equations(j2):
    """Finite differences of the osculating elements along the flow, (q(x + h f) -
    q(x - h f))/2h with h = 1e-4, equal Gauss's equations g_q . (a_L + a_J2)/omega_0 with
    the spec's g_q (written here from r and v), F the model's Lorentz force output and a_J2
    written here, to 1e-6 of the rate; and the model's Gauss-vector outputs equal the
    spec's to 1e-12."""
    rng = np.random.default_rng(11)
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(dict(j2=j2, eccentricity0=0.02, inclination0=1.2))
        for _ in range(3):
            x = _random_state(inst, rng)
            f = inst.derivatives()
            r, v = x[:3], x[3:6]
            w0, m = inst.get(["mean_motion", "mass_total"])
            acc = _vec(inst, "lorentz_force") / m + (_j2_acceleration(r, j2) if j2 else 0.0)
            g = _gauss(r, v)
            rates = {}
            for q, name in (("a", "semi_major_axis"), ("i", "inclination"), ("raan", "raan")):
                np.testing.assert_allclose(_vec(inst, f"gauss_{q}"), g[q], rtol=1e-12,
                                           atol=1e-12 * np.max(np.abs(g[q])))
                h = 1e-4
                inst.set_states(x + h * f)
                up = inst.get(name)
                inst.set_states(x - h * f)
                down = inst.get(name)
                inst.set_states(x)
                rates[q] = ((up - down) / (2 * h), g[q] @ acc / w0)
            for q, (fd, gauss) in rates.items():
                assert fd == pytest.approx(gauss, rel=1e-6, abs=1e-9 * abs(gauss) + 1e-15), q


def test_element_gradients_with_respect_to_velocity_are_the_gauss_vectors():
    """Gauss's equations are dq/dv (an impulse dv changes q by g_q . dv): the exact
    directional derivatives of the element outputs with respect to the velocity states
    equal the Gauss-vector outputs to 1e-10."""
    rng = np.random.default_rng(5)
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(dict(eccentricity0=0.01))
        _random_state(inst, rng)
        for q, name in (("a", "semi_major_axis"), ("i", "inclination"), ("raan", "raan")):
            grad = inst.jacobian([name], STATES_V)[0]
            np.testing.assert_allclose(grad, _vec(inst, f"gauss_{q}"), rtol=1e-10,
                                       atol=1e-10 * np.max(np.abs(grad)))


@pytest.mark.long
def test_force_averaged_over_one_spin_is_the_first_harmonics_mean_force():
    """Spec: <F_L> = (L/2)(P c) x B over one spin (only the first harmonic moves the orbit;
    I0 and the second harmonic give no mean force). With I0 = 0.5, c = (0.3, 0.6, -0.7),
    I2c = 0.4, I2s = -0.2 A, the force output averaged over one spin period 2 pi/Omega
    (trapezoid, 400 points) against the formula at mid-spin: the relative error is
    first order, as the spec says: below 10/Omega at Omega = 20, 40, 80, 160, shrinking by a
    factor 1.6-3 per doubling, with Omega x error converging (4.6 at Omega = 160, 5.0 at 80) (the field turns by 2 pi/Omega rad of orbit during the spin,
    and its linear change times the current's first harmonic leaves an O(1/Omega) rest)."""
    c = np.array([0.3, 0.6, -0.7])
    inputs = dict(current=0.5, current_c_x=c[0], current_c_y=c[1], current_c_z=c[2],
                  current_cos2phi=0.4, current_sin2phi=-0.2)
    errors = []
    spins = (20.0, 40.0, 80.0, 160.0)
    for Omega in spins:
        times = np.linspace(0.0, 2 * math.pi / Omega, 401)
        names = [f"lorentz_force_{a}" for a in XYZ] + [f"field_{a}" for a in XYZ] + \
            [f"kB_{a}" for a in XYZ] + ["length"]
        run = run_cs(MODEL, dict(spin_rate0=Omega, theta0=0.4, beta0=0.9), times, names,
                     inputs=inputs, tolerance=1e-12)
        F = np.array([np.trapezoid(run[f"lorentz_force_{a}"], times) for a in XYZ]) / times[-1]
        mid = 200
        B = np.array([run[f"field_{a}"][mid] for a in XYZ])
        k = np.array([run[f"kB_{a}"][mid] for a in XYZ])
        expected = 0.5 * run["length"][0] * np.cross(c - k * (k @ c), B)
        errors.append(np.linalg.norm(F - expected) / np.linalg.norm(expected))
    print("relative error x Omega:", [round(e * w, 3) for e, w in zip(errors, spins)])
    for Omega, err in zip(spins, errors):
        assert err < 10.0 / Omega, (Omega, err)
    for coarse, fine in zip(errors[:-1], errors[1:]):
        assert 1.6 < coarse / fine < 3.0, errors
    assert abs(errors[-1] * spins[-1] - errors[-2] * spins[-2]) < 0.1 * errors[-1] * spins[-1]


def test_current_peak_is_the_maximum_over_the_spin_and_flags_the_bound():
    """current_peak = max over phi of |I0 + c . (cos phi e1 + sin phi e2) + I2c cos 2phi +
    I2s sin 2phi| (e1 = node of the spin plane, e2 = kB x e1), against 20000 phases, to
    1e-12 (the densest sample refined by a bounded scalar search); tether_current is that expression at the output phi; current_over_limit and the
    event indicator current_limit - current_peak agree with it."""
    rng = np.random.default_rng(2)
    phis = np.linspace(0.0, 2 * math.pi, 20000, endpoint=False)
    with extracted(MODEL).instantiate() as inst:
        inst.initialize(dict(current_limit=1.5))
        for _ in range(6):
            _random_state(inst, rng)
            u = dict(zip(INPUTS, inst.get(INPUTS)))
            k = _vec(inst, "kB")
            e1 = np.array([-k[1], k[0], 0.0]) / math.hypot(k[0], k[1])
            e2 = np.cross(k, e1)
            c = np.array([u["current_c_x"], u["current_c_y"], u["current_c_z"]])
            I = (u["current"] + (c @ e1) * np.cos(phis) + (c @ e2) * np.sin(phis)
                 + u["current_cos2phi"] * np.cos(2 * phis) + u["current_sin2phi"]
                 * np.sin(2 * phis))
            peak = inst.get("current_peak")
            j = int(np.argmax(np.abs(I)))     # refine the densest sample's peak
            best = minimize_scalar(lambda p: -abs(
                u["current"] + (c @ e1) * math.cos(p) + (c @ e2) * math.sin(p)
                + u["current_cos2phi"] * math.cos(2 * p)
                + u["current_sin2phi"] * math.sin(2 * p)),
                bounds=(phis[j] - 1e-3, phis[j] + 1e-3), method="bounded",
                options=dict(xatol=1e-12))
            peak = inst.get("current_peak")
            assert peak == pytest.approx(-best.fun, abs=1e-12)
            assert peak >= np.max(np.abs(I)) - 1e-12
            phi = inst.get("phi")
            assert inst.get("tether_current") == pytest.approx(
                u["current"] + (c @ e1) * math.cos(phi) + (c @ e2) * math.sin(phi)
                + u["current_cos2phi"] * math.cos(2 * phi)
                + u["current_sin2phi"] * math.sin(2 * phi), abs=1e-6)
            flag = inst.getInteger([inst.vr("current_over_limit")[0]])[0]
            assert flag == int(peak > 1.5)
            assert inst.event_indicators()[0] == pytest.approx(1.5 - peak, abs=1e-12)


def test_reentry_stops_the_co_simulation_at_the_keplerian_crossing_with_the_reason():
    """Domain guard: an eccentric orbit started at apogee (e = 0.01, a0 = R_E + 700 km,
    perigee altitude 629 km) with reentry_altitude = 650 km: the FMU discards the step
    below 650 km with 're-entered' and the altitude; the master stops at the Keplerian
    crossing time (E from r = a (1 - e cos E), tau = E - e sin E) to 1e-3, keeps the
    partial result (all above the guard) and, by default, raises with the reason."""
    a, e, limit = R_E + 700e3, 0.01, 650e3
    E = math.acos((1 - (R_E + limit) / a) / e)
    tau_cross = (2 * math.pi - (E - e * math.sin(E))) - math.pi    # from apogee
    params = dict(semi_major_axis0=a, eccentricity0=e, true_anomaly0=math.pi,
                  reentry_altitude=limit, spin_rate0=3.0)
    with Master() as m:
        m.add_fmu("sat", MODEL, kind="CoSimulation", parameters=params)
        result = m.run(stop_time=4.0, output_interval=0.05, on_failure="return",
                       outputs=["sat.altitude"])
    assert result.status == "failed"
    assert "re-entered" in result.failure["reason"] and "km" in result.failure["reason"]
    assert result.failure["time"] == pytest.approx(tau_cross, abs=1e-3)
    assert np.all(result["sat.altitude"] > limit)
    with Master() as m:
        m.add_fmu("sat", MODEL, kind="CoSimulation", parameters=params)
        with pytest.raises(SimulationError, match="reentry_altitude"):
            m.run(stop_time=4.0, output_interval=0.05)


def test_model_exchange_state_below_the_reentry_altitude_is_discarded_and_kept():
    """ME: a state below reentry_altitude is accepted by fmi2SetContinuousStates, the next
    fmi2GetDerivatives returns fmi2Discard with the altitude; a valid state evaluates
    again afterwards (the instance is not broken)."""
    with extracted(MODEL).instantiate() as inst:
        inst.initialize()
        x = inst.states()
        low = x.copy()
        low[:3] *= (R_E + 50e3) / np.linalg.norm(x[:3])
        inst.set_states(low)
        with pytest.raises(FMIError) as info:
            inst.derivatives()
        assert info.value.status == 2 and "re-entered" in str(info.value)
        np.testing.assert_array_equal(inst.states(), low)
        inst.set_states(x)
        assert np.all(np.isfinite(inst.derivatives()))
