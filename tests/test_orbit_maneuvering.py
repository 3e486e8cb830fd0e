"""Optimal spin plane and performance of spinning electrodynamic tethers (issue 18, part 2;
spec: orbital_maneuvering.md, "Optimal spin plane" and "Example").

Independent references: the Keplerian circular orbit, the dipole field and Gauss's vectors
written here from the spec's formulas; and three limits derived in the docstrings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.cosim.maneuvering import (format_performance, hanging_rate,
                                              optimal_spin_plane, orbit_plane_rate,
                                              performance_table, sample_orbit,
                                              spin_plane_rates)
from spintether_fmu.spinning_orbit import (normal_angles, orbit_normal, spin_plane_normal,
                                           spinning_orbit_parameters)

MU, MU_M, R_E = 3.986004418e14, 8.0e15, 6378137.0
L, M = 5000.0, 130.0          # the spec's example tether


@pytest.fixture(scope="module")
def orbits():
    """The sampled 700 km circular orbits at 0, 60 and 90 deg (720 samples: the times of
    the Keplerian reference below, so that both quadratures use the same points)."""
    return {inc: sample_orbit(spinning_orbit_parameters(inclination_deg=inc), samples=720)
            for inc in (0.0, 60.0, 90.0)}


def _kepler_circular(inc, n=720):
    """u_r, v, B, g_a, g_i on the circular 700 km orbit (node on i_I), uniform in time."""
    r = R_E + 700e3
    u = 2 * np.pi * np.arange(n) / n
    ur = np.stack([np.cos(u), np.cos(inc) * np.sin(u), np.sin(inc) * np.sin(u)], 1)
    vt = np.stack([-np.sin(u), np.cos(inc) * np.cos(u), np.sin(inc) * np.cos(u)], 1)
    speed = math.sqrt(MU / r)
    B = MU_M / r ** 3 * (np.array([0, 0, 1.0]) - 3 * ur[:, 2:3] * ur)
    h = orbit_normal(inc)
    g_a = 2 * r * r / MU * speed * vt
    g_i = (np.cos(u) / speed)[:, None] * h            # r cos u/H, H = r v
    return ur, B, {"a": g_a, "i": g_i}


def test_rates_equal_the_specs_formula_on_the_keplerian_orbit(orbits):
    """R_q(k) = (L I1/2m) <|P(k)(B x g_q)|> from the FMU-sampled orbit equals the same
    average on the circular Keplerian orbit written here (field and Gauss vectors from the
    spec), for 50 random normals and q = a, i, to 1e-6; so do the hanging rate
    (L I1/m)<|(u_r x B) . g_q|> and the orbit-plane rate."""
    inc = math.radians(60.0)
    ur, B, g = _kepler_circular(inc)
    rng = np.random.default_rng(4)
    k = rng.standard_normal((50, 3))
    k /= np.linalg.norm(k, axis=1, keepdims=True)
    for q in ("a", "i"):
        w = np.cross(B, g[q])
        ref = 0.5 * L / M * np.mean(np.linalg.norm(np.cross(k[:, None, :], w[None]), axis=2),
                                    axis=1)
        np.testing.assert_allclose(spin_plane_rates(orbits[60.0], q, k), ref, rtol=1e-6)
        hang = L / M * np.mean(np.abs(np.einsum("ij,ij->i", np.cross(ur, B), g[q])))
        assert hanging_rate(orbits[60.0], q) == pytest.approx(hang, rel=1e-6)
        plane = 0.5 * L / M * np.mean(np.linalg.norm(np.cross(orbit_normal(inc), w), axis=1))
        assert orbit_plane_rate(orbits[60.0], q) == pytest.approx(plane, rel=1e-6)


def test_equatorial_orbit_the_optimum_is_the_orbit_plane_at_half_the_hanging_rate(orbits):
    """i = 0, q = a (derived): on the equator B = B0 k_I and v is horizontal, so
    w = B x g_a is radial and turns in the orbit plane; |k x w| is largest, = |w|, for
    k = k_I = h: the optimum is the orbit plane and R_a = (L I1/2m)|w|, half the hanging
    tether's (L I1/m)|w| (its whole current is across B). To 1e-6; k* within 0.01 deg of h."""
    opt = optimal_spin_plane(orbits[0.0], "a")
    assert opt.rate == pytest.approx(opt.rate_orbit_plane, rel=1e-6)
    assert opt.rate == pytest.approx(0.5 * opt.rate_hanging, rel=1e-6)
    assert math.degrees(math.acos(min(1.0, abs(opt.normal @ orbit_normal(0.0))))) < 0.01


