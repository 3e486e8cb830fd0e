"""The stability layer on the averaged spinning-tether model (SpinPlaneAveraged FMU, spec
spinning_tether.md, slides): its orbit-normal equilibria, the one-orbit map on the sphere,
its fixed points and their multipliers, and the slides' three cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.cosim.published import SLIDES_CASES
from spintether_fmu.cosim.stability import ModelView
from spintether_fmu.cosim.tether_stability import (TWO_PI, SpinPlaneMap, normal_of_euler, orbit_normal)

I50 = math.radians(50)


@pytest.mark.parametrize("e", [0.0, 0.3, 0.75, 0.9])
def test_orbit_normals_are_exact_equilibria_for_any_eccentricity(e):
    """±k_O: dk_B/dν ∝ (k_B·i_O)(k_B × i_O) vanishes for every ν because k_O ⟂ i_O(ν)
    (spec), whatever the eccentricity; so both are fixed points of the one-orbit map. A
    point 1° away is not an equilibrium."""
    view = ModelView("SpinPlaneAveraged", {"inclination": I50, "eccentricity": e})
    try:
        for sign in (1, -1):
            x = [*(sign * orbit_normal(I50)), 8.0]
            for nu in np.linspace(0, TWO_PI, 13):
                assert np.max(np.abs(view.f(nu, x))) < 1e-15
        tilted = [*normal_of_euler(0.0, I50 + math.radians(1)), 8.0]
        assert np.max(np.abs(view.f(1.0, tilted))) > 1e-4
    finally:
        view.close()
    pmap = SpinPlaneMap(I50, e, 8.0)
    for sign in (1, -1):
        k = sign * orbit_normal(I50)
        assert np.max(np.abs(pmap(k) - k)) < 1e-12
    pmap.close()


@pytest.mark.parametrize("omega", [8.0, -8.0, 20.0])
def test_circular_orbit_multipliers(omega):
    """e = 0: the one-orbit map's multipliers at ±k_O are exp(±2πi sqrt(1 ± 3/(2Ω)))
    (the linearized spin-plane precession about the orbit normal, in the orbit frame,
    over one orbit)."""
    pmap = SpinPlaneMap(I50, 0.0, omega)
    for sign in (1, -1):
        fp = pmap.fixed_point(sign * orbit_normal(I50))
        w = math.sqrt(1 + sign * 3 / (2 * omega))
        expected = np.sort_complex(np.exp(np.array([2j, -2j]) * math.pi * w))
        assert np.max(np.abs(np.sort_complex(fp.multipliers) - expected)) < 1e-8
    pmap.close()


@pytest.fixture(scope="module")
def slides_fixed_points():
    out = {}
    for omega in (8.0, -8.0):
        pmap = SpinPlaneMap(I50, 0.75, omega)
        out[omega] = pmap.fixed_points(starts=40)
        pmap.close()
    return out


@pytest.mark.long
@pytest.mark.parametrize("omega", [8.0, -8.0])
def test_fixed_point_index_sum_on_the_sphere_is_two(slides_fixed_points, omega):
    """Lefschetz: the one-orbit map is homotopic to the identity of the sphere, so the
    indices sign det(I − DP) of its fixed points sum to χ(S²) = 2 (i = 50°, e = 0.75, the
    slides' orbit). The map preserves area: det DP = 1."""
    fps = slides_fixed_points[omega]
    assert sum(f.index for f in fps) == 2
    assert all(f.index != 0 for f in fps)
    for f in fps:
        assert abs(np.linalg.det(f.jacobian) - 1) < 1e-7


def test_slides_cases_are_classified_from_the_model():
    """Slides (i = 50°, e = 0.75): I (θ0 = 0, β0 = 51°, Ω = 8) starts 1° from an elliptic
    (stable) fixed point, k_O; II (Ω = −8) from the same point, now hyperbolic (unstable);
    III (θ0 = 37.79°, β0 = −123.55°, Ω = 8) is a fixed point of the two-orbit map, not of
    the one-orbit map: a periodic orbit of the spin plane."""
    start = normal_of_euler(0.0, math.radians(51))
    one = SpinPlaneMap(I50, 0.75, 8.0)
    fp = one.fixed_point(start)
    assert math.degrees(math.acos(fp.x @ start)) == pytest.approx(1.0, abs=1e-6)
    assert fp.classify() == "elliptic"
    minus = SpinPlaneMap(I50, 0.75, -8.0)
    assert minus.fixed_point(start).classify() == "hyperbolic"
    case3 = SLIDES_CASES["III"]                              # θ0 = 37.79°, β0 = −123.55°
    k3 = normal_of_euler(math.radians(case3.theta0_deg), math.radians(case3.beta0_deg))
    assert np.degrees(np.arccos(one(k3) @ k3)) > 30          # not one-orbit periodic
    two = SpinPlaneMap(I50, 0.75, 8.0, orbits=2)
    fp3 = two.fixed_point(k3, max_step=0.05)
    assert math.degrees(math.acos(min(1.0, fp3.x @ k3))) < 0.05
    assert fp3.classify() == "elliptic"
    for m in (one, minus, two):
        m.close()
