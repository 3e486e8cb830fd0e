"""Closed-loop maneuvers of the spinning electrodynamic tether (issue 18, part 3): the
scenarios scenarios/maneuver_*.toml with the controllers of
spintether_fmu.controllers.maneuver, against the optimal-plane prediction R_q(k*).

The default suite runs a few orbits of each scenario; the 50-orbit runs quoted in the
scenario files and the report are the slow tests at the end."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.app.maneuver import closed_loop, format_closed_loop, scenario_path
from spintether_fmu.controllers.maneuver import harmonic_peak, largest_thrust
from spintether_fmu.cosim.maneuvering import optimal_spin_plane
from spintether_fmu.cosim.scenario import load_scenario
from spintether_fmu.spinning_orbit import spin_plane_normal, spinning_orbit_parameters


@pytest.mark.long
def test_harmonic_peak_and_the_largest_thrust_the_bound_leaves():
    """harmonic_peak = max over phi of |I0 + A cos phi + B sin phi + C cos 2phi +
    D sin 2phi| (against 200000 phases, 1e-9); largest_thrust(s) meets the bound with
    equality when it cuts (1e-9), is the wanted thrust when that fits, 0 when the attitude
    harmonics alone reach it."""
    rng = np.random.default_rng(1)
    phi = np.linspace(0, 2 * np.pi, 200000, endpoint=False)
    for _ in range(20):
        I0, A, B, C, D = rng.uniform(-1, 1, 5)
        dense = np.max(np.abs(I0 + A * np.cos(phi) + B * np.sin(phi) + C * np.cos(2 * phi)
                              + D * np.sin(2 * phi)))
        assert harmonic_peak(I0, A, B, C, D) == pytest.approx(dense, abs=1e-9)
        I0, C, D, psi = 0.3 * I0, 0.3 * C, 0.3 * D, rng.uniform(0, 2 * np.pi)
        s = largest_thrust(I0, C, D, psi, 1.0, 1.0)
        peak = harmonic_peak(I0, s * math.cos(psi), s * math.sin(psi), C, D)
        assert peak == pytest.approx(1.0, abs=1e-9) or (s == 1.0 and peak <= 1.0)
    assert largest_thrust(0.0, 0.0, 0.0, 0.3, 1.0, 0.6) == 0.6
    assert largest_thrust(0.7, 0.4, 0.0, 0.3, 1.0, 1.0) == 0.0


@pytest.mark.long
@pytest.mark.parametrize("name", ["maneuver_deorbit", "maneuver_deorbit_held",
                                  "maneuver_reboost"])
def test_the_scenarios_start_at_the_optimal_spin_plane(name):
    """The spin planes written into the scenario files (theta0, beta0) are k* of
    optimal_spin_plane for the semi-major axis on their orbits (ring60: the best plane
    containing the orbit normal, neutral_spin_plane), within 0.05 deg; every FMU is the
    spec's example (L = 5 km, not the FMU's default 1 km) and its controller designs on
    the same orbit and tether."""
    scenario = load_scenario(scenario_path(name))
    try:
        for slot in scenario.master.slots:
            node = scenario.master.nodes[slot.name]
            p = node.parameters
            assert p["length"] == 5000.0, node.name
            for key, value in slot.controller.orbit_parameters.items():
                assert p[key] == value, (node.name, key)
            k = spin_plane_normal(p["theta0"], p["beta0"])
            opt = optimal_spin_plane(spinning_orbit_parameters(
                inclination_deg=math.degrees(p["inclination0"])), "a")
            target = opt.neutral_normal if node.name.startswith("ring") else opt.normal
            assert math.degrees(math.acos(min(1.0, abs(k @ target)))) < 0.05, node.name
    finally:
        scenario.close()


def _rows_by_fmu(rows):
    return {r["fmu"]: r for r in rows}


@pytest.mark.long
def test_free_spin_plane_maneuvers_follow_the_optimal_prediction_over_three_orbits():
    """Deorbit, reboost (i = 60, 85 deg) and inclination change, spin plane free, 3 orbits:
    the FMU's change per orbit is within 1 % of the law's own prediction on the trajectory
    and within 2 % of R_q(k*) on it (the plane has not drifted far yet; ring60, started on
    the best plane containing h, within 2 % of that plane's R_a = 0.966 R_a(k*)), has the commanded
    sign, uses the whole bound for thrust (mean thrust > 0.999 I_max) and never exceeds it
    (peak <= I_max to 1e-9, in the controller's log and in the FMU's current_peak)."""
    rows = closed_loop(["maneuver_deorbit", "maneuver_reboost", "maneuver_inclination"],
                       orbits=3, log=lambda *_: None)
    assert len(rows) == 7
    for r in rows:
        assert np.sign(r["achieved"]) == r["sign"]
        assert r["achieved"] / r["law"] == pytest.approx(1.0, abs=0.01), r["fmu"]
        expected = 0.966 if r["fmu"] == "ring60" else 1.0
        assert r["achieved"] / r["optimal"] == pytest.approx(expected, abs=0.02), r["fmu"]
        assert r["mean_thrust"] > 0.999
        assert r["max_peak"] <= 1.0 + 1e-9 and r["fmu_peak"] <= 1.0 + 1e-9
    assert "| maneuver_reboost (up60) |" in format_closed_loop(rows)


@pytest.mark.long
def test_held_spin_plane_shares_the_peak_bound_between_attitude_and_thrust():
    """Deorbit with the spin plane held (SpinAxisLQR limited to 30 % of the bound; the
    MPC allocating it), 1 orbit: the peak current stays within I_max (to 1e-9, log and
    FMU), the thrust gets what the attitude leaves (LQR: mean thrust >= 0.7 I_max), the
    plane stays nearer k* than 10 deg, and the element still falls at > 60 % of R_a(k*)."""
    rows = _rows_by_fmu(closed_loop(["maneuver_deorbit_held"], orbits=1, log=lambda *_: None))
    for name in ("lqr60", "mpc60", "lqr85", "mpc85"):
        r = rows[name]
        assert r["max_peak"] <= 1.0 + 1e-9 and r["fmu_peak"] <= 1.0 + 1e-9, name
        assert r["plane_error_deg"] < 10.0, name
        assert r["achieved"] / r["optimal"] > 0.6, name
        assert r["mean_thrust"] < 1.0, name
    assert rows["lqr60"]["mean_thrust"] >= 0.7 and rows["lqr85"]["mean_thrust"] >= 0.7


@pytest.mark.slow
def test_fifty_orbit_maneuvers_as_quoted():
    """The 50-orbit runs of every maneuver scenario (the closed-loop table of the report):
    every peak within the bound; the free spin plane beats the held one (its drift costs
    less than the attitude's share of the current), the MPC's allocation beats the LQR's
    fixed share, the free plane at 85 deg (k* near the gravity-gradient-neutral ring k
    normal to h) keeps > 97 % of R_a(k*) on the trajectory, and at 60 deg the free plane
    started on that ring beats the one started at k* (measured 0.958 vs 0.902)."""
    rows = _rows_by_fmu(closed_loop(log=print))
    print(format_closed_loop(list(rows.values())))
    for r in rows.values():
        assert r["max_peak"] <= 1.0 + 1e-9 and r["fmu_peak"] <= 1.0 + 1e-9
    ratio = {n: r["achieved"] / r["optimal"] for n, r in rows.items()}
    for inc in ("60", "85"):
        assert ratio[f"free{inc}"] > ratio[f"mpc{inc}"] > ratio[f"lqr{inc}"]
    assert ratio["free85"] > 0.97
    assert ratio["ring60"] > ratio["free60"] + 0.03
