"""The two-bar tether's periodic solution under current against the paper's perturbation
solutions (eqs. 12-19, Appendix) and its Figs. 4 and 7.

Our periodic orbit is exact (half-period shooting with the mirror symmetry ``x(ν+π) =
P x(ν)``, Newton to 1e-13). Its ε-expansion (:func:`spintether_fmu.cosim.tether_stability.
orbit_expansion`) comes from the orbits at Chebyshev values of ε in [−0.2, 0.2]: Fourier
coefficients in ν (FFT, 64 samples) interpolated by a polynomial in ε. The s²i and c²i
parts of a printed coefficient are separated with the orbits at i = 30° and 60°
(:data:`SEPARATING_INCLINATIONS_DEG`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from .progress import Progress, quiet
from .published import (APPENDIX_TERMS, FIG4_CURRENT, FIG4_INCLINATION_DEG, FIG7_MASS_RATIO,
                        PROSEDS_PERIODIC_SOLUTION, PrintedCoefficient, paper_appendix,
                        printed_decimals, rounding_agrees, truncation_agrees)
from .stability import Flow, PeriodicOrbit, periodic_orbit
from .tether_stability import (FD_STEP, PROSEDS, PROSEDS_ROUNDED, TWO_BAR_ORDER,
                               TWO_BAR_STEP, TWO_BAR_SYMMETRY, TWO_PI, inclination_parts,
                               orbit_expansion, uniform_tether)

__all__ = ["SEPARATING_INCLINATIONS_DEG", "EXPANSION_NODES", "CHECK_NODES",
           "proseds_expansions", "CoefficientComparison", "compare_printed_coefficients",
           "misprint_reading", "ScaleCheck", "printed_scale_checks", "AppendixComparison",
           "compare_appendix", "OrbitShape", "orbit_shapes", "continued_orbit",
           "PeriodicSolutions", "periodic_solutions"]

#: The two inclinations [deg] whose orbits separate the s²i and c²i parts of a printed
#: coefficient (two equations, two unknowns)
SEPARATING_INCLINATIONS_DEG = (30, 60)
#: Chebyshev nodes of the expansion, and of the second fit whose spread is our uncertainty
EXPANSION_NODES, CHECK_NODES = 14, 12



def proseds_expansions(parameters: Mapping[str, float] = PROSEDS,
                       nodes: int = EXPANSION_NODES) -> dict:
    """ε-expansions of the exact ProSEDS orbit (ε2 = 0) at the separating inclinations.

    Parameters
    ----------
    parameters : mapping
        Two-bar parameters (default: ProSEDS with the unrounded mass ratios).
    nodes : int
        Chebyshev interpolation nodes.

    Returns
    -------
    dict
        ``{inclination [deg]: orbit_expansion result}``.
    """
    return {deg: orbit_expansion("TwoBarTether", {**parameters,
                                                  "inclination": math.radians(deg)},
                                 lambda e: {"eps1": e}, nodes=nodes)
            for deg in SEPARATING_INCLINATIONS_DEG}


@dataclass(frozen=True)
class CoefficientComparison:
    """One printed number of eqs. (12)-(15) beside ours.

    Attributes
    ----------
    term : PrintedCoefficient
    printed : float
    ours, uncertainty : float
        Our coefficient (in the term's ``scale``; a single-factor term: from the first
        separating inclination) and the spread of two fits.
    truncated, rounded : bool
        Whether the printed number is ours cut / rounded to its printed decimals (for a
        value within the uncertainty); a single-factor term must agree at every
        separating inclination.
    """

    term: PrintedCoefficient
    printed: float
    ours: float
    uncertainty: float
    truncated: bool
    rounded: bool


def compare_printed_coefficients(expansions: dict, check: dict | None = None,
                                 terms: list[PrintedCoefficient] = PROSEDS_PERIODIC_SOLUTION
                                 ) -> list[CoefficientComparison]:
    """Our ε-expansion's coefficients beside the printed ones.

    Parameters
    ----------
    expansions : dict
        :func:`proseds_expansions` result.
    check : dict, optional
        A second fit (fewer nodes); the spread is the uncertainty (zero without it).
    terms : list of PrintedCoefficient

    Returns
    -------
    list of CoefficientComparison
        One per printed number.
    """
    out = []
    for term in terms:
        args = (term.component, term.harmonic, term.kind, term.power, term.factors,
                term.scale)
        ours = inclination_parts(expansions, *args)
        other = inclination_parts(check, *args) if check else ours
        if len(term.printed) == 1:        # one number, one value from each inclination
            numbers = [(term.printed[0], list(zip(ours, other)))]
        else:
            numbers = [(p, [(v, w)]) for p, v, w in zip(term.printed, ours, other)]
        for p, values in numbers:
            d = printed_decimals(p)
            v, w = values[0]
            out.append(CoefficientComparison(
                term, p, float(v), float(abs(v - w)),
                all(truncation_agrees(a, abs(a - b), p, d) for a, b in values),
                all(rounding_agrees(a, abs(a - b), p, d) for a, b in values)))
    return out


def misprint_reading(comparison: CoefficientComparison) -> float | None:
    """The reading of a mismatched printed number with its decimal point moved by one
    place (a lost or extra digit) that ours, cut to its decimals, equals.

    Parameters
    ----------
    comparison : CoefficientComparison

    Returns
    -------
    float or None
        ``printed × 10`` or ``printed / 10`` if that agrees with ours, else None.
    """
    p, d = comparison.printed, printed_decimals(comparison.printed)
    for reading, decimals in ((p * 10, max(d - 1, 0)), (p / 10, d + 1)):
        reading = round(reading, decimals)
        if truncation_agrees(comparison.ours, comparison.uncertainty, reading, decimals):
            return reading
    return None


@dataclass(frozen=True)
class ScaleCheck:
    """Printed numbers of terms whose printed power of ten differs from the one that fits.

    Attributes
    ----------
    equation : str
    printed_scale, fitting_scale : float
    matches_printed_scale, matches_fitting_scale, numbers : int
        How many of the ``numbers`` printed numbers agree at each scale.
    """

    equation: str
    printed_scale: float
    fitting_scale: float
    matches_printed_scale: int
    matches_fitting_scale: int
    numbers: int


def printed_scale_checks(comparisons: list[CoefficientComparison]) -> list[ScaleCheck]:
    """Compare the printed numbers of terms with a ``printed_scale`` at both scales.

    Parameters
    ----------
    comparisons : list of CoefficientComparison

    Returns
    -------
    list of ScaleCheck
        One per (equation, printed scale, fitting scale).
    """
    groups: dict = {}
    for c in comparisons:
        t = c.term
        if t.printed_scale is None:
            continue
        ratio = t.scale / t.printed_scale
        ok = truncation_agrees(c.ours * ratio, c.uncertainty * ratio, c.printed,
                               printed_decimals(c.printed))
        counts = groups.setdefault((t.source.location, t.printed_scale, t.scale), [0, 0, 0])
        counts[0] += ok
        counts[1] += c.truncated
        counts[2] += 1
    return [ScaleCheck(eq, ps, fs, a, b, n) for (eq, ps, fs), (a, b, n) in groups.items()]


@dataclass(frozen=True)
class AppendixComparison:
    """An Appendix coefficient (exact formula) beside our orbit's.

    Attributes
    ----------
    name : str
        The coefficient, ``"A0"`` … ``"D2"`` (:data:`spintether_fmu.cosim.published.APPENDIX_TERMS`
        says where it stands).
    appendix : float
        Its value from the paper's Appendix formula (rad).
    ours : float
        The same coefficient of our orbit's ε-expansion (rad).
    """

    name: str
    appendix: float
    ours: float

    @property
    def relative_difference(self) -> float:
        """``ours/appendix − 1`` (dimensionless)."""
        return self.ours / self.appendix - 1


def compare_appendix(delta: float = 1.0, inclination_deg: float = 45.0
                     ) -> list[AppendixComparison]:
    """The uniform tether's ε², ε³ coefficients against the Appendix formulas A0…D2.

    Parameters
    ----------
    delta : float
        ``δ = m_T/m_B``.
    inclination_deg : float

    Returns
    -------
    list of AppendixComparison
    """
    i = math.radians(inclination_deg)
    ex = orbit_expansion("TwoBarTether", {**uniform_tether(delta), "inclination": i},
                         lambda e: {"eps1": e, "eps2": e}, order=3)
    out = []
    for name, value in paper_appendix(delta, i).items():
        c, n, k, p = APPENDIX_TERMS[name]
        out.append(AppendixComparison(name, value, float(ex[(c, n, k)][p])))
    return out


def continued_orbit(flow: Flow, current: Callable[[float], dict], eps: float,
                    steps: int = 5) -> PeriodicOrbit:
    """The periodic orbit at ``eps`` by continuation from ε = 0.

    Parameters
    ----------
    flow : Flow
        A TwoBarTether flow (its inputs are changed).
    current : callable
        ``ε ↦ inputs`` (e.g. ``{"eps1": ε}``).
    eps : float
    steps : int
        Continuation steps (secant predictor, the previous half-period Jacobian as
        Broyden's start).

    Returns
    -------
    spintether_fmu.cosim.stability.PeriodicOrbit
    """
    xs, jac = [np.zeros(flow.n)], None
    for e in np.linspace(0, eps, steps + 1)[1:]:
        flow.set(inputs=current(e))
        guess = 2 * xs[-1] - xs[-2] if len(xs) > 1 else xs[-1]
        orbit = periodic_orbit(flow, TWO_PI, guess, symmetry=TWO_BAR_SYMMETRY, jacobian=jac)
        xs.append(orbit.x0)
        jac = orbit.half_map
    return orbit


@dataclass
class OrbitShape:
    """One periodic orbit of Fig. 4 or 7 over one orbit (200 samples of ν).

    Attributes
    ----------
    inclination_deg, eps : float
    theta1_start : float
        θ1(ν = 0) [rad].
    tip_swing, articulation_swing : float
        Peak-to-peak out-of-plane excursion of the tip B and the articulation T, per L.
    theta1_mean, theta1_range : float
        Mean and peak-to-peak of θ1 [rad].
    theta2_max, phi1_max, phi2_max : float
        Largest |θ2|, |φ1|, |φ2| [rad].
    projection : numpy.ndarray
        Columns T_y, T_z, B_y, B_z (local horizontal plane, per L).
    """

    inclination_deg: float
    eps: float
    theta1_start: float
    tip_swing: float
    articulation_swing: float
    theta1_mean: float
    theta1_range: float
    theta2_max: float
    phi1_max: float
    phi2_max: float
    projection: np.ndarray = field(repr=False)


_SHAPE_OUTPUTS = ["T_y", "T_z", "B_y", "B_z", "theta1", "theta2", "phi1", "phi2"]


def orbit_shapes(parameters: Mapping[str, float], current: Callable[[float], dict],
                 cases: list[tuple[float, float]], steps: int = 5,
                 progress: Progress | None = None) -> list[OrbitShape]:
    """The periodic orbits of ``cases`` (inclination [deg], ε), projected on the local
    horizontal plane.

    Parameters
    ----------
    parameters : mapping
        Two-bar parameters.
    current : callable
        ``ε ↦ inputs``.
    cases : list of (float, float)
    steps : int
        Continuation steps from ε = 0.
    progress : callable, optional

    Returns
    -------
    list of OrbitShape
    """
    out = []
    for deg, e in cases:
        if progress:
            progress(f"orbit i = {deg}°, ε = {e}")
        flow = Flow("TwoBarTether", {**parameters, "inclination": math.radians(deg)},
                    current(0.0), fixed_step=TWO_BAR_STEP, order=TWO_BAR_ORDER,
                    fd_step=FD_STEP)
        try:
            orbit = continued_orbit(flow, current, e, steps=steps)
            v = flow.trajectory(orbit.x0, np.linspace(0, TWO_PI, 200), _SHAPE_OUTPUTS)
        finally:
            flow.close()
        out.append(OrbitShape(deg, e, float(orbit.x0[0]), float(np.ptp(v[:, 2])),
                              float(np.ptp(v[:, 0])), float(np.mean(v[:, 4])),
                              float(np.ptp(v[:, 4])), float(np.max(np.abs(v[:, 5]))),
                              float(np.max(np.abs(v[:, 6]))), float(np.max(np.abs(v[:, 7]))),
                              v[:, :4]))
    return out


@dataclass
class PeriodicSolutions:
    """Section 2 of the reproduction report.

    Attributes
    ----------
    coefficients : list of CoefficientComparison
        Eqs. (12)-(15) with the unrounded ProSEDS mass ratios.
    coefficients_rounded : list of CoefficientComparison
        The same with the paper's rounded δ1, δ2 (single fit: no uncertainty).
    scale_checks : list of ScaleCheck
    appendix : list of AppendixComparison
    appendix_case : (float, float)
        (δ, i [deg]) of the Appendix comparison.
    proseds_shapes, uniform_shapes : list of OrbitShape
        Figs. 4 and 7: the inclination cases (at ε = 0.5), then the current cases (at
        i = 45°).
    inclination_cases, current_cases : list of (float, float)
    wall_seconds : dict
        Timed sub-steps.
    """

    coefficients: list[CoefficientComparison]
    coefficients_rounded: list[CoefficientComparison]
    scale_checks: list[ScaleCheck]
    appendix: list[AppendixComparison]
    appendix_case: tuple[float, float]
    proseds_shapes: list[OrbitShape]
    uniform_shapes: list[OrbitShape]
    inclination_cases: list[tuple[float, float]]
    current_cases: list[tuple[float, float]]
    wall_seconds: dict[str, float]


def periodic_solutions(full: bool = False, progress: Progress | None = None
                       ) -> PeriodicSolutions:
    """The comparisons of section 2: printed ProSEDS coefficients, Appendix formulas, and
    the orbits of Figs. 4 and 7.

    Parameters
    ----------
    full : bool
        Figs. 4 and 7 at five inclinations and four currents with five continuation
        steps (else three, two and three).
    progress : callable, optional

    Returns
    -------
    PeriodicSolutions
    """
    step = progress or quiet
    times = {}
    t = time.perf_counter()
    step("ProSEDS ε-expansion")
    ex, check = (proseds_expansions(PROSEDS, nodes) for nodes in (EXPANSION_NODES, CHECK_NODES))
    times[f"ProSEDS ε-expansion (2 inclinations × ({EXPANSION_NODES} + {CHECK_NODES}) "
          "orbits)"] = time.perf_counter() - t
    coefficients = compare_printed_coefficients(ex, check)
    step("ProSEDS ε-expansion, rounded mass ratios")
    rounded = compare_printed_coefficients(proseds_expansions(PROSEDS_ROUNDED, CHECK_NODES))
    step("Appendix")
    appendix_case = (1.0, 45.0)
    appendix = compare_appendix(*appendix_case)
    e0, i0 = FIG4_CURRENT.value, FIG4_INCLINATION_DEG.value
    incs = (15, 30, 45, 60, 75) if full else (15, 45, 75)
    epss = (0.1, 0.3, 0.5, 0.7) if full else (0.1, 0.5)
    inc_cases = [(i, e0) for i in incs]
    cur_cases = [(i0, e) for e in epss]
    steps = 5 if full else 3
    shapes = [orbit_shapes(params, current, inc_cases + cur_cases, steps, step)
              for params, current in ((PROSEDS, lambda e: {"eps1": e}),
                                      (uniform_tether(FIG7_MASS_RATIO.value),
                                       lambda e: {"eps1": e, "eps2": e}))]
    return PeriodicSolutions(coefficients, rounded, printed_scale_checks(coefficients),
                             appendix, appendix_case, shapes[0], shapes[1], inc_cases,
                             cur_cases, times)
