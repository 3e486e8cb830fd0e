"""Stability of the tethered formation (TetheredFormation FMU, spec ``formation.md``,
thesis on the Likins-Pringle formation): the Floquet multipliers of the five-body model
about the Likins-Pringle motion, beside the rigid-body stability polynomial
``(s/ω_c)^4 + b1 (s/ω_c)^2 + b2 = 0``.

In the orbit frame the Likins-Pringle motion is periodic with the spin period
``T = 2π/|ν_s|``. The FMU computes its own consistent initial state (its states have
calculated start values), so the reference motion is its Co-Simulation run started at the
equilibrium with pretensioned tethers, and the monodromy matrix is the exponential
midpoint product of the FMU's exact Jacobians along it (``exponential_monodromy``): the
axial tether modes (20-60 rad/s, 1e4-1e5 times faster than ω_c) need not be resolved.
A rigid-body mode of frequency ``ω_k ω_c`` appears as the multipliers
``exp(±i ω_k ω_c T) = exp(±2πi ω_k/|ν̂_s|)``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .progress import Progress, quiet
from .published import FORMATION_HALF_CONE_ANGLE_DEG, FORMATION_HALF_CONE_CRITERION_DEG
from .stability import Flow, ModelView, state_names

__all__ = ["FormationFloquet", "formation_floquet", "rigid_body_multipliers",
           "HalfConeAngle", "RigidModeMatch", "StabilityMap", "stability_map",
           "FormationStudy", "formation_study"]

MODEL = "TetheredFormation"


class FormationFloquet:
    """Monodromy matrix and multipliers of the five-body model over one spin period.

    Parameters
    ----------
    parameters : dict
        The ``TetheredFormation`` parameters of the analysis.
    monodromy : numpy.ndarray
        The 30 × 30 monodromy matrix over one spin period, orbit-frame coordinates.
    period : float
        The spin period ``2π/|ν_s|`` [s].
    calculated : dict
        The FMU's calculated parameters: ``omega_c``, ``spin_rate`` [rad/s],
        ``axis_mode_freq_low``, ``axis_mode_freq_high`` (per ω_c), ``half_cone_angle``
        [rad], ``k_t``, ``stability_b1``, ``stability_b2`` and ``spin_ratio`` (ν_s/ω_c).
    steps : int
        Exponential factors per spin period.

    Attributes
    ----------
    multipliers : numpy.ndarray
        The eigenvalues of ``monodromy``.

    Examples
    --------
    Made by :func:`formation_floquet` (seconds: a spin period of the 30-state model):

    >>> fl = formation_floquet(steps=360)   # seconds  # doctest: +SKIP
    """

    def __init__(self, parameters: Mapping[str, float], monodromy: np.ndarray,
                 period: float, calculated: dict, steps: int):
        self.parameters, self.monodromy, self.period = dict(parameters), monodromy, period
        self.calculated, self.steps = calculated, steps
        self.multipliers = np.linalg.eigvals(monodromy)

    def predicted(self) -> np.ndarray:
        """The rigid-body multipliers exp(±2πi ω_k/|ν̂_s|) from the FMU's modal
        frequencies (its calculated parameters, from the thesis's polynomial).

        Returns
        -------
        numpy.ndarray
            Four complex multipliers (see :func:`rigid_body_multipliers`).
        """
        return rigid_body_multipliers(self.calculated["axis_mode_freq_low"],
                                      self.calculated["axis_mode_freq_high"],
                                      self.calculated["spin_ratio"])

    def match(self) -> np.ndarray:
        """How well the five-body multipliers reproduce the rigid-body ones.

        Returns
        -------
        numpy.ndarray
            For each multiplier of :meth:`predicted`, the distance (in the complex
            plane) to the nearest computed one.
        """
        lam = self.multipliers
        return np.array([np.min(np.abs(lam - p)) for p in self.predicted()])

    @property
    def max_modulus(self) -> float:
        """The largest ``|λ|`` of the multipliers (> 1: unstable)."""
        return float(np.max(np.abs(self.multipliers)))


def rigid_body_multipliers(w_low: float, w_high: float, spin_ratio: float) -> np.ndarray:
    """The multipliers over one spin period of the rigid formation's two axis modes.

    A mode of frequency ``ω_k ω_c`` over the period ``2π/|ν_s|`` gives
    ``exp(±2πi ω_k/|ν̂_s|)``.

    Parameters
    ----------
    w_low, w_high : float
        The modal frequencies ``ω_k`` of the axis oscillation, per ω_c (roots of the
        thesis's stability polynomial).
    spin_ratio : float
        ``ν̂_s = ν_s/ω_c`` (nonzero).

    Returns
    -------
    numpy.ndarray
        ``[e^{iφ_low}, e^{−iφ_low}, e^{iφ_high}, e^{−iφ_high}]`` with
        ``φ_k = 2π ω_k/|ν̂_s|``.

    Examples
    --------
    >>> from spintether_fmu.cosim.formation_stability import rigid_body_multipliers
    >>> rigid_body_multipliers(1.0, 2.0, -2.0).real.round(6)
    array([-1., -1.,  1.,  1.])
    """
    phase = 2 * np.pi / abs(spin_ratio)
    return np.array([np.exp(s * 1j * phase * w) for w in (w_low, w_high) for s in (1, -1)])


def formation_floquet(parameters: Mapping[str, float] | None = None, steps: int = 360,
                      tolerance: float = 1e-8) -> FormationFloquet:
    """Floquet analysis of the five-body model about the Likins-Pringle motion
    (``pretension_fraction = 1``: the tethers start stretched as the rigid motion needs, so
    the axial modes are not excited).

    The reference motion is a Co-Simulation run over one spin period; the monodromy is
    the exponential midpoint product of the FMU's exact Jacobians along it, in
    coordinates spinning with the formation (see the module docstring).

    Parameters
    ----------
    parameters : dict, optional
        ``TetheredFormation`` parameters (default: its own, the thesis's reference case);
        ``pretension_fraction = 1`` and ``tilt0 = 0`` unless given.
    steps : int
        Exponential factors per spin period.
    tolerance : float
        ``cs_tolerance`` of the FMU's integrator for the reference motion (1e-8 and 1e-10
        give end states equal to 1e-9 m).

    Returns
    -------
    FormationFloquet
        The monodromy matrix, its multipliers and the FMU's calculated parameters.

    Raises
    ------
    ValueError
        An unknown parameter.
    spintether_fmu.cosim.stability.FlowError
        The reference run failed.
    spintether_fmu.fmi.FMIError
        The FMU refused the parameters or a Jacobian.

    Examples
    --------
    A spin period takes seconds (the reference run, then ``steps`` Jacobians and 30 × 30
    matrix exponentials), too long for a doctest:

    >>> fl = formation_floquet(steps=180)    # seconds  # doctest: +SKIP
    >>> fl.match()                           # rigid-body multipliers reproduced  # doctest: +SKIP
    """
    params = {"pretension_fraction": 1.0, "tilt0": 0.0, **(parameters or {})}
    names = state_names(MODEL)
    flow = Flow(MODEL, params, start=[], observe=names, tolerance=tolerance)
    try:
        flow([], 0.0, 0.0)
        calc = dict(zip(["omega_c", "spin_rate", "axis_mode_freq_low", "axis_mode_freq_high",
                         "half_cone_angle", "k_t", "stability_b1", "stability_b2"],
                        flow.inst.get(["omega_c", "spin_rate", "axis_mode_freq_low",
                                       "axis_mode_freq_high", "half_cone_angle", "k_t",
                                       "stability_b1", "stability_b2"])))
        calc["spin_ratio"] = calc["spin_rate"] / calc["omega_c"]
        period = 2 * math.pi / abs(calc["spin_rate"])
        edges = np.linspace(0.0, period, steps + 1)
        mids = 0.5 * (edges[:-1] + edges[1:])
        traj = flow.trajectory([], np.concatenate([[0.0], mids]), names)[1:]
    finally:
        flow.close()
    # the Jacobian in coordinates spinning with the formation about the Likins-Pringle
    # axis, where the tether stiffness is constant and only the slow gravity-gradient and
    # inertial terms vary: the exponential rule is then accurate with steps that do not
    # resolve the axial modes (in orbit-frame coordinates the fast mode shapes turn with
    # the spin and the product of frozen exponentials pumps them)
    axis = np.array([0.0, math.cos(calc["half_cone_angle"]), math.sin(calc["half_cone_angle"])])
    nu_s = calc["spin_rate"]
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    view = ModelView(MODEL, params)
    try:
        from scipy.linalg import expm
        M = np.eye(len(names))
        for k in range(steps):
            t = mids[k]
            R = expm(K * nu_s * t)
            B = np.kron(np.eye(5), R)
            Bd = np.kron(np.eye(5), nu_s * K @ R)
            Bdd = np.kron(np.eye(5), nu_s**2 * K @ K @ R)
            Z = np.zeros_like(B)
            Q = np.block([[B, Z], [Bd, B]])
            Qd = np.block([[Bd, Z], [Bdd, Bd]])
            A = view.jacobian(t, traj[k])
            At = np.linalg.solve(Q, A @ Q - Qd)
            M = expm(At * (edges[k + 1] - edges[k])) @ M
        # back to orbit-frame coordinates: Q(T) = Q(0) = I after one full spin turn
        R_T = expm(K * nu_s * period)
        QT = np.block([[np.kron(np.eye(5), R_T), np.zeros((15, 15))],
                       [np.kron(np.eye(5), nu_s * K @ R_T), np.kron(np.eye(5), R_T)]])
        Q0 = np.block([[np.eye(15), np.zeros((15, 15))],
                       [np.kron(np.eye(5), nu_s * K), np.eye(15)]])
        M = QT @ M @ np.linalg.inv(Q0)
    finally:
        view.close()
    return FormationFloquet(params, M, period, calc, steps)


def _calculated(parameters: Mapping[str, float]) -> dict:
    names = ["inertia_transverse", "inertia_axial", "k_t", "half_cone_angle", "omega_c",
             "stability_b1", "stability_b2", "axis_mode_freq_low", "axis_mode_freq_high"]
    flow = Flow(MODEL, dict(parameters), start=[], observe=names)
    try:
        return dict(zip(names, flow([], 0.0, 0.0)))
    finally:
        flow.close()


@dataclass(frozen=True)
class HalfConeAngle:
    """The Likins-Pringle half-cone angle of a thesis case: the thesis's and the FMU's.

    Attributes
    ----------
    case : str
    thesis_deg, ours_deg : float
    inertia_ratio : float
        k_t of the case (FMU).
    """

    case: str
    thesis_deg: float
    ours_deg: float
    inertia_ratio: float


@dataclass(frozen=True)
class RigidModeMatch:
    """A rigid-body multiplier ``exp(2πi ω_k/|ν̂_s|)`` and the nearest five-body one.

    Attributes
    ----------
    predicted, nearest : complex
        The rigid-body multiplier and the nearest five-body one.
    frequency_predicted, frequency_five_body : float
        ``ω_k`` (per ω_c) from the polynomial and from the five-body multiplier's angle.
    """

    predicted: complex
    nearest: complex
    frequency_predicted: float
    frequency_five_body: float

    @property
    def distance(self) -> float:
        """``|nearest − predicted|`` in the complex plane."""
        return abs(self.nearest - self.predicted)


@dataclass
class StabilityMap:
    """The thesis's stability map over spin ratio and L/D (m_s = 200 kg, m_e = 100 kg,
    D = 10 km).

    Attributes
    ----------
    spin_ratios, size_ratios : numpy.ndarray
    code : numpy.ndarray
        Per (L/D, spin): 0 no equilibrium, 1 rigid unstable, 2 stable but a tether slack,
        3 stable and taut with Φ below the criterion, 4 every criterion met.
    criterion_deg : float
        Smallest Φ of the criterion (the thesis's 88°).

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.formation_stability import stability_map
    >>> grid = stability_map(np.array([-3.0, -2.0, -1.0]), np.array([8.0, 12.0]))
    >>> grid.good_spans()               # (L/D, slowest, fastest spin ratio, points)
    [(8.0, -2.0, -2.0, 1), (12.0, -3.0, -2.0, 2)]
    >>> grid.slack_after_spans()        # spinning slower slackens a tether
    [True, True]
    """

    spin_ratios: np.ndarray
    size_ratios: np.ndarray
    code: np.ndarray
    criterion_deg: float

    def good_spans(self) -> list[tuple[float, float, float, int]]:
        """The spin-ratio spans where the formation meets every criterion (code 4).

        Returns
        -------
        list of (float, float, float, int)
            Per L/D with such a grid point: (L/D, lowest spin ratio, highest, number of
            grid points).
        """
        good = self.code == 4
        return [(float(ld), float(self.spin_ratios[row].min()),
                 float(self.spin_ratios[row].max()), int(row.sum()))
                for ld, row in zip(self.size_ratios, good) if row.any()]

    def slack_after_spans(self) -> list[bool]:
        """Whether spinning slower than each good span leaves a tether slack.

        Returns
        -------
        list of bool
            Per span of :meth:`good_spans`: whether the next slower spin on the grid
            (the next spin ratio toward zero, for increasing negative ``spin_ratios``)
            has code 2 (a tether slack).
        """
        out = []
        for row in self.code:
            good = np.flatnonzero(row == 4)
            if len(good):
                k = good.max() + 1
                out.append(bool(k < len(row) and row[k] == 2))
        return out


def stability_map(spin_ratios: np.ndarray, size_ratios: np.ndarray,
                  criterion_deg: float = FORMATION_HALF_CONE_CRITERION_DEG.value
                  ) -> StabilityMap:
    """Rigid linear stability (b1 > 0, b2 > 0, b1² > 4b2), tautness of all nine tethers
    at the equilibrium (five-body statics, 72 spin phases) and the half-cone criterion.

    Parameters
    ----------
    spin_ratios : numpy.ndarray
        ν_s/ω_c (spin relative to the orbit frame).
    size_ratios : numpy.ndarray
        L/D with D = 10 km.
    criterion_deg : float
        Smallest half-cone angle Φ accepted.

    Returns
    -------
    StabilityMap
    """
    from spintether_fmu import formation as theory

    code = np.zeros((len(size_ratios), len(spin_ratios)))
    for a, ld in enumerate(size_ratios):
        L, D = ld * 10e3, 10e3
        k_t = theory.inertia_ratio(200, 100, L, D)
        for b, r in enumerate(spin_ratios):
            try:
                phi = theory.half_cone_angle(k_t, r)
            except ValueError:
                continue                 # no equilibrium
            stable = theory.is_linearly_stable(k_t, phi)
            taut = theory.minimum_tension(200, 100, L, D, r, n_phase=72) > 0
            near = abs(90 - math.degrees(phi)) <= 90 - criterion_deg   # axis near nadir
            code[a, b] = 1 if not stable else 2 if not taut else 3 if not near else 4
    return StabilityMap(np.asarray(spin_ratios), np.asarray(size_ratios), code, criterion_deg)


@dataclass
class FormationStudy:
    """Section 7 of the reproduction report.

    Attributes
    ----------
    half_cone : list of HalfConeAngle
    reference : dict
        The FMU's calculated parameters of the reference case.
    mirrored_sum_deg : float
        Φ(ν̂_s) + Φ(−ν̂_s) of the reference case.
    approximate_minimum_spin, five_body_minimum_spin : float
        The minimum spin for taut tethers (m_e/m_s = 0.5): √(1 + 2 m_e/m_s) and the
        five-body statics (all nine tensions > 0 over a spin turn).
    floquet : FormationFloquet
    rigid_modes : list of RigidModeMatch
    near_one : numpy.ndarray
        The multipliers within 0.05 of +1.
    near_one_alignment : float
        |cos| of the angle between the eigenvectors of the two multipliers nearest +1
        (1: a Jordan block).
    largest_modulus_away : float
        Largest |λ| of the multipliers farther than 0.05 from +1.
    map : StabilityMap
    cases : list of (str, float, float)
        Full grid only: (case, largest rigid ↔ five-body distance, largest |λ| away from
        +1) of the thesis's four cases.
    """

    half_cone: list[HalfConeAngle]
    reference: dict
    mirrored_sum_deg: float
    approximate_minimum_spin: float
    five_body_minimum_spin: float
    floquet: FormationFloquet
    rigid_modes: list[RigidModeMatch]
    near_one: np.ndarray
    near_one_alignment: float
    largest_modulus_away: float
    map: StabilityMap
    cases: list[tuple[str, float, float]]


def _away_from_one(lam: np.ndarray) -> np.ndarray:
    return lam[np.abs(lam - 1) > 0.05]


def formation_study(full: bool = False, progress: Progress | None = None
                    ) -> FormationStudy:
    """The thesis's half-cone angles, the five-body Floquet multipliers about the
    Likins-Pringle motion against the rigid-body polynomial, and the stability map.

    Parameters
    ----------
    full : bool
        360 exponential steps, a 36 × 19 map and the Floquet analysis of all four thesis
        cases (else 180 steps and a 15 × 10 map).
    progress : callable, optional

    Returns
    -------
    FormationStudy
    """
    from spintether_fmu import formation as theory

    step = progress or quiet
    cases = theory.THESIS_CASES
    step("half-cone angles")
    half_cone = []
    for name, p in cases.items():
        c = _calculated(p)
        half_cone.append(HalfConeAngle(name, FORMATION_HALF_CONE_ANGLE_DEG[name].value,
                                       math.degrees(c["half_cone_angle"]), c["k_t"]))
    ref = _calculated(cases["reference"])
    mirrored = _calculated({**cases["reference"], "spin_ratio": 2.0})
    step("five-body Floquet multipliers")
    fl = formation_floquet(cases["reference"], steps=360 if full else 180)
    lam = fl.multipliers
    spin = abs(fl.calculated["spin_ratio"])
    rigid = []
    for p in fl.predicted()[::2]:
        j = int(np.argmin(np.abs(lam - p)))
        rigid.append(RigidModeMatch(complex(p), complex(lam[j]),
                                    abs(np.angle(p)) / (2 * np.pi) * spin,
                                    abs(np.angle(lam[j])) / (2 * np.pi) * spin))
    vals, vecs = np.linalg.eig(fl.monodromy)
    near = np.argsort(np.abs(vals - 1))[:2]
    v1, v2 = (vecs[:, k] / np.linalg.norm(vecs[:, k]) for k in near)
    step("stability map")
    grid = stability_map(np.linspace(-4.0, -0.5, 36 if full else 15),
                         np.linspace(6, 15, 19 if full else 10))
    per_case = []
    if full:
        for name, p in cases.items():
            step(f"five-body Floquet multipliers, {name}")
            f = formation_floquet(p, steps=360)
            per_case.append((name, float(np.max(f.match())),
                             float(np.max(np.abs(_away_from_one(f.multipliers))))))
    return FormationStudy(
        half_cone, ref, math.degrees(ref["half_cone_angle"] + mirrored["half_cone_angle"]),
        theory.approximate_minimum_spin_ratio(200, 100),
        abs(theory.minimum_spin_ratio(200, 100, 80e3, 10e3)), fl, rigid,
        lam[np.abs(lam - 1) <= 0.05], float(abs(np.vdot(v1, v2))),
        float(np.max(np.abs(_away_from_one(lam)))), grid, per_case)
