"""The spin plane of a spinning tether in the averaged (fast-spin) model: its equilibria
and periodic motions as fixed points of the one-orbit map
(:class:`spintether_fmu.cosim.tether_stability.SpinPlaneMap`), the slides' three cases
classified from the model, and how far the full model follows the averaged one there.

Angles are the 3-1-3 angles (θ, β) of the spin-plane normal ``k_B = (sin θ sin β,
−cos θ sin β, cos β)``; (θ, β) and (θ + 180°, −β) are the same normal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .progress import Progress, quiet
from .published import SLIDES_CASES, SPIN_PLANE_ORBIT, SlidesCase
from .stability import Flow, equilibrium
from .tether_stability import (TWO_PI, SpinPlaneMap, euler_of_normal, normal_of_euler,
                               orbit_normal)

__all__ = ["equivalent_angles", "orbit_normal_residuals", "CircularMultipliers",
           "circular_orbit_multipliers", "MapFixedPoint", "map_fixed_points",
           "CaseClassification", "classify_slides_case", "FastSpinCheck", "fast_spin_check",
           "SpinPlaneStudy", "spin_plane_study"]

KB = ("kB_x", "kB_y", "kB_z")


def equivalent_angles(theta_deg: float, beta_deg: float) -> tuple[float, float]:
    """The other (θ, β) of the same spin-plane normal: (θ ± 180°, −β), θ in (−180°, 180°].

    Parameters
    ----------
    theta_deg, beta_deg : float

    Returns
    -------
    (float, float)
    """
    theta = theta_deg + 180.0 if theta_deg <= 0 else theta_deg - 180.0
    return theta, -beta_deg


def orbit_normal_residuals(inclination: float, eccentricities=(0.0, 0.3, 0.75),
                           spin_rate: float = 8.0) -> list[tuple[float, float]]:
    """Newton from ``±k_O`` at six true anomalies: the largest residual or displacement.

    ``±k_O`` are equilibria of the averaged model for any eccentricity
    (``k_B·i_O = 0`` for all ν makes ``dk_B/dν = 0``).

    Parameters
    ----------
    inclination : float
        [rad].
    eccentricities : sequence of float
    spin_rate : float
        Ω.

    Returns
    -------
    list of (float, float)
        (e, largest |f| or |k − k_O|).
    """
    out = []
    for e in eccentricities:
        worst = 0.0
        for sign in (1, -1):
            for nu in np.linspace(0, TWO_PI, 7)[:-1]:
                eq = equilibrium("SpinPlaneAveraged", [*(sign * orbit_normal(inclination)),
                                                       spin_rate],
                                 t=float(nu), parameters={"inclination": inclination,
                                                          "eccentricity": e})
                worst = max(worst, eq.residual, float(np.max(np.abs(
                    eq.x[:3] - sign * orbit_normal(inclination)))))
        out.append((e, worst))
    return out


@dataclass(frozen=True)
class CircularMultipliers:
    """The one-orbit map's multipliers at ±k_O on a circular orbit.

    Attributes
    ----------
    sign : int
        +1 for +k_O, −1 for −k_O.
    frequency : float
        ``sqrt(1 ± 3/(2Ω))``: the linearized motion about ±k_O turns by
        ``2π·frequency`` per orbit.
    multipliers : numpy.ndarray
        Ours, sorted.
    difference : float
        Largest distance from ``exp(±2πi·frequency)``.
    """

    sign: int
    frequency: float
    multipliers: np.ndarray
    difference: float


def circular_orbit_multipliers(inclination: float, spin_rate: float = 8.0
                               ) -> list[CircularMultipliers]:
    """Multipliers at ±k_O on a circular orbit against ``exp(±2πi sqrt(1 ± 3/(2Ω)))``.

    Parameters
    ----------
    inclination : float
        [rad].
    spin_rate : float
        Ω.

    Returns
    -------
    list of CircularMultipliers
    """
    m0 = SpinPlaneMap(inclination, 0.0, spin_rate)
    out = []
    try:
        for sign in (1, -1):
            fp = m0.fixed_point(sign * orbit_normal(inclination))
            w = math.sqrt(1 + sign * 3 / (2 * spin_rate))
            lam = np.sort_complex(fp.multipliers)
            expected = np.sort_complex(np.exp(np.array([2j, -2j]) * np.pi * w))
            out.append(CircularMultipliers(sign, w, lam,
                                           float(np.max(np.abs(lam - expected)))))
    finally:
        m0.close()
    return out


@dataclass(frozen=True)
class MapFixedPoint:
    """A fixed point of the one-orbit map.

    Attributes
    ----------
    theta_deg, beta_deg : float
    kind : str
        "elliptic", "hyperbolic", … (:meth:`spintether_fmu.cosim.stability.FixedPoint.
        classify`).
    multipliers : numpy.ndarray
    index : int
        Lefschetz index sign det(I − DP).
    """

    theta_deg: float
    beta_deg: float
    kind: str
    multipliers: np.ndarray
    index: int


def _fixed_point_row(fp) -> MapFixedPoint:
    th, be = euler_of_normal(fp.x)
    return MapFixedPoint(math.degrees(th), math.degrees(be), fp.classify(), fp.multipliers,
                         fp.index)


def map_fixed_points(inclination: float, eccentricity: float, spin_rate: float,
                     starts: int = 30) -> list[MapFixedPoint]:
    """The fixed points Newton finds from ``starts`` points spread on the sphere plus ±k_O.

    Parameters
    ----------
    inclination : float
        [rad].
    eccentricity : float
    spin_rate : float
    starts : int

    Returns
    -------
    list of MapFixedPoint
    """
    m = SpinPlaneMap(inclination, eccentricity, spin_rate)
    try:
        return [_fixed_point_row(fp) for fp in m.fixed_points(starts=starts)]
    finally:
        m.close()


@dataclass(frozen=True)
class CaseClassification:
    """A slides case classified by the nearest fixed point of the one- or two-orbit map.

    Attributes
    ----------
    name : str
    case : SlidesCase
    orbits : int or None
        1 or 2: the map with a fixed point within 5° of the start; None if neither has.
    fixed_point : MapFixedPoint or None
    distance_deg : float
        From the start to the fixed point.
    image : (float, float) or None
        For a fixed point of the two-orbit map: (θ, β) [deg] of its image under the
        one-orbit map (the other point of the period-two orbit).
    """

    name: str
    case: SlidesCase
    orbits: int | None
    fixed_point: MapFixedPoint | None
    distance_deg: float
    image: tuple[float, float] | None


def classify_slides_case(name: str, inclination: float, eccentricity: float,
                         case: SlidesCase) -> CaseClassification:
    """Newton (steps ≤ 0.05) from the case's start on the one-orbit map, then the two-orbit
    map; a fixed point counts if it lies within 5° of the start.

    Parameters
    ----------
    name : str
    inclination : float
        [rad].
    eccentricity : float
    case : SlidesCase

    Returns
    -------
    CaseClassification
    """
    k0 = normal_of_euler(math.radians(case.theta0_deg), math.radians(case.beta0_deg))
    for orbits in (1, 2):
        m = SpinPlaneMap(inclination, eccentricity, case.spin_rate, orbits=orbits)
        try:
            fp = m.fixed_point(k0, max_step=0.05)
        finally:
            m.close()
        if fp is None:
            continue
        dist = math.degrees(math.acos(min(1.0, float(fp.x @ k0))))
        if dist >= 5:
            continue
        image = None
        if orbits == 2:
            m1 = SpinPlaneMap(inclination, eccentricity, case.spin_rate)
            try:
                image = tuple(math.degrees(a) for a in euler_of_normal(m1(fp.x)))
            finally:
                m1.close()
        return CaseClassification(name, case, orbits, _fixed_point_row(fp), dist, image)
    return CaseClassification(name, case, None, None, float("nan"), None)


@dataclass(frozen=True)
class FastSpinCheck:
    """How well the averaged model stands for the full one at a slides case.

    Attributes
    ----------
    spin_rate, eccentricity : float
    ratio_at_perigee : float
        ``Ω²/K(0)``, the smallest fast-spin ratio along the orbit (the averaging needs it
        ≫ 1).
    orbits : int
    max_angle_deg : float
        Largest angle between the full and the averaged model's spin-plane normals at the
        perigee and apogee passes over ``orbits`` orbits, both started alike at perigee.
    """

    spin_rate: float
    eccentricity: float
    ratio_at_perigee: float
    orbits: int
    max_angle_deg: float


def fast_spin_check(inclination: float, eccentricity: float, case: SlidesCase,
                    orbits: int = 20) -> FastSpinCheck:
    """Run SpinningTether (full model, spin phase 0) and SpinPlaneAveraged from the case's
    start and compare their spin-plane normals.

    Parameters
    ----------
    inclination : float
        [rad].
    eccentricity : float
    case : SlidesCase
    orbits : int

    Returns
    -------
    FastSpinCheck
    """
    from ..spinning import fast_spin_ratio_at_perigee

    start = [math.radians(case.theta0_deg), math.radians(case.beta0_deg)]
    times = np.pi * np.arange(2 * orbits + 1)
    params = {"inclination": inclination, "eccentricity": eccentricity,
              "spin_rate0": case.spin_rate}
    normals = []
    for model, extra, inputs in (("SpinPlaneAveraged", {}, {"current": 0.0}),
                                 ("SpinningTether", {"phi0": 0.0}, {})):
        flow = Flow(model, {**params, **extra}, inputs, start=("theta0", "beta0"),
                    observe=KB, tolerance=1e-10)
        try:
            normals.append(flow.trajectory(start, times, KB))
        finally:
            flow.close()
    cos = np.clip(np.sum(normals[0] * normals[1], axis=1)
                  / np.linalg.norm(normals[0], axis=1) / np.linalg.norm(normals[1], axis=1),
                  -1, 1)
    return FastSpinCheck(case.spin_rate, eccentricity,
                         fast_spin_ratio_at_perigee(case.spin_rate, eccentricity), orbits,
                         float(np.degrees(np.max(np.arccos(cos)))))


@dataclass
class SpinPlaneStudy:
    """Section 6 of the reproduction report.

    Attributes
    ----------
    inclination_deg, eccentricity : float
        The slides' orbit.
    normal_residuals : list of (float, float)
    circular : list of CircularMultipliers
    fixed_points : dict
        ``{Ω: list of MapFixedPoint}`` at the slides' orbit.
    starts : int
    cases : list of CaseClassification
    fast_spin : FastSpinCheck
        At case I.
    """

    inclination_deg: float
    eccentricity: float
    normal_residuals: list
    circular: list[CircularMultipliers]
    fixed_points: dict
    starts: int
    cases: list[CaseClassification]
    fast_spin: FastSpinCheck


def spin_plane_study(full: bool = False, progress: Progress | None = None
                     ) -> SpinPlaneStudy:
    """The averaged model at the slides' orbit (i = 50°, e = 0.75).

    Parameters
    ----------
    full : bool
        Newton from 60 points on the sphere (else 30).
    progress : callable, optional

    Returns
    -------
    SpinPlaneStudy
    """
    step = progress or quiet
    deg, e = SPIN_PLANE_ORBIT.values
    i = math.radians(deg)
    step("orbit-normal equilibria")
    residuals = orbit_normal_residuals(i)
    circular = circular_orbit_multipliers(i)
    starts = 60 if full else 30
    fixed = {}
    for spin in (8.0, -8.0):
        step(f"fixed points, Ω = {spin:+g}")
        fixed[spin] = map_fixed_points(i, e, spin, starts)
    cases = []
    for name, case in SLIDES_CASES.items():
        step(f"slides case {name}")
        cases.append(classify_slides_case(name, i, e, case))
    step("full model against the averaged one")
    check = fast_spin_check(i, e, SLIDES_CASES["I"])
    return SpinPlaneStudy(deg, e, residuals, circular, fixed, starts, cases, check)
