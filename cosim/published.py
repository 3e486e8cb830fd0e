"""The published numbers and statements our results are compared with, each with its source.

Three sources (``DOCUMENTS``): the two-bar paper (Peláez et al., "Two-Bar Model for the
Dynamics and Stability of Electrodynamic Tethers"), the UC3M slides on the spin-plane
dynamics of spinning electrodynamic tethers, and the MS thesis on the tethered satellite
formation about the Likins-Pringle equilibrium. Every number the reproduction report or a
test compares with a source is transcribed here once, as printed, with the equation,
figure or passage it comes from and the line of the project's OCR'd text of that document
(``Source.line``). The report and the tests read them from here.

Besides numbers: the paper's Appendix formulas (:func:`paper_appendix`), the first-order
terms of its uniform-tether solution (:func:`uniform_first_order`), its closed-form
frequency of the uniform tether (:func:`uniform_lateral_frequency`), the one-bar
multipliers it quotes from its Ref. 8 (:func:`one_bar_sigma`), and the statements
(:class:`Claim`) our findings are checked against. :func:`printed_decimals`,
:func:`truncation_agrees` and :func:`rounding_agrees` compare a computed value with a
printed one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

__all__ = [
    "DOCUMENTS", "Source", "Published", "Claim", "PrintedCoefficient",
    "UNIFORM_FREQUENCY_SOURCE", "UNIFORM_SOLUTION_SOURCE", "APPENDIX_SOURCE", "ONE_BAR_SOURCE",
    "PROSEDS_MASS_RATIOS", "PROSEDS_LATERAL_FREQUENCIES", "PROSEDS_CRITICAL",
    "FIG2A_MASS_RATIOS", "FIG2A_CRITICAL", "RIGID_LIBRATION_FREQUENCIES",
    "uniform_lateral_frequency", "PROSEDS_PERIODIC_SOLUTION", "APPENDIX_TERMS",
    "paper_appendix", "uniform_first_order", "one_bar_sigma", "PERIODIC_SOLUTION_RANGE",
    "PROSEDS_UNSTABLE_PAIRS", "HEAVY_TETHER_BIFURCATIONS", "FIG4_CURRENT",
    "FIG4_INCLINATION_DEG", "FIG7_MASS_RATIO", "FIG9_INCLINATION_DEG", "FIG10_MASS_RATIO",
    "CLAIMS", "SPIN_PLANE_ORBIT", "SlidesCase", "SLIDES_CASES",
    "FORMATION_HALF_CONE_ANGLE_DEG", "FORMATION_INERTIAS_KG_KM2", "FORMATION_INERTIA_RATIO",
    "FORMATION_MINIMUM_SPIN_RATIO", "FORMATION_HALF_CONE_CRITERION_DEG",
    "FORMATION_MAP_SIZE_RATIOS", "printed_decimals", "truncation_agrees",
    "rounding_agrees",
]

#: short name -> full reference of the three sources
DOCUMENTS = {
    "paper": "Peláez et al., \"Two-Bar Model for the Dynamics and Stability of "
             "Electrodynamic Tethers\"",
    "slides": "J. Simón Aznar (supervisors G. Sánchez Arriaga, B. Vatankhahghadim), "
              "\"Dynamics and Control of Spinning ElectroDynamic Tethers Applied to Space "
              "Sustainability\", UC3M slides",
    "thesis": "MS thesis on a tethered satellite formation about the Likins-Pringle "
              "relative equilibrium",
}


@dataclass(frozen=True)
class Source:
    """Where a published number or statement stands.

    Attributes
    ----------
    document : str
        Key of :data:`DOCUMENTS`: "paper", "slides" or "thesis".
    location : str
        Equation, figure, table or passage, as a reader of the document finds it.
    line : int
        First line of the passage in the project's OCR'd text of the document.
    """

    document: str
    location: str
    line: int

    def cite(self) -> str:
        """The citation of the passage in the report's style.

        Returns
        -------
        str
            The document's short name and the location, e.g. ``"paper, eq. (12)"``.

        Examples
        --------
        >>> from spintether_fmu.cosim.published import Source
        >>> Source("paper", "eq. (12)", 307).cite()
        'paper, eq. (12)'
        """
        return f"{self.document}, {self.location}"


@dataclass(frozen=True)
class Published:
    """A number (or a tuple of numbers) as printed in a source.

    Attributes
    ----------
    value : float or tuple of float
        The number(s) as printed (the digits of the float are the printed digits).
    source : Source
    meaning : str
        What the number is, in the source's notation.
    """

    value: float | tuple[float, ...]
    source: Source
    meaning: str

    @property
    def values(self) -> tuple[float, ...]:
        """The value(s) as a tuple."""
        return self.value if isinstance(self.value, tuple) else (self.value,)

    def printed(self) -> str:
        """The number(s) as printed.

        Returns
        -------
        str
            Comma separated, each number's shortest repr (its printed digits).

        Examples
        --------
        >>> from spintether_fmu.cosim.published import PROSEDS_LATERAL_FREQUENCIES
        >>> PROSEDS_LATERAL_FREQUENCIES.printed()
        '8.81, 8.87'
        """
        return ", ".join(str(v) for v in self.values)


@dataclass(frozen=True)
class Claim:
    """A statement of a source that a finding of ours confirms or contradicts.

    Attributes
    ----------
    statement : str
        The source's statement, paraphrased closely.
    source : Source
    """

    statement: str
    source: Source


def _paper(location: str, line: int) -> Source:
    return Source("paper", location, line)


# ---- two-bar paper: free oscillations (eqs. 9-10, Fig. 2) -------------------------------

#: ProSEDS mass ratios as the paper prints them (δ1 ≃ 0.49, δ2 ≃ 0.098; Λ = 1/3)
PROSEDS_MASS_RATIOS = Published((0.49, 0.098), _paper("ProSEDS example after eq. (10)", 272),
                                "δ1, δ2 of ProSEDS (rounded)")
#: ProSEDS lateral frequencies ω2, ω4 as printed (per orbital rate)
PROSEDS_LATERAL_FREQUENCIES = Published(
    (8.81, 8.87), _paper("ProSEDS example after eq. (10)", 274),
    "ω2, ω4 of ProSEDS (per orbital rate)")
#: ProSEDS critical values Λ*, ω2*, ω4* as printed (the Λ where ω2 and ω4 come closest)
PROSEDS_CRITICAL = Published(
    (0.475, 8.437, 8.496), _paper("ProSEDS example after eq. (10)", 276),
    "Λ*, ω2*, ω4* of ProSEDS")
#: the mass ratios δ1, δ2 of the paper's Fig. 2a
FIG2A_MASS_RATIOS = Published((0.1, 0.5), _paper("Fig. 2a", 257), "δ1, δ2 of Fig. 2a")
#: Λ*, ω2*, ω4* of Fig. 2a as printed
FIG2A_CRITICAL = Published((0.466, 9.42, 9.47), _paper("text after eq. (10), Fig. 2a", 270),
                           "Λ*, ω2*, ω4* of Fig. 2a")
#: the rigid tether's libration frequencies √3 (in plane) and 2 (out of plane), per
#: orbital rate (paper, eq. 9)
RIGID_LIBRATION_FREQUENCIES = Published(
    (math.sqrt(3.0), 2.0), _paper("eq. (9) and the text after it", 251),
    "in-plane and out-of-plane libration frequencies √3, 2")
#: where the paper gives the uniform tether's closed-form ω2
#: (:func:`uniform_lateral_frequency`)
UNIFORM_FREQUENCY_SOURCE = _paper("uniform tether, formula after Fig. 2", 280)


def uniform_lateral_frequency(delta: float) -> float:
    """Paper, formula after Fig. 2: ``ω2`` of the uniform tether.

    Parameters
    ----------
    delta : float
        ``δ = m_T/m_B``, tether over end mass.

    Returns
    -------
    float
        ``sqrt(3 (5δ + 24)(11δ + 24) / (δ (7δ + 48)))``, per orbital rate.
    """
    return math.sqrt(3 * (5 * delta + 24) * (11 * delta + 24) / (delta * (7 * delta + 48)))


# ---- two-bar paper: the ProSEDS periodic solution, eqs. (12)-(15) -----------------------

class PrintedCoefficient(NamedTuple):
    """A printed coefficient group of eqs. (12)-(15) (ProSEDS periodic solution).

    The coefficient of ``ε^power`` in harmonic ``harmonic`` (``kind`` "cos"/"sin") of
    ``component`` is ``scale · Σ_k printed_k cos^p_k i sin^q_k i`` with ``factors =
    [(p_k, q_k)]``. ``printed_scale`` is the power of ten the equation prints where it
    differs from ``scale`` (the θ2 ε⁴ bracket: printed 10⁻³ · 10⁻³, the numbers fit
    10⁻⁵ · 10⁻³); the report tests both.

    Attributes
    ----------
    label : str
        The group in the report's words, e.g. ``"θ1: ε ci"``.
    component : str
        The FMU state: ``theta1``, ``phi1``, ``theta2`` or ``phi2``.
    harmonic : int
        ``n`` of ``cos nν``/``sin nν`` (0: the constant term).
    kind : str
        "cos" or "sin".
    power : int
        The power of ``ε``.
    factors : tuple of (int, int)
        The exponents ``(p_k, q_k)`` of ``cos i`` and ``sin i`` of each term.
    printed : tuple of float
        The printed numbers ``printed_k``, one per factor.
    scale : float
        The power of ten the printed numbers are in units of (rad).
    source : Source
        The equation and line.
    printed_scale : float, optional
        The power of ten as the equation prints it, where it differs from ``scale``.
    """

    label: str
    component: str
    harmonic: int
    kind: str
    power: int
    factors: tuple[tuple[int, int], ...]
    printed: tuple[float, ...]
    scale: float
    source: Source
    printed_scale: float | None = None


def _term(label, component, harmonic, kind, power, factors, printed, scale, equation, line,
          printed_scale=None) -> PrintedCoefficient:
    return PrintedCoefficient(label, component, harmonic, kind, power, tuple(factors),
                              tuple(printed), scale, _paper(f"eq. ({equation})", line),
                              printed_scale)


#: Paper eqs. (12)-(15), ProSEDS (ε2 = 0), as printed.
PROSEDS_PERIODIC_SOLUTION = [
    _term("θ1: ε ci", "theta1", 0, "cos", 1, [(1, 0)], [-11867], 1e-5, 12, 307),
    _term("θ1: ε² s²i sin2ν", "theta1", 2, "sin", 2, [(0, 2)], [996.8], 1e-5, 12, 307),
    _term("θ1: ε³ s²i ci", "theta1", 0, "cos", 3, [(1, 2), (3, 0)], [276.8, -5.92], 1e-5,
          12, 307),
    _term("θ1: ε³ s²i ci cos2ν", "theta1", 2, "cos", 3, [(1, 2)], [371.8], 1e-5, 12, 307),
    _term("θ1: ε⁴ sin2ν (s⁴i, c²i s²i)", "theta1", 2, "sin", 4, [(0, 4), (2, 2)],
          [-9.381, -50.64], 1e-5, 12, 307),
    _term("θ1: ε⁴ s⁴i sin4ν", "theta1", 4, "sin", 4, [(0, 4)], [26.05], 1e-5, 12, 307),
    _term("φ1: ε si cosν", "phi1", 1, "cos", 1, [(0, 1)], [11867], 1e-5, 13, 310),
    _term("φ1: ε² ci si sinν", "phi1", 1, "sin", 2, [(1, 1)], [-2816], 1e-5, 13, 310),
    _term("φ1: ε³ cosν (s³i, c²i si)", "phi1", 1, "cos", 3, [(0, 3), (2, 1)], [20.0, 31.38],
          1e-5, 13, 310),
    _term("φ1: ε³ s³i cos3ν", "phi1", 3, "cos", 3, [(0, 3)], [-123.1], 1e-5, 13, 310),
    _term("φ1: ε⁴ sinν (ci s³i, c³i si)", "phi1", 1, "sin", 4, [(1, 3), (3, 1)],
          [19.83, -34.73], 1e-5, 13, 310),
    _term("φ1: ε⁴ ci s³i sin3ν", "phi1", 3, "sin", 4, [(1, 3)], [54.2], 1e-5, 13, 310),
    _term("θ2: ε² s²i sin2ν (×1e-3)", "theta2", 2, "sin", 2, [(0, 2)], [25.0], 1e-3, 14, 312),
    _term("θ2: ε³ ci s²i cos2ν (×1e-3)", "theta2", 2, "cos", 3, [(1, 2)], [4.97], 1e-3, 14,
          312),
    _term("θ2: ε⁴ sin2ν (c²i s²i, s⁴i) (×1e-8)", "theta2", 2, "sin", 4, [(2, 2), (0, 4)],
          [1126, 964.1], 1e-8, 14, 312, printed_scale=1e-6),
    _term("θ2: ε⁴ s⁴i sin4ν (×1e-8)", "theta2", 4, "sin", 4, [(0, 4)], [-19872], 1e-8, 14,
          312, printed_scale=1e-6),
    _term("φ2: ε³ s³i cos3ν (×1e-3)", "phi2", 3, "cos", 3, [(0, 3)], [1.521], 1e-3, 15, 314),
    _term("φ2: ε⁴ ci s³i sin3ν (×1e-3)", "phi2", 3, "sin", 4, [(1, 3)], [-0.6915], 1e-3, 15,
          314),
]


# ---- two-bar paper: the uniform tether's periodic solution, eqs. (16)-(19), Appendix -----

#: Where each Appendix coefficient stands in the uniform tether's periodic solution
#: (eqs. 16-19): (component, harmonic, cos|sin, power of ε).
APPENDIX_TERMS = dict(A0=("theta1", 2, "sin", 2), A1=("theta1", 0, "cos", 3),
                      A2=("theta1", 2, "cos", 3), B0=("phi1", 1, "sin", 2),
                      B1=("phi1", 1, "cos", 3), B2=("phi1", 3, "cos", 3),
                      C0=("theta2", 2, "sin", 2), C1=("theta2", 0, "cos", 3),
                      C2=("theta2", 2, "cos", 3), D0=("phi2", 1, "sin", 2),
                      D1=("phi2", 1, "cos", 3), D2=("phi2", 3, "cos", 3))
#: where the paper's Appendix prints the coefficients A0…D2 (:func:`paper_appendix`)
APPENDIX_SOURCE = _paper("Appendix (coefficients of eqs. 16-19)", 526)
#: where the paper gives the uniform tether's periodic solution (eqs. 16-19;
#: :func:`uniform_first_order`)
UNIFORM_SOLUTION_SOURCE = _paper("eqs. (16)-(19)", 395)


def uniform_first_order(delta: float, inclination: float) -> dict:
    """Paper eqs. (16)-(19): the ε¹ terms of the uniform tether's periodic solution.

    Parameters
    ----------
    delta : float
        ``δ = m_T/m_B``.
    inclination : float
        Orbit inclination ``i`` [rad].

    Returns
    -------
    dict
        ``{(component, harmonic, cos|sin): coefficient of ε}``: θ1 and θ2 constant
        terms, φ1 and φ2 ``cos ν`` terms.
    """
    ci, si = math.cos(inclination), math.sin(inclination)
    bar1 = 4 * (delta + 3) / (11 * delta + 24)
    bar2 = 4 / 3 * (delta + 3) / (5 * delta + 24)
    return {("theta1", 0, "cos"): -bar1 * ci, ("phi1", 1, "cos"): bar1 * si,
            ("theta2", 0, "cos"): -bar2 * ci, ("phi2", 1, "cos"): bar2 * si}


def paper_appendix(d: float, i: float) -> dict:
    """Paper, Appendix: the coefficients A0…D2 of the uniform tether's second- and
    third-order periodic solution (eqs. 16-19), as printed.

    Parameters
    ----------
    d : float
        ``δ = m_T/m_B``.
    i : float
        Orbit inclination [rad].

    Returns
    -------
    dict
        ``{"A0": value, …, "D2": value}``; :data:`APPENDIX_TERMS` says where each stands.
    """
    ci, si = math.cos(i), math.sin(i)
    s2, s3, ct2 = si**2, si**3, (ci / si) ** 2
    P137, P109 = 137 * d**2 + 960 * d + 1728, 109 * d**2 + 768 * d + 1728
    a5, a11, d3 = 5 * d + 24, 11 * d + 24, d + 3
    poly = lambda *c: sum(k * d**j for j, k in enumerate(reversed(c)))  # noqa: E731
    return dict(
        A0=64 / 3 * poly(1511, 13872, 41760, 41472) * d3**2 / (a5 * a11**2 * P137) * s2,
        B0=-32 / 9 * (37 * d + 120) * d3**2 / (a5 * a11**2) * ci * si,
        C0=64 / 9 * poly(2317, 29400, 122400, 165888) * d3**2 / (a5**2 * a11 * P137) * s2,
        D0=-32 / 9 * d3**2 / a5**2 * ci * si,
        A1=-32 / 27 * ci * s2 * d3**3 / (a5**2 * a11**4) * (
            (8612 * ct2 - 12007) * d**3 - (79272 - 88992 * ct2) * d**2
            - (179712 - 266112 * ct2) * d + 221184 * ct2 - 152064),
        A2=32 / 9 * ci * s2 * d3**3 * poly(2227927, 39149688, 271889856, 933064704,
                                           1581907968, 1059028992) / (P137 * a5**3 * a11**3),
        B1=32 / 27 * s3 * d3**3 / (P137 * a5**2 * a11**4) * (
            (3536950 + 840769 * ct2) * d**5 + (14088504 * ct2 + 61305888) * d**4
            + (409167072 + 89586432 * ct2) * d**3 + (267604992 * ct2 + 1309754880) * d**2
            + (364621824 * ct2 + 2005420032) * d + 167215104 * ct2 + 1170505728),
        B2=64 / 15 * s3 * d3**3 / (P109 * P137 * a5**3 * a11**3) * poly(
            62302171, 1436038464, 13860763824, 72461809152, 221103820800, 392932933632,
            375819927552, 149060321280),
        C1=-32 / 81 * ci * s2 * d3**3 / (a11**2 * a5**4) * (
            (3356 * ct2 - 4977) * d**3 + (40608 * ct2 - 40680) * d**2
            + (162432 * ct2 - 89856) * d + 221184 * ct2 - 41472),
        C2=32 / 27 * ci * s2 * d3**3 * poly(6545537, 112897464, 760497984, 2494844928,
                                            3979984896, 2460450816) / (P137 * a5**3 * a11**3),
        D1=32 / 27 * s3 * d3**3 / (P137 * a11**2 * a5**4) * (
            (541798 + 125629 * ct2) * d**5 + (2481576 * ct2 + 10882848) * d**4
            + (19512576 * ct2 + 85685472) * d**3 + (329937408 + 76667904 * ct2) * d**2
            + (619923456 + 150958080 * ct2) * d + 119439360 * ct2 + 453869568),
        D2=64 / 405 * s3 * d3**3 / (P109 * P137 * a5**3 * a11**3) * poly(
            3039872257, 84514957728, 989147994768, 6309146294784, 23649621995520,
            52023154950144, 62123325456384, 31061877719040),
    )


# ---- two-bar paper: Floquet multipliers (Figs. 5-10) ------------------------------------

#: where the paper quotes the one-bar multipliers of its Ref. 8 (:func:`one_bar_sigma`)
ONE_BAR_SOURCE = _paper("one-bar multipliers of its Ref. 8, after Fig. 5", 343)


def one_bar_sigma(inclination: float) -> float:
    """The one-bar model's ``σ = (|λ| − 1)/ε³ → ±(π/9) cos i sin² i`` (paper, quoting its
    Ref. 8): ``|λ1,2| = 1 + (π/9) ci s²i ε³``, ``|λ3,4| = 1 − (π/9) ci s²i ε³``.

    Parameters
    ----------
    inclination : float
        Orbit inclination [rad].

    Returns
    -------
    float
        ``(π/9) cos i sin² i``, the unstable pair's σ.
    """
    return math.pi / 9 * math.cos(inclination) * math.sin(inclination) ** 2


#: the largest ε1 sin i of the paper's Floquet computations (the range of its ε⁵
#: expansion of the periodic solution)
PERIODIC_SOLUTION_RANGE = Published(
    0.6, _paper("text before Fig. 6; 'Our numerical calculation process…'", 355),
    "largest ε1 sin i of the Floquet computations (the ε⁵ expansion's range)")
#: the number of multiplier pairs with |λ| > 1 for ProSEDS at every ε1 and i (Fig. 5a)
PROSEDS_UNSTABLE_PAIRS = Published(
    2, _paper("Fig. 5a text ('Two pairs always have |λ| > 1') and summary", 322),
    "number of multiplier pairs with |λ| > 1, ProSEDS, every ε1 and i")
#: (δ, i_min [deg], i_max [deg]) = (1.2, 10, 20): above this δ, at inclinations in
#: [10°, 20°], pairs bifurcate into real multipliers at low current (text before Fig. 8)
HEAVY_TETHER_BIFURCATIONS = Published(
    (1.2, 10.0, 20.0), _paper("text before Fig. 8", 427),
    "δ above which, for i in [10°, 20°], pairs bifurcate into real numbers at low current")
#: the current ε1 of Figs. 4a and 7a (dimensionless)
FIG4_CURRENT = Published(0.5, _paper("Fig. 4a caption", 339), "ε1 of Fig. 4a and Fig. 7a")
#: the inclination [deg] of Figs. 4b and 7b
FIG4_INCLINATION_DEG = Published(45.0, _paper("Fig. 4b caption", 339),
                                 "i [deg] of Fig. 4b and Fig. 7b")
#: the mass ratio δ of the uniform tether of Fig. 7
FIG7_MASS_RATIO = Published(1.0, _paper("text after eqs. (16)-(19), Fig. 7", 423),
                            "δ of Fig. 7")
#: the inclination [deg] of Fig. 9
FIG9_INCLINATION_DEG = Published(10.0, _paper("Fig. 9 captions", 454), "i [deg] of Fig. 9")
#: the mass ratio δ of Fig. 10
FIG10_MASS_RATIO = Published(0.4, _paper("Fig. 10 caption", 484), "δ of Fig. 10")

#: the statements of the sources that a finding of the report confirms or contradicts
CLAIMS = {
    "fig4": Claim("the in-plane angle θ1 is almost constant, decreasing with inclination and "
                  "increasing with ε1; θ2 and φ1 increase with both, and φ2 is very small",
                  _paper("text after eq. (15), Fig. 4", 318)),
    "fig7": Claim("the uniform tether's orbits behave like ProSEDS's, but the deviations are "
                  "much greater and φ2 is no longer small", _paper("text on Fig. 7", 423)),
    "unstable pairs": Claim("two pairs always have |λ| > 1 and two |λ| < 1; two pairs (the "
                            "rigid-body modes) behave like the one-bar model's, one growing "
                            "and one decaying with σ nearly constant",
                            _paper("Fig. 5a and Fig. 6 text", 322)),
    "fig5b": Claim("above a critical ε1 the lateral multipliers grow rapidly, reach a maximum "
                   "and then decrease", _paper("Fig. 5b text", 326)),
    "fig8": Claim("heavy tethers (δ > 1.2) at i in [10°, 20°] bifurcate into real pairs also "
                  "at low current", _paper("text before Fig. 8", 427)),
    "fig9 peak current": Claim("the lateral σ maxima occur at higher currents as δ grows",
                               _paper("Fig. 9 text", 443)),
    "fig9 peak size": Claim("the lateral σ maxima increase in magnitude as δ decreases",
                            _paper("text after Fig. 9", 448)),
    "fig10": Claim("the lateral σ maxima increase in magnitude as the inclination decreases, "
                   "but occur at higher currents", _paper("Fig. 10 text", 470)),
    "rigid sigma": Claim("the rigid-body σ is nearly constant with ε for moderate currents",
                         _paper("Fig. 10 text", 467)),
    "modulation": Claim("the current depends on the plasma density, maximum over the poles: it "
                        "changes with twice the orbital frequency, in resonance with the "
                        "out-of-plane oscillations", _paper("Summary of Results", 518)),
    "damping": Claim("damping would obviously have a stabilizing effect",
                     _paper("Summary of Results", 514)),
    "formation map": Claim("the stability increases with larger L/D and lower spin rates (up "
                           "to the minimum spin rate)", Source("thesis", "§4.5, Fig. 4.21",
                                                               3478)),
}


# ---- slides: the spin plane of a spinning tether ------------------------------------------

#: the orbit of the slides' spin-plane cases: inclination [deg] and eccentricity
SPIN_PLANE_ORBIT = Published((50.0, 0.75), Source("slides", "spin-plane evolution slides",
                                                   199),
                             "orbit inclination i [deg] and eccentricity e")


class SlidesCase(NamedTuple):
    """A spin-plane start of the slides and the behaviour they show for it.

    Attributes
    ----------
    theta0_deg, beta0_deg : float
        The 3-1-3 angles of the spin-plane normal at perigee [deg] (the ``theta0``,
        ``beta0`` parameters of ``SpinPlaneAveraged``, there in rad).
    spin_rate : float
        The spin rate ``Ω`` per unit mean anomaly (negative: clockwise).
    behaviour : str
        What the slides show: "stable equilibrium", "unstable equilibrium" or "periodic
        orbit".
    source : Source
        The slide.
    """

    theta0_deg: float
    beta0_deg: float
    spin_rate: float
    behaviour: str
    source: Source


#: The slides' three cases (i = 50°, e = 0.75, averaged model, start at perigee)
SLIDES_CASES = {
    "I": SlidesCase(0.0, 51.0, 8.0, "stable equilibrium",
                    Source("slides", "spin-plane evolution, case I", 236)),
    "II": SlidesCase(0.0, 51.0, -8.0, "unstable equilibrium",
                     Source("slides", "spin-plane evolution, case II", 237)),
    "III": SlidesCase(37.79, -123.55, 8.0, "periodic orbit",
                      Source("slides", "spin-plane evolution, case III", 238)),
}


# ---- thesis: the tethered formation -------------------------------------------------------

def _thesis(location: str, line: int) -> Source:
    return Source("thesis", location, line)


#: half-cone angle Φ [deg] of the Likins-Pringle equilibrium for the thesis's four cases
#: (the cases' parameters: :data:`spintether_fmu.formation.THESIS_CASES`)
FORMATION_HALF_CONE_ANGLE_DEG = {
    "reference": Published(88.1514, _thesis("eq. (4.41)", 3215), "Φ, reference case"),
    "spin -3": Published(87.2265, _thesis("§4.3, spin rate −3", 3295), "Φ, ν̂ = −3"),
    "m_s/m_e = 3": Published(87.1810, _thesis("§4.3, mass ratio 3", 3355),
                             "Φ, m_s/m_e = 3"),
    "L/D = 9": Published(88.5493, _thesis("§4.3, size ratio 9", 3417), "Φ, L/D = 9"),
}
#: the reference formation's transverse and axial moments of inertia I_t, I_a [kg km²]
FORMATION_INERTIAS_KG_KM2 = Published((330_000.0, 20_000.0), _thesis("eqs. (4.36)-(4.37)", 3175),
                                      "I_t, I_a [kg km²] of the reference formation")
#: the inertia ratio k_t = (I_a − I_t)/I_t of the reference formation
FORMATION_INERTIA_RATIO = Published(-0.9394, _thesis("eq. (4.40)", 3201),
                                    "k_t = (I_a − I_t)/I_t, reference formation")
#: the minimum spin rate for taut tethers, over the orbital rate ω_c (≈ √2)
FORMATION_MINIMUM_SPIN_RATIO = Published(
    math.sqrt(2.0), _thesis("§4.2, after Fig. 4.7", 3130),
    "minimum spin rate for taut tethers over ω_c, m_e/m_s = 0.5 ('approximately √2 times' "
    "the orbital rate; the OCR text lost the √)")
#: the smallest half-cone angle [deg] of a configuration the thesis calls stable
FORMATION_HALF_CONE_CRITERION_DEG = Published(
    88.0, _thesis("§4.5, before Fig. 4.21", 3455),
    "smallest half-cone angle of a stable configuration (axis within 2° of nadir)")
#: the range of the size ratio L/D of the thesis's stability map (Fig. 4.21)
FORMATION_MAP_SIZE_RATIOS = Published((6.0, 15.0), _thesis("§4.5, Fig. 4.21", 3476),
                                      "range of L/D of the stability map")


# ---- comparing with printed digits -------------------------------------------------------

def printed_decimals(printed: float) -> int:
    """The decimals a published number is printed with.

    Parameters
    ----------
    printed : float
        A number transcribed as printed (its shortest repr carries the printed digits).

    Returns
    -------
    int
        Digits after the decimal point (0 for an integer).
    """
    text = str(printed)
    return len(text.split(".")[1]) if "." in text else 0


def truncation_agrees(ours: float, uncertainty: float, printed: float,
                      decimals: int) -> bool:
    """Whether ``printed`` is ``ours`` cut (not rounded) to ``decimals`` decimals, for
    some value within ``uncertainty`` of ours.

    Parameters
    ----------
    ours, uncertainty : float
        Our value and its uncertainty.
    printed : float
        The published number.
    decimals : int
        Its printed decimals (:func:`printed_decimals`).

    Returns
    -------
    bool
        The cut interval ``[printed, printed + 10^-d)`` (mirrored for negative numbers)
        meets ``[ours − u, ours + u]``.
    """
    q = 10.0**-decimals
    low, high = (printed, printed + q) if printed > 0 else (printed - q, printed)
    return ours + uncertainty >= low and ours - uncertainty < high


def rounding_agrees(ours: float, uncertainty: float, printed: float, decimals: int) -> bool:
    """Whether ``printed`` is ``ours`` rounded to ``decimals`` decimals, for some value
    within ``uncertainty`` of ours.

    Parameters
    ----------
    ours, uncertainty, printed, decimals
        As for :func:`truncation_agrees`.

    Returns
    -------
    bool
        ``[printed − q/2, printed + q/2]`` (``q = 10^-d``) meets ``[ours − u, ours + u]``.
    """
    half = 0.5 * 10.0**-decimals
    return ours + uncertainty >= printed - half and ours - uncertainty <= printed + half