def test_polar_orbit_hanging_and_orbit_plane_give_nothing_the_optimum_is_normal(orbits):
    """i = 90 deg, q = a (derived): the dipole field lies in the meridian plane = the orbit
    plane, so u_r x B is along h, normal to v: the hanging EDT and the spin plane in the
    orbit plane (w = B x g_a along h, k = h) change a by nothing (< 1e-9 of the optimum);
    any spin plane containing h (k in the orbit plane, elevation 0) reaches
    (L I1/2m)<|B x g_a|> (to 1e-9), the optimum."""
    o = orbits[90.0]
    opt = optimal_spin_plane(o, "a")
    assert opt.rate_hanging < 1e-9 * opt.rate and opt.rate_orbit_plane < 1e-9 * opt.rate
    assert abs(math.degrees(opt.orbital_angles[1])) < 0.01
    best = 0.5 * o.length / o.mass * np.mean(np.linalg.norm(np.cross(o.field, o.gauss_a), axis=1))
    assert opt.rate == pytest.approx(best, rel=1e-9)


@pytest.mark.parametrize("inclination", [20.0, 60.0, 85.0])
def test_for_the_inclination_the_optimal_spin_plane_is_the_orbit_plane(inclination):
    """q = i (derived): g_i is along h, so w = B x g_i is normal to h and |k x w| <= |w|
    with equality at k = h for every sample: the orbit plane is optimal (k* elevation
    > 89.9 deg, R_i(k*) = the orbit-plane rate to 1e-9)."""
    opt = optimal_spin_plane(spinning_orbit_parameters(inclination_deg=inclination), "i")
    assert math.degrees(opt.orbital_angles[1]) > 89.9
    assert opt.rate == pytest.approx(opt.rate_orbit_plane, rel=1e-9)


