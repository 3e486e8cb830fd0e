"""The controllers in closed loop with the FMUs, through the co-simulation master
(Co-Simulation FMUs: the models integrate themselves in C).

Spinning tether: the spec's example tether (m_S = 100, m_B = 20, m_t = 10 kg: ε = 0.333 per
ampere) on an orbit i = 50°, e = 0.2, spin rate Ω = 30 (fast-spin ratio Ω²/K = 154 at
perigee), peak current 10 A. Two-bar tether: ProSEDS at i = 45°, mean ε1 = 0.5.
The numbers asserted are those measured when the tests were written, with margins. The
assertions are the testing kit's (spintether_fmu.cosim.testing): a failure says when and
by how much, and saves the plot of the signal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.controllers.baselines import ConstantCommand, EnergyCurrentModulation
from spintether_fmu.controllers.lqr import PeriodicOrbitLQR, SpinAxisLQR
from spintether_fmu.controllers.spin import spin_plane_normal
from spintether_fmu.controllers.mpc import CurrentMPC
from spintether_fmu.cosim.master import Master
from spintether_fmu.cosim.testing import (assert_commands_within, assert_settles,
                                          assert_within, settling_time)
from spintether_fmu.cosim.tether_stability import PROSEDS, TWO_BAR_SYMMETRY

#: closed loops, wheels and report sections over many orbits: out of the fast tier
pytestmark = pytest.mark.long

DEG = math.pi / 180
ORBIT = 2 * math.pi
INC, ECC, OMEGA = 50 * DEG, 0.2, 30.0
HARMONICS = ("current_cos2phi", "current_sin2phi")
LIMIT = 10.0          # peak current [A]
HOLD_BETA = 70 * DEG  # commanded normal θ = 0, β = 70°: 20° from the orbit normal


def run_spin(controller, beta0: float, orbits: float, omega: float = OMEGA,
             plant: str = "full", current: float = 0.0):
    """Run SpinningTether (or SpinPlaneAveraged) from θ0 = 0, β0 with the controller (None:
    open loop at a constant ``current``); returns (result, pointing error [rad] to the
    controller's (or β0's) normal, output times in orbits)."""
    model = "SpinningTether" if plant == "full" else "SpinPlaneAveraged"
    with Master() as m:
        m.add_fmu("t", model, kind="CoSimulation",
                  parameters=dict(inclination=INC, eccentricity=ECC, spin_rate0=omega,
                                  theta0=0.0, beta0=beta0))
        if controller is None:
            m.add_controller(ConstantCommand({"current": current}, period=ORBIT), [],
                             {"current": "t.current"}, name="open")
            target = spin_plane_normal(0.0, beta0)
        else:
            m.add_controller(controller, *controller.wiring("t"), name="ctrl")
            target = controller.normal
        r = m.run(stop_time=ORBIT * orbits, output_interval=ORBIT / 64,
                  outputs=["t.kB_x", "t.kB_y", "t.kB_z", "t.spin_rate", "t.current"])
    k = np.column_stack([r["t.kB_x"], r["t.kB_y"], r["t.kB_z"]])
    error = np.arccos(np.clip(k @ target, -1.0, 1.0))
    return r, error, r.time / ORBIT


def settling_orbits(result, error, tol=1.0 * DEG) -> float:
    """First time (orbits) after which the pointing error stays below ``tol``."""
    return settling_time(result, error, 0.0, tol, label="pointing error") / ORBIT


def assert_pointing(result, error, high, after=None):
    assert_within(result, error, high=high, after=after, label="pointing error", unit="rad")


def assert_current_limit(result, name="ctrl.current"):
    """Every commanded current sample within ±10 A."""
    assert_commands_within(result, name, low=-LIMIT, high=LIMIT)


# ---- 1. hold the spin plane 20° from the orbit plane ------------------------------------

def test_hold_spin_plane_away_from_equilibrium_for_20_orbits():
    """Closed loop 1: SpinAxisLQR (cos 2φ, sin 2φ harmonics, designed on the averaged FMU)
    holds the full model's spin-plane normal 20° from the orbit normal for 20 orbits within
    0.3° (measured 0.2°), while the open loop drifts more than 30° away (gravity-gradient
    precession; measured 40°): 100x better (measured 240x). The current never leaves
    ±10 A (peak 4.0 A)."""
    ctrl = SpinAxisLQR(inclination=INC, eccentricity=ECC, spin_rate=OMEGA, theta_ref=0.0,
                       beta_ref=HOLD_BETA, current_limit=LIMIT, inputs=HARMONICS)
    r, err, _ = run_spin(ctrl, HOLD_BETA, 20)
    _, err_open, _ = run_spin(None, HOLD_BETA, 20)
    assert_pointing(r, err, 0.3 * DEG)
    assert np.max(err_open) > 30 * DEG
    assert np.max(err_open) > 100 * np.max(err)
    assert_current_limit(r)
    assert np.max(ctrl.peak_currents()) <= LIMIT * (1 + 1e-12)


# ---- 2. slew by 30°: LQR vs MPC -------------------------------------------------------------

SLEW_TARGET = 80 * DEG        # from the orbit plane (β = i = 50°) to β = 80°
SLEW_RATE = 15.0              # A per rad of ν: ramp limit of the harmonic amplitudes


@pytest.fixture(scope="module")
def slews():
    opts = dict(inclination=INC, eccentricity=ECC, spin_rate=OMEGA, theta_ref=0.0,
                beta_ref=SLEW_TARGET, current_limit=LIMIT, inputs=HARMONICS)
    ctrls = {"lqr": SpinAxisLQR(**opts),
             "clipped": SpinAxisLQR(slew_rate_limit=SLEW_RATE, **opts),
             "mpc": CurrentMPC(slew_rate_limit=SLEW_RATE, horizon=16, **opts)}
    out = {}
    for name, ctrl in ctrls.items():
        r, err, _ = run_spin(ctrl, INC, 5)
        out[name] = dict(ctrl=ctrl, result=r, error=err, settle=settling_orbits(r, err))
    ctrls["mpc"].close()
    return out


def test_slew_lqr_is_fast_but_breaks_the_slew_rate_limit(slews):
    """Closed loop 2, saturated LQR: the 30° slew settles (error < 1° for good) within 3
    orbits (measured 2.6) at the 10 A peak, but its amplitudes ramp at up to 24 A/rad,
    above the 15 A/rad limit (it has no notion of it)."""
    lqr = slews["lqr"]
    assert_settles(lqr["result"], lqr["error"], target=0.0, tolerance=1.0 * DEG,
                   by=3.0 * ORBIT, label="pointing error", unit="rad")
    assert np.max(lqr["ctrl"].slew_rates()) > 1.4 * SLEW_RATE
    assert np.max(lqr["ctrl"].peak_currents()) <= LIMIT * (1 + 1e-12)
    assert_current_limit(lqr["result"])


def test_slew_mpc_respects_magnitude_and_slew_rate(slews):
    """Closed loop 2, CurrentMPC: every QP solved; the amplitudes never ramp faster than
    15 A/rad nor exceed 10 A peak (to 1e-9), with no clipping of the QP's move beyond the
    solver tolerance (< 0.05 A), and the slew settles within 3.5 orbits (measured 3.0),
    holding 0.3° after."""
    mpc = slews["mpc"]
    ctrl = mpc["ctrl"]
    assert ctrl.statuses() == {"solved": len(ctrl.history)}
    assert np.max(ctrl.slew_rates()) <= SLEW_RATE * (1 + 1e-9)
    assert np.max(ctrl.peak_currents()) <= LIMIT * (1 + 1e-9)
    assert max(h["clipped"] for h in ctrl.history) < 0.05
    assert_current_limit(mpc["result"])
    assert_settles(mpc["result"], mpc["error"], target=0.0, tolerance=1.0 * DEG,
                   by=3.5 * ORBIT, label="pointing error", unit="rad")
    assert_pointing(mpc["result"], mpc["error"], 0.4 * DEG, after=4 * ORBIT)


def test_slew_lqr_meets_the_rate_limit_only_by_clipping_and_loses_time(slews):
    """Closed loop 2, rate-clipped LQR: it meets the 15 A/rad limit only because its
    commands are cut (by more than 1 A at most updates of the first two orbits: the
    saturated LQR move and what is sent differ by amps), and it settles later than the
    MPC, which plans with the limit (measured 5.1 vs 3.0 orbits)."""
    clipped = slews["clipped"]
    ctrl = clipped["ctrl"]
    assert np.max(ctrl.slew_rates()) <= SLEW_RATE * (1 + 1e-9)
    assert clipped["settle"] > slews["mpc"]["settle"] + 1.0
    cuts = np.array(ctrl.rate_cuts[: 2 * ctrl.updates_per_orbit])
    assert np.mean(cuts > 1.0) > 0.5 and np.max(cuts) > 5.0


# ---- 3. spin rate against the spin-down of a deorbit current ------------------------------

def test_spin_rate_regulated_against_deorbit_current_spin_down():
    """Closed loop 3: a 1 A deorbit current alone spins the tether down from Ω = 30 to
    about 15.6 in 10 orbits (spin plane 20° from the orbit plane). SpinAxisLQR with the
    constant current as an input (nominal 1 A), a spin-rate weight and a weight on the
    charge deficit ∫(I0 − 1 A)dν keeps Ω within 0.6 of 30 along the orbit (measured 0.5:
    the spin torque's sign changes along the orbit) and within 0.15 from perigee to
    perigee (measured 0.09), the normal within 1° (measured 0.5°), while the orbit-mean
    current stays within 2 % of 1 A: it shifts the current to where the field's spin
    torque has the other sign. Without the charge weight the same regulator simply cancels
    the deorbit current (mean < 0.1 A)."""
    opts = dict(inclination=INC, eccentricity=ECC, spin_rate=OMEGA, theta_ref=0.0,
                beta_ref=HOLD_BETA, current_limit=LIMIT, nominal_current=1.0,
                spin_rate_scale=0.5)
    ctrl = SpinAxisLQR(charge_scale=1.0, **opts)
    r, err, _ = run_spin(ctrl, HOLD_BETA, 10)
    r_open, _, _ = run_spin(None, HOLD_BETA, 10, current=1.0)
    omega, omega_open = r["t.spin_rate"], r_open["t.spin_rate"]
    assert OMEGA - omega_open[-1] > 12.0
    assert_within(r, "t.spin_rate", low=OMEGA - 0.6, high=OMEGA + 0.6)
    perigees = [r.at("t.spin_rate", ORBIT * j) for j in range(11)]
    assert np.max(np.abs(np.array(perigees) - OMEGA)) < 0.15
    assert_pointing(r, err, 1.0 * DEG)
    log = ctrl.update_log()
    mean_current = np.trapezoid(log["current"], log["nu"]) / (log["nu"][-1] - log["nu"][0])
    assert abs(mean_current - 1.0) < 0.02
    assert_current_limit(r)
    assert np.max(ctrl.peak_currents()) <= LIMIT * (1 + 1e-12)
    # the naive regulator (no charge weight) gives the deorbit current up
    naive = SpinAxisLQR(**opts)
    run_spin(naive, HOLD_BETA, 3)
    assert abs(np.mean(naive.update_log()["current"])) < 0.1


# ---- 4. two-bar tether: lateral motion at a fixed mean drag current --------------------------

EPS0 = 0.5
TWO_BAR = {**PROSEDS, "inclination": 45 * DEG}


def lateral_deviation(result, ctrl) -> np.ndarray:
    """Relative bend of the bars (θ2 − θ1, φ2 − φ1) away from its value on the periodic
    orbit at the same phase: the free lateral (skip-rope) motion [rad]."""
    X = np.column_stack([result[f"t.{s}"] for s in ctrl.states])
    P = np.resize(ctrl.x_orbit, X.shape)
    return np.hypot((X[:, 2] - X[:, 0]) - (P[:, 2] - P[:, 0]),
                    (X[:, 3] - X[:, 1]) - (P[:, 3] - P[:, 1]))


def test_two_bar_lateral_motion_bounded_at_fixed_mean_current():
    """Closed loop 4: ProSEDS at i = 45°, mean ε1 = 0.5, bounds 0 <= ε1 <= 1. The periodic
    orbit at constant current is unstable (largest multiplier 1.069 per orbit, the lateral
    out-of-plane mode): from 0.005 rad off it the lateral deviation grows >= 10x in 50
    orbits (measured 21x). PeriodicOrbitLQR keeps it bounded, halving it every orbit (below
    1e-3° after 10 orbits, 1e-8 rad at the end), with the mean ε1 within 1e-3 of 0.5; the
    energy-rate baseline (gain 1) also bounds it but >= 10x more slowly (after 5 orbits:
    measured 0.005° vs 0.085°) and settles on a slightly different orbit (0.014°)."""
    lqr = PeriodicOrbitLQR("TwoBarTether", TWO_BAR, nominal={"eps1": EPS0},
                           bounds={"eps1": [0.0, 2 * EPS0]}, symmetry=TWO_BAR_SYMMETRY,
                           samples=128)
    assert np.max(np.abs(lqr.open_loop_multipliers)) == pytest.approx(1.069, abs=2e-3)
    assert np.max(np.abs(lqr.gain.closed_loop_multipliers)) < 0.6
    x0 = lqr.orbit.x0.copy()
    x0[3] += 0.005                                   # φ2: a small lateral kick
    runs = {}
    for name, ctrl, meas in (
            ("constant", ConstantCommand({"eps1": EPS0}, period=lqr.h), []),
            ("lqr", lqr, {s: f"t.{s}" for s in lqr.states}),
            ("energy", EnergyCurrentModulation(EPS0, gain=1.0, period=lqr.h),
             {"power": "t.power_electrodynamic"})):
        with Master() as m:
            m.add_fmu("t", "TwoBarTether", kind="CoSimulation",
                      parameters={**TWO_BAR, **dict(zip(lqr.states, x0))})
            m.add_controller(ctrl, meas, {"eps1": "t.eps1"}, period=lqr.h, name="ctrl")
            r = m.run(stop_time=50 * ORBIT, output_interval=lqr.h,
                      outputs=[f"t.{s}" for s in lqr.states] + ["t.eps1"])
        dev = lateral_deviation(r, lqr)
        per_orbit = dev[: 50 * 128].reshape(50, 128).max(axis=1)
        runs[name] = (per_orbit, np.asarray(r.controllers["ctrl"].commands["eps1"]))
        if name != "constant":
            assert_commands_within(r, "ctrl.eps1", low=0.0, high=2 * EPS0)
    const, lqr_dev, energy = runs["constant"][0], runs["lqr"][0], runs["energy"][0]
    assert const[-1] > 10 * const[0]
    assert np.max(lqr_dev) <= lqr_dev[0] * (1 + 1e-9)
    assert np.max(lqr_dev[10:]) < 1e-3 * DEG and lqr_dev[-1] < 1e-8
    assert np.max(energy[10:]) < energy[0]
    assert lqr_dev[5] * 10 < energy[5]
    for name in ("lqr", "energy"):
        assert abs(np.mean(runs[name][1]) - EPS0) < 1e-3


# ---- 5. robustness: averaged-model design on the full model, in Ω -------------------------

def test_lqr_from_averaged_model_on_full_model_until_the_averaging_fails():
    """Closed loop 5: the hold of loop 1 with the LQR designed on the averaged model at each
    spin rate, run on the full model for 5 orbits (error after the first orbit): within
    0.5° at Ω = 30 and 15, 2° at Ω = 10, 6° at Ω = 6; at Ω = 4 (fast-spin ratio 2.7 at
    perigee) the spin plane is lost (> 30°), although the same design still holds the
    averaged model within 0.5° there: the averaging fails, not the design."""
    bounds = {30.0: 0.5, 15.0: 0.5, 10.0: 2.0, 6.0: 6.0}
    for omega, bound in bounds.items():
        ctrl = SpinAxisLQR(inclination=INC, eccentricity=ECC, spin_rate=omega, theta_ref=0.0,
                           beta_ref=HOLD_BETA, current_limit=LIMIT, inputs=HARMONICS)
        r, err, _ = run_spin(ctrl, HOLD_BETA, 5, omega=omega)
        assert_pointing(r, err, bound * DEG, after=ORBIT)
        assert_current_limit(r)
    lost = SpinAxisLQR(inclination=INC, eccentricity=ECC, spin_rate=4.0, theta_ref=0.0,
                       beta_ref=HOLD_BETA, current_limit=LIMIT, inputs=HARMONICS)
    _, err, orbits = run_spin(lost, HOLD_BETA, 5, omega=4.0)
    assert np.max(err[orbits >= 1]) > 30 * DEG
    averaged = SpinAxisLQR(inclination=INC, eccentricity=ECC, spin_rate=4.0, theta_ref=0.0,
                           beta_ref=HOLD_BETA, current_limit=LIMIT, inputs=HARMONICS,
                           plant="averaged")
    r, err, _ = run_spin(averaged, HOLD_BETA, 5, omega=4.0, plant="averaged")
    assert_pointing(r, err, 0.5 * DEG)


@pytest.mark.slow
def test_robustness_threshold_in_spin_rate():
    """Closed loop 5, finer: over 10 orbits the full-model hold stays within 7° for
    Ω = 4.25 … 8 (measured 1.2–6.5°, worst in the first orbit) and is lost at Ω = 4.0
    (fast-spin ratio 2.7 at perigee): the threshold lies between 4.0 and 4.25."""
    for omega in (4.25, 4.5, 5.0, 6.0, 8.0):
        ctrl = SpinAxisLQR(inclination=INC, eccentricity=ECC, spin_rate=omega, theta_ref=0.0,
                           beta_ref=HOLD_BETA, current_limit=LIMIT, inputs=HARMONICS)
        r, err, _ = run_spin(ctrl, HOLD_BETA, 10, omega=omega)
        assert_pointing(r, err, 7 * DEG)
    ctrl = SpinAxisLQR(inclination=INC, eccentricity=ECC, spin_rate=4.0, theta_ref=0.0,
                       beta_ref=HOLD_BETA, current_limit=LIMIT, inputs=HARMONICS)
    _, err, _ = run_spin(ctrl, HOLD_BETA, 10, omega=4.0)
    assert np.max(err) > 30 * DEG
