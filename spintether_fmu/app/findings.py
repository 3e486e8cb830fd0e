"""The sentences of the reproduction report that state a finding, written from the computed
numbers: each function takes results of the analysis layer (or the few numbers it needs)
and chooses its wording from the comparisons it makes, so a changed number changes, or
removes, the sentence. The published statements compared with are
:data:`spintether_fmu.cosim.published.CLAIMS`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..cosim.published import (CLAIMS, FORMATION_HALF_CONE_ANGLE_DEG,
                               FORMATION_INERTIA_RATIO, FORMATION_INERTIAS_KG_KM2,
                               FORMATION_MINIMUM_SPIN_RATIO, PERIODIC_SOLUTION_RANGE,
                               PROSEDS_MASS_RATIOS, PROSEDS_UNSTABLE_PAIRS, Claim,
                               printed_decimals, rounding_agrees)

__all__ = [
    "paper_says", "monotone", "printed_digits_finding", "misprint_finding",
    "appendix_finding", "orbit_shape_finding", "unstable_pairs_finding",
    "lateral_maximum_finding", "failures_finding", "real_pairs_finding",
    "sigma_peak_findings", "one_bar_finding", "damping_finding", "modulation_finding",
    "orbit_normal_finding", "index_sum_finding", "slides_case_finding",
    "fast_spin_finding", "half_cone_finding", "minimum_spin_finding",
    "five_body_finding", "stability_map_finding",
]

#: a pair's σ (or any relative quantity) below this fraction is "nearly constant"
NEARLY_CONSTANT = 0.1
#: max |φ2| / max |φ1| below this is "very small"
SMALL_ANGLE_RATIO = 0.05
#: the averaged spin plane "follows" the full model's if they stay this close [deg]
FOLLOWS_DEG = 5.0


def paper_says(claim: Claim) -> str:
    """The sentence quoting a source's statement.

    Parameters
    ----------
    claim : Claim

    Returns
    -------
    str
        ``The paper (text after eq. (15), Fig. 4) states that ….``
    """
    return f"The {claim.source.document} ({claim.source.location}) states that {claim.statement}."


def monotone(values: Sequence[float], increasing: bool = True) -> bool:
    """Whether ``values`` strictly increase (or decrease).

    Parameters
    ----------
    values : sequence of float
    increasing : bool

    Returns
    -------
    bool
        False for fewer than two values or any NaN.
    """
    v = np.asarray(values, float)
    if len(v) < 2 or not np.all(np.isfinite(v)):
        return False
    d = np.diff(v)
    return bool(np.all(d > 0) if increasing else np.all(d < 0))


def _yes(flag: bool, yes: str, no: str) -> str:
    return yes if flag else no


def _degrees(values: Sequence[float]) -> str:
    return ", ".join(f"{v:g}°" for v in values)


# ---- section 2: periodic solutions -----------------------------------------------------

def printed_digits_finding(coefficients, rounded_masses) -> str:
    """How the printed ProSEDS coefficients relate to ours: cut or rounded, and with which
    mass ratios.

    Parameters
    ----------
    coefficients : list of CoefficientComparison
        With the unrounded mass ratios.
    rounded_masses : list of CoefficientComparison
        With the paper's rounded δ1, δ2.

    Returns
    -------
    str
    """
    n = len(coefficients)
    cut = [c for c in coefficients if c.truncated]
    rounded = [c for c in coefficients if c.rounded]
    if len(cut) > len(rounded):
        how = (f"{len(cut)} of the {n} printed numbers are our exact values *cut* (not "
               f"rounded) to the printed digits (rounded, {len(rounded)} would agree)")
        examples = [c for c in cut if not c.rounded][:4]
    else:
        how = (f"{len(rounded)} of the {n} printed numbers are our exact values rounded to "
               f"the printed digits (cut, {len(cut)} would agree)")
        examples = [c for c in rounded if not c.truncated][:4]
    shown = ", ".join(f"{c.ours:.7g} → {c.printed}" for c in examples)
    r_cut = [c for c in rounded_masses if c.truncated]
    d1, d2 = PROSEDS_MASS_RATIOS.values
    if len(r_cut) < len(cut):
        lost = [(c, r) for c, r in zip(coefficients, rounded_masses)
                if c.truncated and not r.truncated][:2]
        masses = (f"whereas with the printed δ1 = {d1}, δ2 = {d2} only {len(r_cut)} are (e.g. "
                  + " and ".join(f"{r.ours:.7g} for the printed {r.printed}"
                                 for _, r in lost) + ")")
    else:
        masses = (f"and the printed δ1 = {d1}, δ2 = {d2} match as many ({len(r_cut)}): the "
                  "digits do not tell which mass ratios the paper used")
    return (f"With the unrounded ProSEDS masses (δ1 = 10/20.4, δ2 = 2/20.4) {how}"
            + (f" — e.g. {shown} —" if shown else "") + f" {masses}.")


def misprint_finding(coefficients, readings, scale_checks) -> str | None:
    """The printed numbers that do not match, with the reading that does.

    Parameters
    ----------
    coefficients : list of CoefficientComparison
    readings : list of (float or None)
        :func:`spintether_fmu.cosim.periodic_solutions.misprint_reading` of each
        comparison (None where it matches or no reading fits).
    scale_checks : list of ScaleCheck

    Returns
    -------
    str or None
        None when every printed number matches at its printed scale.
    """
    items = []
    for c, reading in zip(coefficients, readings):
        if c.truncated:
            continue
        where = f"{c.printed} in {c.term.label} ({c.term.source.location})"
        if reading is not None:
            items.append(f"{where} should read {reading} (ours, {c.ours:.4g}, cut to its "
                         "digits: the decimal point is one place off)")
        else:
            items.append(f"{where} does not match ours ({c.ours:.6g}) in any reading")
    for s in scale_checks:
        if s.matches_printed_scale < s.numbers and s.matches_fitting_scale == s.numbers:
            items.append(f"the {s.numbers} numbers of the terms printed with the factor "
                         f"{s.printed_scale:.0e} ({s.equation}) match ours at "
                         f"{s.fitting_scale:.0e} ({s.matches_printed_scale} of {s.numbers} at "
                         f"the printed factor): the printed factor is "
                         f"{s.printed_scale / s.fitting_scale:.0f} times too large")
    if not items:
        return None
    return (f"{len(items)} print or OCR error{'s' if len(items) > 1 else ''}: "
            + "; ".join(items) + ".")


def appendix_finding(comparisons) -> str:
    """Whether our orbit's ε², ε³ coefficients equal the Appendix formulas.

    Parameters
    ----------
    comparisons : list of AppendixComparison

    Returns
    -------
    str
    """
    worst = max(abs(c.relative_difference) for c in comparisons)
    off = [c.name for c in comparisons if abs(c.relative_difference) > 1e-6]
    if not off:
        return (f"All {len(comparisons)} Appendix coefficients equal ours to "
                f"{worst:.0e} (relative): the Appendix formulas hold.")
    return (f"{', '.join(off)} differ from ours by more than 1e-6 (relative; largest "
            f"{worst:.1e}); the others agree.")


def orbit_shape_finding(proseds, uniform, inclination_cases, current_cases) -> str:
    """The paper's description of Figs. 4 and 7 checked on our exact orbits.

    Parameters
    ----------
    proseds, uniform : list of OrbitShape
        Fig. 4 and Fig. 7: first the ``inclination_cases``, then the ``current_cases``.
    inclination_cases, current_cases : list of (float, float)
        (i [deg], ε).

    Returns
    -------
    str
    """
    n = len(inclination_cases)
    by_i, by_eps = proseds[:n], proseds[n:]
    theta1_swing = max(s.theta1_range / (2 * s.phi1_max) for s in proseds)
    checks = {
        "|θ1| decreases with inclination": monotone([abs(s.theta1_mean) for s in by_i],
                                                    increasing=False),
        "|θ1| grows with ε": monotone([abs(s.theta1_mean) for s in by_eps]),
        "max |θ2| grows with inclination": monotone([s.theta2_max for s in by_i]),
        "max |θ2| grows with ε": monotone([s.theta2_max for s in by_eps]),
        "max |φ1| grows with inclination": monotone([s.phi1_max for s in by_i]),
        "max |φ1| grows with ε": monotone([s.phi1_max for s in by_eps]),
    }
    phi2_proseds = max(s.phi2_max / s.phi1_max for s in proseds)
    phi2_uniform = max(s.phi2_max / s.phi1_max for s in uniform)
    constant = theta1_swing < NEARLY_CONSTANT
    small = phi2_proseds < SMALL_ANGLE_RATIO
    failed = [k for k, ok in checks.items() if not ok]
    ours = (f"Our exact orbits (at ε = {inclination_cases[0][1]:g} for i = "
            f"{_degrees([c[0] for c in inclination_cases])}; at i = {current_cases[0][0]:g}° "
            f"for ε = {', '.join(f'{c[1]:g}' for c in current_cases)}): θ1 varies over an orbit "
            f"by at most {theta1_swing:.1%} of φ1's swing "
            + _yes(constant, "(nearly constant)", "(not nearly constant)")
            + "; " + "; ".join(f"{k}: {'yes' if ok else 'no'}" for k, ok in checks.items())
            + f"; max |φ2| is at most {phi2_proseds:.1%} of max |φ1| "
            + _yes(small, "(very small).", "(not small)."))
    verdict = _yes(not failed and constant and small,
                   "The description of Fig. 4 holds for our exact orbits.",
                   "The description of Fig. 4 does not hold in full: "
                   + ", ".join(failed + ([] if constant else ["θ1 nearly constant"])
                               + ([] if small else ["φ2 very small"])) + " fails.")
    pairs = [(u.tip_swing / p.tip_swing) for u, p in zip(uniform, proseds)]
    larger = min(pairs) > 1
    fig7 = (f"Uniform tether (Fig. 7): the tip's out-of-plane swing is "
            f"{min(pairs):.1f}–{max(pairs):.1f} times ProSEDS's at the same i and ε, and max "
            f"|φ2| reaches {phi2_uniform:.0%} of max |φ1| — "
            + _yes(larger and phi2_uniform >= SMALL_ANGLE_RATIO,
                   "larger deviations and a φ2 that is no longer small, as the paper says.",
                   "not the larger deviations with a non-small φ2 the paper describes."))
    return " ".join([paper_says(CLAIMS["fig4"]), ours, verdict, fig7])


# ---- section 3: ProSEDS multipliers ----------------------------------------------------------

def unstable_pairs_finding(summaries, reciprocal_error: float, finer_step_error: float,
                           variational_error: float | None, max_determinant_error: float,
                           check_rigid_distance: float, beyond: float) -> str:
    """The number of unstable pairs and the behaviour of the rigid-body pairs, against the
    paper's two unstable pairs, with the checks that rule out a numerical cause.

    Parameters
    ----------
    summaries : list of InclinationSummary
    reciprocal_error, finer_step_error, variational_error, max_determinant_error : float
        :class:`spintether_fmu.cosim.tether_floquet.ProsedsMultipliers` checks (the first
        three at one point decide whether the rigid pairs' sign is settled).
    check_rigid_distance : float
        The rigid pairs' smallest ``| |λ| − 1 |`` at the point of the checks.
    beyond : float
        Largest ε1 sin i of the chains.

    Returns
    -------
    str
    """
    claimed = PROSEDS_UNSTABLE_PAIRS.value
    counts = sorted({n for s in summaries for n in s.pairs_inside})
    rigid = [x for s in summaries for x in s.sigma_rigid]
    rigid_stable = all(x < 0 for x in rigid)
    one_growing = all(min(s.sigma_rigid) < 0 < max(s.sigma_rigid) for s in summaries)
    agree = counts == [claimed] and one_growing
    head = _yes(agree, "**Agreement with the paper (ProSEDS).**",
                "**Disagreement with the paper (ProSEDS).**")
    range_end = PERIODIC_SOLUTION_RANGE.value
    count_text = ("at every inclination and current" if len(counts) == 1
                  else "depending on inclination and current")
    unstable_modes = {}
    for s in summaries:
        labels = [lab for lab, x in zip(("lateral in-plane", "lateral out-of-plane"),
                                        s.sigma_lateral) if x > 0]
        labels += [lab for lab, x in zip(("rigid in-plane", "rigid out-of-plane"),
                                          s.sigma_rigid) if x > 0]
        unstable_modes.setdefault(", ".join(labels) or "none", []).append(s.inclination_deg)
    modes = "; ".join(f"{lab} (i = {_degrees(incs)})" for lab, incs in unstable_modes.items())
    ours = (f"Within the paper's range (ε sin i ≤ {range_end:g}) our exact computation has "
            f"{' or '.join(f'**{c}**' for c in counts)} unstable pair"
            f"{'s' if counts != [1] else ''} {count_text}; the pairs with σ > 0: {modes}. ")
    if rigid_stable:
        ours += (f"Both rigid-body pairs have σ < 0 (|λ| < 1), |σ| from {min(map(abs, rigid)):.0e}"
                 f" to {max(map(abs, rigid)):.0e}, against ±(π/9) ci s²i of the one-bar model.")
    elif one_growing:
        ours += "One rigid-body pair grows and one decays at every inclination."
    else:
        ours += "The rigid-body pairs are not one growing, one decaying at every inclination."
    spread = max((s.sigma_rigid_spread for s in summaries
                  if math.isfinite(s.sigma_rigid_spread)), default=float("nan"))
    errors = {"multipliers at −ε against the reciprocals of those at +ε": reciprocal_error,
              "a 4× finer step (relative)": finer_step_error}
    if variational_error is not None:
        errors["the variational equations integrated independently (SciPy DOP853 with the "
               "FMU's exact Jacobian; relative)"] = variational_error
    numerical = max(errors.values()) < 0.01 * check_rigid_distance
    evidence = ("Evidence that this is not numerical: " if not agree else "Checks: ") + (
        (f"σ of the rigid pairs varies by at most {spread:.1%} for 0 < ε ≤ 0.4 (the ε³ "
         "law); " if math.isfinite(spread) else "")
        + "; ".join(f"{k}: {v:.0e}" for k, v in errors.items())
        + " (i = 45°, ε1 = 0.3) — "
        + _yes(numerical, "all below 1% of the rigid pairs' distance from the unit circle "
                          f"there ({check_rigid_distance:.0e})",
               "not all below 1% of the rigid pairs' distance from the unit circle there "
               f"({check_rigid_distance:.0e}): the sign of their σ is not settled "
               "numerically")
        + f"; |det M − 1| ≤ {max_determinant_error:.0e} over the whole sweep.")
    cause = ""
    if not agree and rigid_stable:
        out_sigma = [abs(s.sigma_rigid[1]) for s in summaries]
        lo, hi = min(out_sigma) ** (1 / 3), max(out_sigma) ** (1 / 3)
        cause = (" A plausible cause: the paper's monodromy used an ε⁵ expansion of the orbit "
                 "(its text after Fig. 6); an O(ε⁶) error exceeds the rigid pairs' |σ| ε³ "
                 f"beyond ε ≈ |σ|^(1/3) = {lo:.2f}–{hi:.2f}.")
    more = [s for s in summaries if any(n > max(counts) for n in s.pairs_beyond)
            or s.real_beyond]
    beyond_text = ""
    if more:
        beyond_text = (f" Beyond the paper's range (to ε sin i = {beyond:g}): "
                       + "; ".join(f"i = {s.inclination_deg:g}°: up to "
                                   f"{max(s.pairs_beyond)} unstable pairs"
                                   + (", real pairs" if s.real_beyond else "")
                                   for s in more) + ".")
    return " ".join([head, paper_says(CLAIMS["unstable pairs"]), ours, evidence]) + cause \
        + beyond_text


def lateral_maximum_finding(summaries, beyond: float) -> str:
    """Where the lateral out-of-plane modulus has a maximum followed by a decrease.

    Parameters
    ----------
    summaries : list of InclinationSummary
    beyond : float
        Largest ε1 sin i of the chains.

    Returns
    -------
    str
    """
    inside = [s.inclination_deg for s in summaries if s.peak_inside.interior]
    outside = [s.inclination_deg for s in summaries
               if not s.peak_inside.interior and s.peak_all.interior]
    none = [s.inclination_deg for s in summaries if not s.peak_all.interior]
    parts = []
    if inside:
        parts.append(f"a maximum followed by a decrease inside the paper's range at i = "
                     f"{_degrees(inside)}")
    if outside:
        parts.append(f"a maximum only beyond it (up to ε sin i = {beyond:g}) at i = "
                     f"{_degrees(outside)}")
    if none:
        parts.append(f"no maximum up to ε sin i = {beyond:g} (|λ| still growing at the "
                     f"chain's end) at i = {_degrees(none)}")
    return (paper_says(CLAIMS["fig5b"]) + " Our lateral out-of-plane pair has "
            + "; ".join(parts) + " (table: location of the maximum inside and beyond the "
            "paper's range; grid resolution: the ε step of the chain).")


def failures_finding(failures) -> str | None:
    """The failed grid points (at most five shown), or None if there are none.

    Parameters
    ----------
    failures : list of (dict, dict)
        (grid point, record).

    Returns
    -------
    str or None
    """
    if not failures:
        return None
    return (f"{len(failures)} grid points failed: "
            + "; ".join(f"{p} ({r['status']}: {r.get('error', '')[:80]})"
                        for p, r in failures[:5]))


# ---- section 3: uniform tether --------------------------------------------------------------

def real_pairs_finding(chains) -> str:
    """Real multiplier pairs of the heavy uniform tethers against the paper's Fig. 8.

    Parameters
    ----------
    chains : list of UniformChain
        The Fig. 8 cases.

    Returns
    -------
    str
    """
    found = []
    for c in chains:
        real = c.real
        if real.any():
            e = float(c.eps[real][0])
            found.append(f"δ = {c.delta:g}, i = {c.inclination_deg:g}°: first at ε = {e:.3g} "
                         f"(ε sin i = {e * math.sin(math.radians(c.inclination_deg)):.2f})")
    ours = (f"Ours: real pairs in {len(found)} of {len(chains)} cases"
            + (": " + "; ".join(found) if found else "") + ".")
    return paper_says(CLAIMS["fig8"]) + " " + ours


def _ordered(cases, summaries, key, value, increasing) -> bool:
    pts = sorted((key(c), s[value]) for c, s in zip(cases, summaries))
    return monotone([v for _, v in pts], increasing)


#: (claim, what, key, summary value, increasing, wording) of the σ-peak comparisons
_PEAK_CHECKS = {
    "fig9": [("fig9 peak current", lambda c: c.delta, "peak_eps", True,
              "the peak ε rises with δ"),
             ("fig9 peak size", lambda c: c.delta, "peak_sigma", False,
              "the peak σ grows as δ decreases")],
    "fig10": [("fig10", lambda c: -c.inclination_deg, "peak_sigma", True,
               "the peak σ grows as i decreases"),
              ("fig10", lambda c: -c.inclination_deg, "peak_eps", True,
               "the peak ε rises as i decreases")],
}


def sigma_peak_findings(fig9, fig10) -> list[str]:
    """The lateral σ peaks of Figs. 9 and 10 against the paper's statements, the rigid σ,
    and where continuation ended before the paper's range.

    Parameters
    ----------
    fig9, fig10 : list of UniformChain
        Fig. 9 (δ varies) and Fig. 10 (i varies).

    Returns
    -------
    list of str
    """
    out = []
    for figure, cases in (("fig9", fig9), ("fig10", fig10)):
        pairs = [(c, c.summary) for c in cases if c.summary is not None]
        if len(pairs) < 2:
            continue
        cs, ss = zip(*pairs)
        by_claim: dict[str, list[str]] = {}
        for claim, key, value, increasing, wording in _PEAK_CHECKS[figure]:
            ok = _ordered(cs, ss, key, value, increasing)
            by_claim.setdefault(claim, []).append(f"{wording}: {'yes' if ok else 'no'}")
        for claim, parts in by_claim.items():
            out.append(paper_says(CLAIMS[claim]) + " Ours: " + "; ".join(parts) + ".")
        ends = [c for c, s in pairs if s["peak_at_end"]]
        if ends:
            out.append("The peak is at the last solved point for "
                       + ", ".join(f"δ = {c.delta:g}, i = {c.inclination_deg:g}°" for c in ends)
                       + ": a higher one may lie beyond.")
    chains = list({id(c): c for c in list(fig9) + list(fig10)}.values())
    solved = [c for c in chains if c.summary is not None]
    if solved:
        out.append(_yes(all(c.summary["rigid_sigma"] > 0 for c in solved),
                        "The uniform tether's rigid out-of-plane pair is unstable (σ > 0 at "
                        "low ε) in every case, as the paper says.",
                        "The uniform tether's rigid out-of-plane pair is not unstable in "
                        "every case."))
    spreads = [c.summary["rigid_spread"] for c in solved
               if math.isfinite(c.summary["rigid_spread"])]
    if spreads:
        out.append(paper_says(CLAIMS["rigid sigma"]) + f" Ours: the rigid σ varies by at most "
                   f"{max(spreads):.1%} for ε sin i ≤ {PERIODIC_SOLUTION_RANGE.value / 6:g} — "
                   + _yes(max(spreads) < NEARLY_CONSTANT, "nearly constant.",
                          "not nearly constant."))
    short = [c for c in solved if c.summary["last_eps"] < c.paper_range_end * (1 - 1e-9)]
    if short:
        out.append("Continuation of the symmetric periodic orbit ended before the paper's "
                   f"range (ε sin i = {PERIODIC_SOLUTION_RANGE.value:g}) for "
                   + "; ".join(f"δ = {c.delta:g}, i = {c.inclination_deg:g}° (last orbit at "
                               f"ε = {c.summary['last_eps']:.3g} of {c.paper_range_end:.3g}; "
                               f"first failure: {_first_error(c)})" for c in short)
                   + ": there the paper's results rest on its truncated expansion alone.")
    return out


def _first_error(chain) -> str:
    for r in chain.records:
        if r["status"] != "ok":
            return r.get("error", r["status"]).split(":")[0]
    return "no error recorded"


# ---- section 4: one-bar ---------------------------------------------------------------------

def one_bar_finding(rows) -> str:
    """Whether σ/(π/9 ci s²i) of the one-bar pairs tends to ±1 as ε → 0.

    Parameters
    ----------
    rows : list of OneBarSigma

    Returns
    -------
    str
    """
    out_dev = [[abs(v - 1) for v in r.out_of_plane] for r in rows]
    first = max(d[0] for d in out_dev)
    last = max(d[-1] for d in out_dev)
    tends = first < last / 10
    pair = max(abs(a + b) for r in rows for a, b in zip(r.out_of_plane, r.in_plane))
    det = max(r.max_determinant_error for r in rows)
    return (f"σ of the out-of-plane pair over (π/9) ci s²i differs from 1 by at most "
            f"{first:.0e} at ε = {rows[0].eps[0]:g} and {last:.0e} at ε = {rows[0].eps[-1]:g}"
            + _yes(tends, ", shrinking as ε → 0: the asymptotic law of Ref. 8 holds",
                   ", not shrinking as ε → 0")
            + f"; the in-plane pair gives the opposite value (sum at most {pair:.0e}); "
            f"|det M − 1| ≤ {det:.0e}.")


# ---- section 5: extensions ------------------------------------------------------------------

def damping_finding(damping, damped_modes) -> str:
    """What hinge damping does to the lateral and rigid pairs.

    Parameters
    ----------
    damping : list of ExtensionCase
        c = 0 first.
    damped_modes : list of DampedLinearization

    Returns
    -------
    str
    """
    undamped, strongest = damping[0], damping[-1]
    rigid_rate = max(m.rigid_rate for m in damped_modes)
    lateral_rate = min(m.lateral_rate for m in damped_modes)
    modes = (f"At ε = 0 the damped linearization's rigid librations have |Re s| ≤ "
             f"{rigid_rate:.0e} "
             + _yes(rigid_rate < 1e-9, "(undamped: damping acts on the bending only)",
                    "(damped too)")
             + f" and its lateral modes decay at rates ≥ {lateral_rate:.2g}.")
    growth = (strongest.max_modulus - 1) / (undamped.max_modulus - 1)
    effect = ("removes most of the lateral growth" if growth < 0.1 else
              "reduces the lateral growth" if growth < 1 else "does not reduce the growth")
    went = (" → ".join(f"{c.max_modulus:.6f} (c = {c.value:g})" for c in damping))
    rigid = " → ".join(f"{c.max_rigid_out:.8f}" for c in damping)
    destabilized = undamped.max_rigid_out <= 1 and any(c.max_rigid_out > 1 + 1e-9
                                                       for c in damping[1:])
    rigid_text = _yes(
        undamped.max_rigid_out <= 1,
        "the rigid out-of-plane pair, weakly stable without damping, "
        + _yes(destabilized, "becomes unstable with damping: the orbit stays unstable, now "
                             "through the libration.", "stays stable."),
        "the rigid out-of-plane pair is unstable with and without damping.")
    stable = [c.value for c in damping[1:] if c.stable]
    verdict = _yes(bool(stable), f"Ours: the orbit is stable for c = "
                                 f"{', '.join(map(str, stable))}.",
                   f"Ours: the orbit stays unstable for every c up to {strongest.value:g}; "
                   + _yes(growth < 1, "damping reduces the instability but does not remove "
                                      "it.", "damping does not reduce the instability."))
    return (modes + f" The largest |λ| over the ε range goes {went}; the rigid out-of-plane "
            f"pair's largest modulus goes {rigid}. So damping {effect}, but {rigid_text} "
            + paper_says(CLAIMS["damping"]) + " " + verdict)


def modulation_finding(modulation) -> str:
    """What a current modulated at 2ν does to the multipliers.

    Parameters
    ----------
    modulation : list of ExtensionCase
        k = 0 first.

    Returns
    -------
    str
    """
    largest = ", ".join(f"{c.max_modulus:.6f} (k = {c.value:g})" for c in modulation)
    rigid = ", ".join(f"{c.max_rigid_out:.8f}" for c in modulation)
    grows = monotone([c.max_modulus for c in modulation])
    destabilized = [c.value for c in modulation[1:] if c.max_rigid_out > 1 + 1e-9]
    if destabilized and modulation[0].max_rigid_out <= 1:
        libration = (f"the rigid out-of-plane libration (frequency 2, in resonance with the "
                     f"2ν modulation) becomes unstable from k = {destabilized[0]:g} on")
    else:
        libration = "the rigid out-of-plane libration's stability does not change"
    return (paper_says(CLAIMS["modulation"]) + f" Ours: largest |λ| {largest} — "
            + _yes(grows, "growing with k", "not growing steadily with k")
            + f"; rigid out-of-plane pair {rigid}: {libration}.")


# ---- section 6: spin plane -----------------------------------------------------------------

def orbit_normal_finding(residuals) -> str:
    """Whether Newton stays at ±k_O.

    Parameters
    ----------
    residuals : list of (float, float)
        (e, largest residual or displacement).

    Returns
    -------
    str
    """
    worst = max(r for _, r in residuals)
    return _yes(worst < 1e-12,
                f"Newton from ±k_O stays there at every e and true anomaly (largest residual "
                f"or displacement {worst:.0e}): they are equilibria.",
                f"Newton from ±k_O moves away (up to {worst:.1e}).")


def index_sum_finding(points) -> str:
    """The Lefschetz index sum of the fixed points against the sphere's Euler
    characteristic.

    Parameters
    ----------
    points : list of MapFixedPoint

    Returns
    -------
    str
    """
    total = sum(p.index for p in points)
    return f"index sum = {total} " + _yes(
        total == 2, "(the Euler characteristic of the sphere, as the Lefschetz fixed-point "
                    "theorem requires).",
        "(not the sphere's Euler characteristic 2: fixed points were missed or are "
        "degenerate).")


def slides_case_finding(case) -> str:
    """A slides case's behaviour against our classification.

    Parameters
    ----------
    case : CaseClassification

    Returns
    -------
    str
    """
    from ..cosim.spin_plane_equilibria import equivalent_angles

    label = case.case.behaviour
    fp = case.fixed_point
    if fp is None:
        return (f"Case {case.name} ('{label}'): neither the one- nor the two-orbit map has a "
                "fixed point within 5° of its start.")
    expected = {"stable equilibrium": (1, "elliptic"), "unstable equilibrium": (1, "hyperbolic"),
                "periodic orbit": (2, None)}.get(label)
    ok = expected is not None and case.orbits == expected[0] and (
        expected[1] is None or fp.kind == expected[1])
    angles = f"({fp.theta_deg:.2f}°, {fp.beta_deg:.2f}°)"
    where = f"(θ, β) = {angles}"
    if case.orbits == 2:
        eq = equivalent_angles(fp.theta_deg, fp.beta_deg)
        text = (f"Case {case.name} is not a fixed point of the one-orbit map but of the "
                f"two-orbit map: the spin plane alternates between {where}"
                + (f" and ({case.image[0]:.2f}°, {case.image[1]:.2f}°)" if case.image else "")
                + f" — {angles} is ({eq[0]:.2f}°, {eq[1]:.2f}°) in the slides' equivalent "
                f"angles — a periodic orbit of period two orbits, {fp.kind}")
    else:
        text = (f"Case {case.name} lies {case.distance_deg:.2f}° from a fixed point of the "
                f"one-orbit map at {where}, {fp.kind}")
    return text + _yes(ok, f": the slides' '{label}'.", f": not the slides' '{label}'.")


def fast_spin_finding(check, case_name: str = "I") -> str:
    """How far the full model is from the averaged one at a slides case.

    Parameters
    ----------
    check : FastSpinCheck
    case_name : str

    Returns
    -------
    str
    """
    follows = check.max_angle_deg < FOLLOWS_DEG
    return (f"Caveat: at Ω = {check.spin_rate:g}, e = {check.eccentricity:g} the fast-spin "
            f"ratio Ω²/K is {check.ratio_at_perigee:.3g} at perigee (the averaging needs it "
            f"≫ 1); from case {case_name}'s start the full model (SpinningTether) and the "
            f"averaged one differ by up to {check.max_angle_deg:.1f}° in {check.orbits} orbits"
            + _yes(follows, ": the averaged model follows the full one here.",
                   ": the averaged model does not represent the full one here, and these are "
                   "properties of the averaged model."))


# ---- section 7: formation -----------------------------------------------------------------

def half_cone_finding(rows, reference: dict) -> str:
    """Our half-cone angles, inertias and k_t against the thesis's printed digits.

    Parameters
    ----------
    rows : list of HalfConeAngle
    reference : dict
        The FMU's calculated parameters of the reference case.

    Returns
    -------
    str
    """
    same = [r.case for r in rows
            if rounding_agrees(r.ours_deg, 0.0, r.thesis_deg, printed_decimals(
                FORMATION_HALF_CONE_ANGLE_DEG[r.case].value))]
    i_t, i_a = FORMATION_INERTIAS_KG_KM2.values
    ours_i = (reference["inertia_transverse"] / 1e6, reference["inertia_axial"] / 1e6)
    inertias = math.isclose(ours_i[0], i_t, rel_tol=1e-9) and math.isclose(ours_i[1], i_a,
                                                                           rel_tol=1e-9)
    k_ok = round(reference["k_t"], 4) == FORMATION_INERTIA_RATIO.value
    return (f"Φ equals the thesis's to its printed decimals in {len(same)} of {len(rows)} "
            f"cases; I_t, I_a {_yes(inertias, 'equal', 'differ from')} the thesis's "
            f"({FORMATION_INERTIAS_KG_KM2.source.location}); k_t "
            f"{_yes(k_ok, 'equals', 'differs from')} its {FORMATION_INERTIA_RATIO.value} "
            f"({FORMATION_INERTIA_RATIO.source.location}).")


def minimum_spin_finding(approximate: float, five_body: float) -> str:
    """The five-body minimum spin for taut tethers against the thesis's estimate.

    Parameters
    ----------
    approximate, five_body : float
        √(1 + 2 m_e/m_s) and the five-body statics' minimum |ν̂_s| (m_e/m_s = 0.5).

    Returns
    -------
    str
    """
    printed = FORMATION_MINIMUM_SPIN_RATIO
    same = math.isclose(approximate, printed.value, rel_tol=1e-9)
    return (f"Minimum spin for taut tethers, m_e/m_s = 0.5: the thesis estimates about "
            f"√2 = {printed.value:.4f} times the orbital rate ({printed.source.location}); "
            f"√(1 + 2m_e/m_s) = {approximate:.4f} "
            + _yes(same, "is that estimate", "differs from it")
            + "; the five-body statics (all nine tensions > 0 over a spin turn) need "
            f"|ν̂_s| ≥ {five_body:.4f}, {five_body / printed.value - 1:+.0%} relative to it.")


def five_body_finding(largest_away: float, near_one, alignment: float, steps: int,
                      count: int) -> str:
    """The five-body multipliers away from +1 and the pair at +1.

    Parameters
    ----------
    largest_away : float
        Largest |λ| farther than 0.05 from +1.
    near_one : numpy.ndarray
        The multipliers within 0.05 of +1.
    alignment : float
        |cos| between the eigenvectors of the two multipliers nearest +1.
    steps : int
        Exponential steps of the monodromy.
    count : int
        Number of multipliers.

    Returns
    -------
    str
    """
    on_circle = abs(largest_away - 1) < 1e-3
    moduli = ", ".join(f"{abs(x):.4f}" for x in near_one)
    return (f"All {count} multipliers: largest modulus away from +1 = {largest_away:.6f} "
            + _yes(on_circle, "(on the unit circle to 1e-3: the attitude, shape and axial "
                              "modes are neutrally stable)",
                   f"(off the unit circle, with {steps} exponential steps per spin period)")
            + f"; the multipliers at +1 (moduli {moduli}) have eigenvectors with |cos| = "
            f"{alignment:.4f} "
            + _yes(alignment > 0.99, "(nearly parallel: a neutral Jordan block, e.g. spin "
                                     "phase and spin rate, a spin-rate change making the "
                                     "phase drift linearly).",
                   "(independent eigenvectors).")
            + " The rigid-body polynomial is the rigid limit of the elastic five-body model.")


def stability_map_finding(spans, slack_next: list[bool]) -> str | None:
    """The spin ratios meeting every criterion, against the thesis's conclusion on L/D and
    spin rate.

    Parameters
    ----------
    spans : list of (float, float, float, int)
        :meth:`spintether_fmu.cosim.formation_stability.StabilityMap.good_spans`.
    slack_next : list of bool
        Per span: whether the next slower spin on the grid leaves a tether slack.

    Returns
    -------
    str or None
        None if no grid point meets every criterion.
    """
    if not spans:
        return None
    listed = "; ".join(f"L/D = {ld:g}: {lo:.2f} … {hi:.2f}" for ld, lo, hi, _ in spans)
    counts = [n for *_, n in spans]
    grows = all(b >= a for a, b in zip(counts, counts[1:]))
    at_slack = all(slack_next)
    return (f"Spin ratios meeting every criterion (stable, taut, axis within 2° of nadir), "
            f"per L/D: {listed}. " + paper_says(CLAIMS["formation map"]) + " Ours: the set "
            + _yes(grows, "widens (or stays) as L/D grows", "does not widen steadily with L/D")
            + ", and toward slower spin it ends "
            + _yes(at_slack, "where a tether goes slack, at every L/D: agreement.",
                   "before a tether goes slack at some L/D: no full agreement.")
            + " (The thesis plots against the spin relative to its stroboscopic frame, "
            "ν̂ = ν_s/ω_c + 1, eq. 4.42.)")