def test_the_optimizer_is_confirmed_by_the_global_grid_and_random_planes(orbits):
    """Spec: "found by an optimizer and confirmed by a global grid": at 60 deg, R_a(k*) >=
    every point of the 2-degree grid and of 20000 random normals; the grid's best is within
    1e-3 of it (the grid's spacing), and k* is a stationary point (projected gradient by
    central differences < 1e-6 of R)."""
    o = orbits[60.0]
    opt = optimal_spin_plane(o, "a")
    assert opt.rate >= np.max(opt.grid_rates) - 1e-12 * opt.rate
    rng = np.random.default_rng(9)
    k = rng.standard_normal((20000, 3))
    k /= np.linalg.norm(k, axis=1, keepdims=True)
    assert np.max(spin_plane_rates(o, "a", k)) <= opt.rate * (1 + 1e-12)
    assert opt.grid_rate >= opt.rate * (1 - 1e-3)
    e1 = np.cross(opt.normal, [1.0, 0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(opt.normal, e1)
    for e in (e1, e2):
        h = 1e-4
        up = spin_plane_rates(o, "a", (opt.normal + h * e) / np.linalg.norm(opt.normal + h * e))
        dn = spin_plane_rates(o, "a", (opt.normal - h * e) / np.linalg.norm(opt.normal - h * e))
        assert abs(up[0] - dn[0]) / (2 * h) < 1e-6 * opt.rate


@pytest.mark.long
def test_performance_table_of_the_spec_example():
    """The spec's comparison at 700 km, i = 0..90 deg by 10, q = a and i (computed here;
    the numbers are in the model README and `spintether maneuver table`): for a the
    optimal spin plane beats the hanging EDT from i = 60 deg on (ratio 0.94 at 50, 1.25 at
    60, 3.67 at 80 deg) and never loses to the orbit plane; for i the hanging EDT is ahead
    by the same factor 0.88 at every inclination > 0; the Markdown table has 20 rows."""
    rows = performance_table()
    a = {r["inclination_deg"]: r for r in rows if r["element"] == "a"}
    i = {r["inclination_deg"]: r for r in rows if r["element"] == "i"}
    assert len(rows) == 20 and len(format_performance(rows).splitlines()) == 22
    for inc, r in a.items():
        assert r["optimal"] >= r["orbit_plane"] * (1 - 1e-9)
        assert (r["gain_over_hanging"] > 1.0) == (inc >= 60.0), inc
    assert a[50.0]["gain_over_hanging"] == pytest.approx(0.94, abs=0.01)
    assert a[60.0]["gain_over_hanging"] == pytest.approx(1.25, abs=0.01)
    assert a[80.0]["gain_over_hanging"] == pytest.approx(3.67, abs=0.01)
    assert a[0.0]["optimal"] / 1e3 == pytest.approx(4.850, abs=1e-3)       # km per orbit
    for inc, r in i.items():
        if inc > 0:
            assert r["gain_over_hanging"] == pytest.approx(0.88, abs=0.005), inc


def test_planes_containing_the_orbit_normal_feel_no_mean_gravity_gradient_precession():
    """neutral_spin_plane's premise (derived there): on a circular orbit the orbit mean of
    the spin-averaged gravity-gradient torque is (3/4)(k . h)(k x h) per unit tau. Checked
    on SpinPlaneAveraged (its torque_gg outputs, e = 0, k frozen by a huge spin rate,
    360 points over the orbit) to 1e-9, for k on and off the ring k . h = 0."""
    from spinning_helpers import run_cs

    inc = math.radians(60.0)
    h = orbit_normal(inc)
    nu = np.linspace(0.0, 2 * np.pi, 361)
    for theta, beta in ((0.3, 1.1), (math.pi, math.pi / 6)):
        run = run_cs("SpinPlaneAveraged", dict(inclination=inc, eccentricity=0.0,
                                               theta0=theta, beta0=beta, spin_rate0=1e9),
                     nu, [f"torque_gg_{a}" for a in "xyz"])
        mean = np.array([run[f"torque_gg_{a}"][:-1].mean() for a in "xyz"])
        k = spin_plane_normal(theta, beta)
        np.testing.assert_allclose(mean, 0.75 * (k @ h) * np.cross(k, h), atol=1e-9)


def test_the_best_plane_containing_the_orbit_normal(orbits):
    """neutral_spin_plane at 60 deg: k . h = 0, its rate is the best of 3600 planes of the
    ring (to 1e-9) and below the unconstrained optimum (5.834 vs 6.041 km per orbit)."""
    o = orbits[60.0]
    opt = optimal_spin_plane(o, "a")
    h = o.orbit_normal[0]
    assert abs(opt.neutral_normal @ h) < 1e-12
    e1 = np.array([1.0, 0.0, 0.0])
    e2 = np.cross(h, e1)
    a = np.linspace(0, np.pi, 3600, endpoint=False)
    ring = np.cos(a)[:, None] * e1 + np.sin(a)[:, None] * e2
    assert opt.rate_neutral >= np.max(spin_plane_rates(o, "a", ring)) * (1 - 1e-9)
    assert opt.per_orbit(opt.rate_neutral) / 1e3 == pytest.approx(5.834, abs=1e-3)
    assert opt.rate_neutral < opt.rate


def test_bad_requests_are_refused_by_name(orbits):
    with pytest.raises(ValueError, match="element = 'e'"):
        optimal_spin_plane(orbits[60.0], "e")
    with pytest.raises(ValueError, match="current = -1"):
        optimal_spin_plane(orbits[60.0], "a", current=-1.0)
    with pytest.raises(ValueError, match="current_c_x"):
        sample_orbit({"current_c_x": 1.0})


def test_physical_parameters_in_degrees_and_km():
    """spinning_orbit_parameters: altitude [km] -> a0 = R_E + h, degrees -> rad, the spin
    plane 'orbit' -> (theta0, beta0) = (RAAN, i) whose normal is h; a normal vector and
    (theta, beta) in degrees give the same angles; normal_angles inverts spin_plane_normal."""
    p = spinning_orbit_parameters(altitude_km=650, inclination_deg=97.5, raan_deg=30.0,
                                  length_km=2.0)
    assert p["semi_major_axis0"] == pytest.approx(R_E + 650e3)
    assert p["length"] == 2000.0 and p["inclination0"] == pytest.approx(math.radians(97.5))
    np.testing.assert_allclose(spin_plane_normal(p["theta0"], p["beta0"]),
                               orbit_normal(math.radians(97.5), math.radians(30.0)), atol=1e-15)
    k = np.array([0.3, -0.5, 0.8])
    q = spinning_orbit_parameters(spin_plane=k)
    np.testing.assert_allclose(spin_plane_normal(q["theta0"], q["beta0"]), k / np.linalg.norm(k),
                               atol=1e-15)
    d = spinning_orbit_parameters(spin_plane=(math.degrees(q["theta0"]),
                                              math.degrees(q["beta0"])))
    assert (d["theta0"], d["beta0"]) == pytest.approx((q["theta0"], q["beta0"]))
    assert normal_angles(spin_plane_normal(0.4, 2.0)) == pytest.approx((0.4, 2.0))
    with pytest.raises(ValueError, match="spin_plane"):
        spinning_orbit_parameters(spin_plane="equator")
    with pytest.raises(ValueError, match="altitude_km"):
        spinning_orbit_parameters(altitude_km=-5)


@pytest.mark.long
def test_the_maneuver_command_prints_the_optimum_the_table_and_the_map(capsys, tmp_path):
    """`spintether maneuver optimal` prints k* and the four rates per orbit and writes the
    map; `spintether maneuver table` prints the comparison rows asked for."""
    from spintether_fmu.app.cli import main

    assert main(["maneuver", "optimal", "--inclination", "60", "--plot",
                 str(tmp_path / "map.png")]) == 0
    out = capsys.readouterr().out
    assert "k* = " in out and "6.04105 km per orbit" in out and "4.85019 km" in out
    assert (tmp_path / "map.png").stat().st_size > 10_000
    assert main(["maneuver", "table", "--inclinations", "60", "85", "--elements", "a"]) == 0
    out = capsys.readouterr().out
    assert "| a (km/orbit) | 60 | 4.850 | 2.425 | 6.041 | 1.25 |" in out
    assert "| a (km/orbit) | 85 |" in out
