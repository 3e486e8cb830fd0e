"""Floquet multipliers of the tethers' periodic orbits along continuations in the current
(paper Figs. 5, 6, 8-10; the one-bar model of its Ref. 8; hinge damping and a 2ν current
modulation beyond the paper), and the wall times of the shooting.

Monodromy matrices come from central differences of the FMU's fixed-step Co-Simulation
runs over half an orbit (:func:`spintether_fmu.cosim.tether_stability.two_bar_problem`),
at every grid point of a continuation in ε; multipliers are named after the unforced
normal mode their eigenvector continues. The results are numbers and summaries, for the
report's tables and figures and for the findings drawn from them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .progress import Progress, quiet
from .published import (FIG9_INCLINATION_DEG, FIG10_MASS_RATIO, PERIODIC_SOLUTION_RANGE,
                        one_bar_sigma)
from .stability import linearize, monodromy
from .sweep import sweep
from .tether_stability import (PROSEDS, TWO_BAR_STEP, TWO_PI, one_bar_problem, sigma,
                               two_bar_problem, uniform_tether)

__all__ = ["RIGID", "LATERAL", "pair_moduli", "real_pairs", "chain_eps", "LateralPeak",
           "InclinationSummary", "summarize_inclination", "ProsedsMultipliers",
           "proseds_multipliers", "UniformChain", "UniformMultipliers",
           "uniform_multipliers", "OneBarSigma", "one_bar_sigmas", "ExtensionCase",
           "DampedLinearization", "Extensions", "extensions", "WallTime",
           "shooting_wall_times"]

#: The mode labels of the two-bar tether's rigid-body pairs (those of
#: :func:`spintether_fmu.cosim.tether_stability.two_bar_modes`)
RIGID = ("rigid in-plane", "rigid out-of-plane")
#: The mode labels of its lateral (bending) pairs
LATERAL = ("lateral in-plane", "lateral out-of-plane")
#: |λ| above 1 + this counts as unstable
UNSTABLE = 1e-10



def pair_moduli(records: Sequence[dict], labels: Sequence[str]) -> dict[str, np.ndarray]:
    """Largest and smallest modulus of the multipliers of each mode along a chain.

    Parameters
    ----------
    records : sequence of dict
        Sweep records (``status``, ``multipliers``, ``labels``).
    labels : sequence of str
        Mode names.

    Returns
    -------
    dict
        ``{label: array (len(records), 2)}`` of (max, min) modulus; NaN where the point
        failed or has no multiplier of that mode.
    """
    out = {lab: np.full((len(records), 2), np.nan) for lab in labels}
    for k, r in enumerate(records):
        if r["status"] != "ok":
            continue
        mods = np.abs(r["multipliers"])
        for lab in labels:
            m = [mods[j] for j, name in enumerate(r["labels"]) if name == lab]
            if m:
                out[lab][k] = (max(m), min(m))
    return out


def real_pairs(records: Sequence[dict], tol: float = 1e-9) -> np.ndarray:
    """Points where some multiplier pair is real (away from +1): a bifurcation.

    Parameters
    ----------
    records : sequence of dict
    tol : float
        Largest |Im λ| of a real multiplier.

    Returns
    -------
    numpy.ndarray of bool
    """
    flags = []
    for r in records:
        if r["status"] != "ok":
            flags.append(False)
            continue
        lam = r["multipliers"]
        flags.append(bool(np.any((np.abs(lam.imag) < tol) & (np.abs(lam - 1) > 1e-3))))
    return np.array(flags)


def chain_eps(max_eps_sin_i: float, n: int, deg: float) -> np.ndarray:
    """``n`` equally spaced currents from 0 to ``ε sin i = max_eps_sin_i`` at ``deg``.

    Parameters
    ----------
    max_eps_sin_i : float
    n : int
    deg : float
        Inclination [deg].

    Returns
    -------
    numpy.ndarray
    """
    return np.linspace(0.0, max_eps_sin_i / math.sin(math.radians(deg)), n)


def _unstable_pairs(records: Sequence[dict]) -> np.ndarray:
    return np.array([int(np.sum(np.abs(r["multipliers"]) > 1 + UNSTABLE)) // 2
                     if r["status"] == "ok" else -1 for r in records])


# ---- ProSEDS (Figs. 5, 6) --------------------------------------------------------------------

@dataclass(frozen=True)
class LateralPeak:
    """The largest modulus of the lateral out-of-plane pair along part of a chain.

    Attributes
    ----------
    eps : float
        Current ε1 where it is reached.
    modulus : float
    interior : bool
        Whether a smaller modulus follows it (a maximum, not the end of the range).
    """

    eps: float
    modulus: float
    interior: bool


@dataclass(frozen=True)
class InclinationSummary:
    """One inclination of the ProSEDS sweep.

    Attributes
    ----------
    inclination_deg : float
    pairs_inside, pairs_beyond : tuple of int
        The distinct numbers of unstable pairs (|λ| > 1) at ε > 0 inside the paper's range
        (ε1 sin i ≤ 0.6) and beyond it.
    sigma_rigid, sigma_lateral : tuple of float
        Median σ = (|λ| − 1)/ε³ over the range of the (in-plane, out-of-plane) pairs.
    sigma_rigid_spread : float
        Largest relative spread (max − min)/|median| of a rigid pair's σ over 0 < ε ≤ 0.4
        (NaN without two such points).
    peak_inside, peak_all : LateralPeak
        The lateral out-of-plane maximum inside the paper's range and over the chain.
    real_inside, real_beyond : bool
        Whether some pair is real inside the range / beyond it.
    """

    inclination_deg: float
    pairs_inside: tuple[int, ...]
    pairs_beyond: tuple[int, ...]
    sigma_rigid: tuple[float, float]
    sigma_lateral: tuple[float, float]
    sigma_rigid_spread: float
    peak_inside: LateralPeak
    peak_all: LateralPeak
    real_inside: bool
    real_beyond: bool


def _peak(eps: np.ndarray, values: np.ndarray, mask: np.ndarray) -> LateralPeak:
    masked = np.where(mask, values, np.nan)
    k = int(np.nanargmax(masked))
    after = masked[k + 1:]
    return LateralPeak(float(eps[k]), float(values[k]),
                       bool(np.any(after[np.isfinite(after)] < values[k])))


def summarize_inclination(deg: float, eps: np.ndarray, records: Sequence[dict],
                          paper_range: float = PERIODIC_SOLUTION_RANGE.value
                          ) -> InclinationSummary:
    """The numbers of one ProSEDS chain that the report tabulates and draws findings from.

    Parameters
    ----------
    deg : float
        Inclination [deg].
    eps : numpy.ndarray
        The chain's ε1 values (the first is 0).
    records : sequence of dict
        Its sweep records.
    paper_range : float
        Largest ε1 sin i of the paper's computations.

    Returns
    -------
    InclinationSummary
    """
    mods = pair_moduli(records, RIGID + LATERAL)
    inside = eps * math.sin(math.radians(deg)) <= paper_range + 1e-9
    unstable = _unstable_pairs(records)
    solved = unstable >= 0
    pairs_in = tuple(sorted(set(unstable[1:][inside[1:] & solved[1:]].tolist())))
    pairs_out = tuple(sorted(set(unstable[1:][~inside[1:] & solved[1:]].tolist())))
    small = inside & (eps > 0)
    sig = {lab: float(np.nanmedian((mods[lab][small, 0] - 1) / eps[small] ** 3))
           for lab in RIGID + LATERAL}
    low = (eps > 0) & (eps <= 0.4 + 1e-12)
    spreads = []
    for lab in RIGID:
        s = (mods[lab][low, 0] - 1) / eps[low] ** 3
        s = s[np.isfinite(s)]
        if len(s) >= 2:
            spreads.append(float(np.ptp(s) / abs(np.median(s))))
    lateral = mods[LATERAL[1]][:, 0]
    split = real_pairs(records)
    return InclinationSummary(
        deg, pairs_in, pairs_out, (sig[RIGID[0]], sig[RIGID[1]]),
        (sig[LATERAL[0]], sig[LATERAL[1]]), max(spreads) if spreads else float("nan"),
        _peak(eps, lateral, inside), _peak(eps, lateral, np.ones_like(inside)),
        bool(split[inside].any()), bool(split[~inside].any()))


@dataclass
class ProsedsMultipliers:
    """Section 3 (ProSEDS) of the reproduction report.

    Attributes
    ----------
    summaries : list of InclinationSummary
    curves : dict
        ``{inclination [deg]: (ε1 array, pair_moduli result)}`` for the figures.
    beyond : float
        Largest ε1 sin i of the chains (the paper's range ends at 0.6).
    points_in_range : int
        Grid values of ε per chain up to the paper's range.
    failures : list of (dict, dict)
        Failed grid points and their records.
    max_determinant_error : float
        Largest |det M − 1| over the solved points (the flow preserves volume).
    reciprocal_error : float
        Largest distance between the multipliers at −ε and the reciprocals of those at +ε
        (i = 45°, ε1 = 0.3): the orbit at −ε is the time reversal of the one at +ε.
    finer_step_error : float
        Largest distance between the multipliers at the default step and at a 4× finer
        step (same point), relative to the largest modulus.
    variational_error : float or None
        The same against the variational equations integrated independently (SciPy DOP853
        with the FMU's exact Jacobian; full grid only).
    check_rigid_distance : float
        Smallest distance ``| |λ| − 1 |`` of the rigid-body pairs at the point of the
        checks: what the numerical errors must stay well below.
    sweep_seconds : float
    """

    summaries: list[InclinationSummary]
    curves: dict
    beyond: float
    points_in_range: int
    failures: list
    max_determinant_error: float
    reciprocal_error: float
    finer_step_error: float
    variational_error: float | None
    check_rigid_distance: float
    sweep_seconds: float


def _closest(a, b) -> float:
    """Largest distance from an element of ``a`` to the nearest element of ``b``."""
    return float(np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :]).min(axis=1).max())


def _numerical_checks(variational: bool) -> tuple[float, float, float | None, float]:
    point = {"inclination": math.radians(45), "eps1": 0.3}
    default = two_bar_problem(PROSEDS)
    plus, _ = default(point, None)
    rigid = min(abs(abs(x) - 1) for x, name in zip(plus["multipliers"], plus["labels"])
                if name in RIGID)
    minus, _ = default({**point, "eps1": -point["eps1"]}, None)
    reciprocal = _closest(minus["multipliers"], 1 / plus["multipliers"])
    fine, _ = two_bar_problem(PROSEDS, labels=False, step=TWO_BAR_STEP / 4)(point, None)
    scale = float(np.max(np.abs(plus["multipliers"])))
    finer = _closest(plus["multipliers"], fine["multipliers"]) / scale
    var = None
    if variational:
        M = monodromy("TwoBarTether", plus["x0"], TWO_PI, method="variational",
                      parameters={**PROSEDS, "inclination": point["inclination"]},
                      inputs={"eps1": point["eps1"]}, rtol=1e-12)
        var = _closest(plus["multipliers"], np.linalg.eigvals(M)) / scale
    return reciprocal, finer, var, float(rigid)


def proseds_multipliers(full: bool = False, progress: Progress | None = None
                        ) -> ProsedsMultipliers:
    """The ProSEDS multipliers over inclinations and currents (paper Figs. 5, 6), on to
    ε1 sin i = 1.2 (full) or 0.9 with our exact orbits.

    Parameters
    ----------
    full : bool
        The paper's grid: 8 inclinations, 61 values of ε up to its range (else 5 and 7).
    progress : callable, optional

    Returns
    -------
    ProsedsMultipliers
    """
    step = progress or quiet
    n = 61 if full else 7
    beyond = 1.2 if full else 0.9
    paper_range = PERIODIC_SOLUTION_RANGE.value
    incs = (7.5, 10, 15, 20, 30, 45, 60, 75) if full else (7.5, 15, 30, 45, 75)
    chains = [[{"inclination": math.radians(d), "eps1": float(e)}
               for e in chain_eps(beyond, round((n - 1) * beyond / paper_range) + 1, d)]
              for d in incs]
    step(f"ProSEDS sweep, {sum(map(len, chains))} points, 2 workers")
    t = time.perf_counter()
    res = sweep(two_bar_problem(PROSEDS), chains, workers=2)
    seconds = time.perf_counter() - t
    summaries, curves = [], {}
    for k, deg in enumerate(incs):
        recs = res.chain_records(k)
        eps = np.array([p["eps1"] for p in res.chains[k]])
        curves[deg] = (eps, pair_moduli(recs, RIGID + LATERAL))
        summaries.append(summarize_inclination(deg, eps, recs, paper_range))
    det = max(abs(r["determinant"] - 1) for r in res.records if r["status"] == "ok")
    step("numerical checks at i = 45°, ε1 = 0.3")
    reciprocal, finer, variational, rigid = _numerical_checks(variational=full)
    return ProsedsMultipliers(summaries, curves, beyond, n, res.failures(), float(det),
                              reciprocal, finer, variational, rigid, seconds)


# ---- uniform tether (Figs. 8-10) --------------------------------------------------------------

@dataclass
class UniformChain:
    """A continuation of the uniform tether in ε (ε1 = ε2 = ε).

    Attributes
    ----------
    delta, inclination_deg : float
    eps : numpy.ndarray
    records : list of dict
    """

    delta: float
    inclination_deg: float
    eps: np.ndarray
    records: list = field(repr=False)

    @cached_property
    def moduli(self) -> dict[str, np.ndarray]:
        """:func:`pair_moduli` of the chain."""
        return pair_moduli(self.records, RIGID + LATERAL)

    @property
    def real(self) -> np.ndarray:
        """:func:`real_pairs` of the chain."""
        return real_pairs(self.records)

    def sigma_curves(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The paper's ``σ = (|λ| − 1)/ε³`` along the chain, of the out-of-plane pairs.

        Returns
        -------
        eps : numpy.ndarray
            The currents ``ε > 0`` of the chain.
        lateral : numpy.ndarray
            σ of the lateral out-of-plane pair (its larger modulus; NaN where a point
            failed).
        rigid : numpy.ndarray
            σ of the rigid out-of-plane pair, likewise.
        """
        mods, sel = self.moduli, self.eps > 0
        e = self.eps[sel]
        return (e, (mods[LATERAL[1]][sel, 0] - 1) / e**3, (mods[RIGID[1]][sel, 0] - 1) / e**3)

    @property
    def solved(self) -> np.ndarray:
        """Whether each point at ε > 0 has an orbit."""
        return np.array([r["status"] == "ok" for r in self.records])[self.eps > 0]

    @property
    def paper_range_end(self) -> float:
        """ε at the end of the paper's range (ε sin i = 0.6)."""
        return PERIODIC_SOLUTION_RANGE.value / math.sin(math.radians(self.inclination_deg))

    @cached_property
    def summary(self) -> dict | None:
        """The lateral σ peak, the rigid σ at low ε and the extent of the solved chain.

        Returns
        -------
        dict or None
            ``peak_eps``, ``peak_sigma``, ``peak_at_end`` (no smaller σ after it),
            ``rigid_sigma`` (median over the first third), ``rigid_spread`` ((max − min)/
            |median| of the rigid σ at moderate currents, ε sin i ≤ 0.1, a sixth of the
            paper's range; NaN with fewer than three such points),
            ``last_eps`` (largest ε with an orbit), ``failed`` (points without); None if no
            point has an orbit.
        """
        e, s_lat, s_rig = self.sigma_curves()
        ok = self.solved
        if not ok.any():
            return None
        k = int(np.nanargmax(s_lat))
        after = s_lat[k + 1:]
        moderate = s_rig[(e <= self.paper_range_end / 6 * (1 + 1e-9)) & np.isfinite(s_rig)]
        spread = (float(np.ptp(moderate) / abs(np.median(moderate))) if len(moderate) >= 3
                  else float("nan"))
        return dict(peak_eps=float(e[k]), peak_sigma=float(s_lat[k]),
                    peak_at_end=not bool(np.any(after[np.isfinite(after)] < s_lat[k])),
                    rigid_sigma=float(np.nanmedian(s_rig[: max(2, len(s_rig) // 3)])),
                    rigid_spread=spread, last_eps=float(e[ok][-1]), failed=int((~ok).sum()))


@dataclass
class UniformMultipliers:
    """The uniform-tether sweeps of Figs. 8-10.

    Attributes
    ----------
    chains : dict
        ``{(δ, i [deg]): UniformChain}``.
    fig8, fig9, fig10 : list of (float, float)
        The (δ, i) cases of each figure.
    points : int
        Grid values of ε per chain.
    sweep_seconds : float
    """

    chains: dict
    fig8: list
    fig9: list
    fig10: list
    points: int
    sweep_seconds: float


def uniform_multipliers(full: bool = False, progress: Progress | None = None
                        ) -> UniformMultipliers:
    """Multipliers of the uniform tether along ε up to the paper's range (ε sin i = 0.6).

    Fig. 8: heavy tethers in the paper's bifurcation range (δ > 1.2, i in [10°, 20°]):
    δ = 1.5 at 15° (and δ = 2 at 10°);
    Fig. 9: δ varies at the paper's i = 10° (reduced grid: 20°); Fig. 10: i varies at
    δ = 0.4.

    Parameters
    ----------
    full : bool
        61 values of ε, two Fig. 8 cases, five of Fig. 9 and Fig. 10 (else 7; 1, 2, 2).
    progress : callable, optional

    Returns
    -------
    UniformMultipliers
    """
    step = progress or quiet
    light = FIG10_MASS_RATIO.value
    if full:
        n = 61
        fig8 = [(1.5, 15.0), (2.0, 10.0)]
        fig9 = [(d, FIG9_INCLINATION_DEG.value) for d in (0.2, light, 0.8, 1.2, 1.6)]
        fig10 = [(light, deg) for deg in (7.5, 10, 15, 20, 30)]
    else:
        n = 7
        fig8 = [(1.5, 15.0)]
        fig9 = [(d, 20.0) for d in (light, 1.2)]
        fig10 = [(light, deg) for deg in (20, 30)]
    cases = sorted(set(fig8 + fig9 + fig10))
    chains = {}
    t = time.perf_counter()
    for d in sorted({c[0] for c in cases}):
        incs = [deg for dd, deg in cases if dd == d]
        step(f"uniform δ = {d}: {len(incs)} chains × {n} points")
        # lateral frequencies up to ω2 ≈ 10.4 (δ = 0.4) against ProSEDS's 8.8: shorter steps
        problem = two_bar_problem(uniform_tether(d), step=TWO_BAR_STEP / 1.5)
        grid = [[{"inclination": math.radians(deg), "eps1": float(e), "eps2": float(e)}
                 for e in chain_eps(PERIODIC_SOLUTION_RANGE.value, n, deg)] for deg in incs]
        res = sweep(problem, grid, workers=2)
        for k, deg in enumerate(incs):
            chains[(d, deg)] = UniformChain(d, deg, np.array([p["eps1"] for p in grid[k]]),
                                            res.chain_records(k))
    return UniformMultipliers(chains, fig8, fig9, fig10, n, time.perf_counter() - t)


# ---- one-bar tether (Ref. 8) ---------------------------------------------------------------

@dataclass(frozen=True)
class OneBarSigma:
    """σ of the one-bar tether's pairs over the asymptotic ``(π/9) ci s²i``.

    Attributes
    ----------
    inclination_deg : float
    reference : float
        ``(π/9) cos i sin² i``.
    eps : tuple of float
    out_of_plane, in_plane : tuple of float
        σ/reference of each pair at each ε (NaN where the point failed).
    max_determinant_error : float
    """

    inclination_deg: float
    reference: float
    eps: tuple[float, ...]
    out_of_plane: tuple[float, ...]
    in_plane: tuple[float, ...]
    max_determinant_error: float


def one_bar_sigmas(inclinations: Sequence[float] = (15, 30, 45, 60, 75),
                   eps: Sequence[float] = (0.01, 0.02, 0.05, 0.1, 0.2)) -> list[OneBarSigma]:
    """The one-bar tether's σ along ε at several inclinations, continued from ε = 0.

    Parameters
    ----------
    inclinations : sequence of float
        [deg].
    eps : sequence of float
        Currents ε > 0.

    Returns
    -------
    list of OneBarSigma
    """
    epss = (0.0, *eps)
    chains = [[{"inclination": math.radians(d), "eps": e} for e in epss] for d in inclinations]
    res = sweep(one_bar_problem(), chains, workers=0)
    out = []
    for k, deg in enumerate(inclinations):
        ref = one_bar_sigma(math.radians(deg))
        ratios = {"out-of-plane": [], "in-plane": []}
        dets = []
        for r, e in zip(res.chain_records(k)[1:], eps):
            for lab, values in ratios.items():
                if r["status"] != "ok":
                    values.append(float("nan"))
                    continue
                s = sigma(r["multipliers"], e)
                values.append(float([v for v, name in zip(s, r["labels"])
                                     if name == lab][0] / ref))
            if r["status"] == "ok":
                dets.append(abs(r["determinant"] - 1))
        out.append(OneBarSigma(deg, ref, tuple(eps), tuple(ratios["out-of-plane"]),
                               tuple(ratios["in-plane"]), max(dets, default=float("nan"))))
    return out


# ---- beyond the paper: hinge damping, 2ν current modulation -----------------------------------

@dataclass(frozen=True)
class ExtensionCase:
    """ProSEDS at i = 45° with one extension parameter set, along ε1.

    Attributes
    ----------
    parameter : str
        "hinge_damping" or "current_modulation".
    value : float
    eps : numpy.ndarray
    lateral_out, rigid_out : numpy.ndarray
        Largest modulus of the lateral / rigid out-of-plane pair along ε.
    max_modulus : float
        Largest |λ| of all multipliers over ε > 0.
    max_rigid_out : float
        Largest modulus of the rigid out-of-plane pair over ε > 0.
    """

    parameter: str
    value: float
    eps: np.ndarray = field(repr=False)
    lateral_out: np.ndarray = field(repr=False)
    rigid_out: np.ndarray = field(repr=False)
    max_modulus: float
    max_rigid_out: float

    @property
    def stable(self) -> bool:
        """No multiplier outside the unit circle (to 1e-9) over ε > 0."""
        return self.max_modulus <= 1 + 1e-9


@dataclass(frozen=True)
class DampedLinearization:
    """Decay rates of the free modes with hinge damping (ε = 0, local vertical).

    Attributes
    ----------
    damping : float
    rigid_rate : float
        Largest |Re s| of the rigid libration eigenvalues (frequencies √3, 2).
    lateral_rate : float
        Smallest −Re s of the lateral eigenvalues.
    """

    damping: float
    rigid_rate: float
    lateral_rate: float


def damped_linearization(damping: float) -> DampedLinearization:
    """The free modes of ProSEDS with hinge damping ``damping`` at the local vertical.

    Parameters
    ----------
    damping : float
        ``hinge_damping`` c.

    Returns
    -------
    DampedLinearization
    """
    lam = linearize("TwoBarTether", np.zeros(8),
                    parameters={**PROSEDS, "hinge_damping": damping}).eigenvalues
    lam = lam[np.argsort(np.abs(lam.imag))]
    return DampedLinearization(damping, float(np.max(np.abs(lam[:4].real))),
                               float(np.min(-lam[4:].real)))


@dataclass
class Extensions:
    """Section 5 of the reproduction report.

    Attributes
    ----------
    inclination_deg : float
    damping, modulation : list of ExtensionCase
    damped_modes : list of DampedLinearization
        One per nonzero damping.
    """

    inclination_deg: float
    damping: list[ExtensionCase]
    modulation: list[ExtensionCase]
    damped_modes: list[DampedLinearization]


def extensions(full: bool = False, progress: Progress | None = None) -> Extensions:
    """Hinge damping c ∈ {0, 0.003, 0.03} and a current ε(1 + k cos 2(ν − π/2)) with
    k ∈ {0, 0.5, 1}, ProSEDS, i = 45°, ε1 up to ε sin i = 0.9.

    Parameters
    ----------
    full : bool
        31 values of ε (else 7).
    progress : callable, optional

    Returns
    -------
    Extensions
    """
    step = progress or quiet
    deg = 45.0
    eps = chain_eps(0.9, 31 if full else 7, deg)
    groups = {}
    for key, values in (("hinge_damping", (0.0, 0.003, 0.03)),
                        ("current_modulation", (0.0, 0.5, 1.0))):
        groups[key] = []
        for v in values:
            step(f"{key} = {v}")
            chain = [{"inclination": math.radians(deg), "eps1": float(e)} for e in eps]
            recs = sweep(two_bar_problem({**PROSEDS, key: v}), [chain], workers=0).records
            mods = pair_moduli(recs, RIGID + LATERAL)
            worst = np.array([np.max(np.abs(r["multipliers"])) if r["status"] == "ok"
                              else np.nan for r in recs])
            groups[key].append(ExtensionCase(
                key, v, eps, mods[LATERAL[1]][:, 0], mods[RIGID[1]][:, 0],
                float(np.nanmax(worst[1:])), float(np.nanmax(mods[RIGID[1]][1:, 0]))))
    damped = [damped_linearization(c.value) for c in groups["hinge_damping"] if c.value > 0]
    return Extensions(deg, groups["hinge_damping"], groups["current_modulation"], damped)


# ---- wall times ------------------------------------------------------------------------------

@dataclass(frozen=True)
class WallTime:
    """A timed task of the report's cost table.

    Attributes
    ----------
    task : str
        What was timed, in words.
    seconds : float
        Its wall time [s].
    detail : str
        A detail such as the number of runs.
    """

    task: str
    seconds: float
    detail: str = ""


def shooting_wall_times(full: bool = False) -> list[WallTime]:
    """Wall times of one ProSEDS point (orbit + monodromy + multipliers) and, with
    ``full``, of the Fig. 5 grid in one process and in two.

    Parameters
    ----------
    full : bool

    Returns
    -------
    list of WallTime
        Best of five (seeded) and of three (zero guess) repetitions.
    """
    problem = two_bar_problem(PROSEDS, labels=False)
    point = {"inclination": math.radians(45), "eps1": 0.3}
    prev = {"inclination": math.radians(45), "eps1": 0.29}
    rec, seed = problem(prev, None)               # warms the worker's FMU instance
    rec, seed2 = problem({"inclination": math.radians(45), "eps1": 0.295}, seed)
    times = []
    for _ in range(5):
        t = time.perf_counter()
        r, _ = problem(point, seed2)
        times.append(time.perf_counter() - t)
    cold = []
    for _ in range(3):
        t = time.perf_counter()
        problem(point, None)
        cold.append(time.perf_counter() - t)
    rows = [WallTime("one point (orbit + monodromy + multipliers), continuation seed",
                     min(times), f"{r['runs']} runs"),
            WallTime("one point from the zero guess", min(cold))]
    fwd = two_bar_problem(PROSEDS, labels=False, scheme="forward")
    fwd(prev, None)
    t = time.perf_counter()
    rf, _ = fwd(point, seed2)
    rows.append(WallTime("one point, forward differences (less accurate: ~1e-7)",
                         time.perf_counter() - t, f"{rf['runs']} runs"))
    if full:
        chains = [[{"inclination": math.radians(d), "eps1": float(e)}
                   for e in chain_eps(0.6, 61, d)] for d in (7.5, 10, 15, 20, 30, 45, 60, 75)]
        problem = two_bar_problem(PROSEDS, labels=False)
        serial = sweep(problem, chains, workers=0).wall_seconds
        par = sweep(problem, chains, workers=2).wall_seconds
        rows.append(WallTime("Fig. 5 grid (8 × 61, continuation), 1 process", serial))
        rows.append(WallTime("Fig. 5 grid, 2 worker processes", par,
                             f"speed-up {serial / par:.2f}"))
    return rows
