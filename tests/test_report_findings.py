"""The report's findings are computed: each conclusion function of
spintether_fmu.app.findings is fed the numbers of a result and then changed numbers, and its
sentence must change with them (or disappear). No FMU runs here: the inputs are the
analysis layer's dataclasses filled by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.app import findings
from spintether_fmu.cosim.formation_stability import HalfConeAngle, StabilityMap
from spintether_fmu.cosim.periodic_solutions import (CoefficientComparison, OrbitShape,
                                                     misprint_reading, printed_scale_checks)
from spintether_fmu.cosim.published import (FORMATION_HALF_CONE_ANGLE_DEG,
                                            PROSEDS_PERIODIC_SOLUTION, SLIDES_CASES)
from spintether_fmu.cosim.spin_plane_equilibria import (CaseClassification, FastSpinCheck,
                                                        MapFixedPoint, equivalent_angles)
from spintether_fmu.cosim.tether_floquet import (LATERAL, RIGID, DampedLinearization,
                                                 ExtensionCase, InclinationSummary,
                                                 LateralPeak, OneBarSigma, UniformChain)


# ---- paper eqs. (12)-(15): how the printed coefficients relate to ours -------------------

TERM = PROSEDS_PERIODIC_SOLUTION[0]                  # θ1: ε ci, printed −11867


def comparison(printed, ours, truncated, rounded, term=TERM):
    return CoefficientComparison(term, printed, ours, 0.0, truncated, rounded)


def test_printed_digits_finding_says_cut_or_rounded_as_the_comparison_says():
    """Eqs. (12)-(15): the verdict 'cut (not rounded)' stands only while more printed
    numbers agree cut than rounded; reversed counts give 'rounded'."""
    cut = [comparison(-11867, -11867.7, True, False), comparison(996.8, 996.809, True, True)]
    rounded = [comparison(-11867, -11867.4, False, True),
               comparison(996.8, 996.809, True, True), comparison(2.5, 2.46, False, True)]
    text = findings.printed_digits_finding(cut, cut)
    assert "*cut* (not rounded)" in text and "2 of the 2" in text
    assert "-11867.7 → -11867" in text and "match as many" in text
    other = findings.printed_digits_finding(rounded, rounded)
    assert "*cut*" not in other and "3 of the 3 printed numbers are our exact values rounded" \
        in other


def test_printed_digits_finding_names_the_mass_ratios_that_fit():
    """Eqs. (12)-(15) with the paper's rounded δ1 = 0.49, δ2 = 0.098: fewer matches than
    with the unrounded ones are reported with an example; as many, as undecided."""
    unrounded = [comparison(996.8, 996.809, True, True)]
    worse = [comparison(996.8, 996.741, False, False)]
    assert "only 0 are (e.g. 996.741 for the printed 996.8)" in \
        findings.printed_digits_finding(unrounded, worse)
    assert "do not tell which mass ratios" in findings.printed_digits_finding(unrounded,
                                                                              unrounded)


def test_misprint_finding_appears_only_for_a_mismatch():
    """Eq. (12): the printed −5.92 against ours −59.24 is reported with the reading −59.2;
    if ours matched the print, no misprint sentence is written."""
    term = PROSEDS_PERIODIC_SOLUTION[2]              # [276.8 s²i − 5.92 c²i] ci
    bad = CoefficientComparison(term, -5.92, -59.2388, 2e-7, False, False)
    good = CoefficientComparison(term, -5.92, -5.9238, 2e-7, True, True)
    reading = misprint_reading(bad)
    assert reading == -59.2
    text = findings.misprint_finding([bad], [reading], [])
    assert text.startswith("1 print or OCR error:") and "should read -59.2" in text
    assert findings.misprint_finding([good], [None], []) is None
    assert "does not match ours" in findings.misprint_finding([bad], [None], [])


def test_scale_check_finds_the_factor_the_numbers_fit():
    """Eq. (14): θ2's ε⁴ numbers fit 10⁻⁸, not the printed 10⁻⁶; scaled to the printed
    factor they would match there instead, and the finding would vanish."""
    term = next(t for t in PROSEDS_PERIODIC_SOLUTION if t.printed_scale is not None)
    fits = CoefficientComparison(term, term.printed[0], term.printed[0] + 0.5, 0.0, True, True)
    (check,) = printed_scale_checks([fits])
    assert (check.matches_printed_scale, check.matches_fitting_scale) == (0, 1)
    assert "100 times too large" in findings.misprint_finding([fits], [None], [check])
    at_print = CoefficientComparison(term, term.printed[0], (term.printed[0] + 0.5) * 100,
                                     0.0, False, False)
    (check,) = printed_scale_checks([at_print])
    assert check.matches_printed_scale == 1
    assert "times too large" not in (findings.misprint_finding([at_print], [None], [check])
                                     or "")


# ---- paper Figs. 4 and 7: the orbits' shape ---------------------------------------------

def shape(deg, eps, theta1, phi1, theta2=0.001, phi2=1e-5, tip=0.01):
    return OrbitShape(deg, eps, theta1, tip, tip, theta1, 0.0001, theta2, phi1, phi2,
                      np.zeros((2, 4)))


def test_fig4_finding_follows_the_monotonicity_of_the_orbits():
    """Paper text on Fig. 4: |θ1| decreasing with i, θ2 and φ1 growing with i and ε, φ2
    very small. With |θ1| growing with i instead the description is reported not to hold."""
    inc, cur = [(15, 0.5), (45, 0.5)], [(45, 0.1), (45, 0.5)]
    proseds = [shape(15, 0.5, -0.06, 0.02, 0.0004), shape(45, 0.5, -0.04, 0.04, 0.003),
               shape(45, 0.1, -0.01, 0.01, 0.0001), shape(45, 0.5, -0.04, 0.04, 0.003)]
    uniform = [shape(s.inclination_deg, s.eps, s.theta1_mean * 4, s.phi1_max * 4,
                     phi2=s.phi1_max, tip=0.09) for s in proseds]
    text = findings.orbit_shape_finding(proseds, uniform, inc, cur)
    assert "The description of Fig. 4 holds" in text and "as the paper says" in text
    proseds[1] = shape(45, 0.5, -0.08, 0.04, 0.003)          # |θ1| now grows with i
    text = findings.orbit_shape_finding(proseds, uniform, inc, cur)
    assert "does not hold in full: |θ1| decreases with inclination fails" in text
    small_uniform = [shape(s.inclination_deg, s.eps, -0.01, 0.01, tip=0.001) for s in proseds]
    assert "not the larger deviations" in findings.orbit_shape_finding(proseds, small_uniform,
                                                                       inc, cur)


# ---- paper Figs. 5, 6: ProSEDS multipliers ------------------------------------------------

def summary(deg, pairs, rigid, lateral=(-0.3, 0.34), interior=(True, True)):
    return InclinationSummary(deg, pairs, pairs, rigid, lateral, 0.001,
                              LateralPeak(0.5, 2.0, interior[0]),
                              LateralPeak(0.8, 3.0, interior[1]), False, False)


def unstable_pairs(summaries, error=1e-10):
    return findings.unstable_pairs_finding(summaries, error, error, None, 1e-9, 1e-5, 0.9)


def test_fig5_pair_count_finding_follows_the_computed_count():
    """Paper Fig. 5a ('two pairs always have |λ| > 1', rigid pairs one growing, one
    decaying): one unstable pair with both rigid σ < 0 is a disagreement with its
    plausible cause; two with the rigid σ of opposite signs an agreement without it."""
    ours = unstable_pairs([summary(30, (1,), (-0.0024, -0.00024)),
                           summary(45, (1,), (-0.0039, -0.00039))])
    assert ours.startswith("**Disagreement with the paper (ProSEDS).**")
    assert "**1** unstable pair at every inclination" in ours and "plausible cause" in ours
    assert "Both rigid-body pairs have σ < 0" in ours
    paper = unstable_pairs([summary(30, (2,), (-0.0024, 0.0024)),
                            summary(45, (2,), (-0.0039, 0.0039))])
    assert paper.startswith("**Agreement with the paper (ProSEDS).**")
    assert "plausible cause" not in paper and "One rigid-body pair grows" in paper


def test_fig5_numerical_check_verdict_depends_on_the_errors():
    """The 'not numerical' evidence holds only while the check errors stay below 1% of the
    rigid pairs' distance from the unit circle (1e-5 here)."""
    s = [summary(45, (1,), (-0.0039, -0.00039))]
    assert "all below 1%" in unstable_pairs(s, error=1e-10)
    assert "not settled numerically" in unstable_pairs(s, error=1e-6)


def test_fig5b_maximum_finding_follows_where_the_maximum_is():
    """Paper Fig. 5b (a maximum of the lateral |λ|, then a decrease): an interior maximum
    inside the range, only beyond it, or none."""
    text = findings.lateral_maximum_finding(
        [summary(15, (1,), (-1, -1), interior=(True, True)),
         summary(30, (1,), (-1, -1), interior=(False, True)),
         summary(45, (1,), (-1, -1), interior=(False, False))], 0.9)
    assert "decrease inside the paper's range at i = 15°" in text
    assert "only beyond it (up to ε sin i = 0.9) at i = 30°" in text
    assert "no maximum up to ε sin i = 0.9" in text and "at i = 45°" in text
    assert "no maximum" not in findings.lateral_maximum_finding(
        [summary(45, (1,), (-1, -1), interior=(True, True))], 0.9)


def test_failures_finding_disappears_without_failures():
    assert findings.failures_finding([]) is None
    assert findings.failures_finding([({"eps1": 7.4}, {"status": "failed",
                                                       "error": "FlowError: x"})]) \
        .startswith("1 grid points failed")


# ---- paper Figs. 8-10: uniform tether -----------------------------------------------------

def chain(delta, deg, lateral_sigma, rigid_sigma, real_at=None, fail_from=None):
    """A continuation up to the paper's range (ε sin i = 0.6) whose lateral and rigid
    out-of-plane pairs have the given σ at the points ε > 0."""
    eps = np.linspace(0, 0.6 / math.sin(math.radians(deg)), len(lateral_sigma) + 1)
    labels = [RIGID[0]] * 2 + [RIGID[1]] * 2 + [LATERAL[0]] * 2 + [LATERAL[1]] * 2
    records = [{"status": "ok", "multipliers": np.ones(8, complex), "labels": labels}]
    for k, (lat, rig) in enumerate(zip(lateral_sigma, rigid_sigma), start=1):
        if fail_from is not None and k >= fail_from:
            records.append({"status": "failed", "error": "ConvergenceError: Newton"})
            continue
        lat, rig = 1 + lat * eps[k] ** 3, 1 + rig * eps[k] ** 3
        lam = np.array([1j, -1j, rig * 1j, -rig * 1j, 1j, -1j, lat * 1j, -lat * 1j])
        if real_at == k:
            lam[0], lam[1] = 1.5, 1 / 1.5
        records.append({"status": "ok", "multipliers": lam, "labels": labels})
    return UniformChain(delta, deg, eps, records)


def test_fig8_real_pairs_finding_counts_the_bifurcations():
    """Paper text before Fig. 8 (real pairs for δ > 1.2 at i in [10°, 20°])."""
    with_real = chain(1.5, 15.0, [0.1, 0.2, 0.3], [0.01] * 3, real_at=2)
    without = chain(1.5, 15.0, [0.1, 0.2, 0.3], [0.01] * 3)
    assert "real pairs in 1 of 1 cases: δ = 1.5, i = 15°: first at ε = 1.55 (ε sin i = " \
        "0.40)" in findings.real_pairs_finding([with_real])
    assert "real pairs in 0 of 1 cases." in findings.real_pairs_finding([without])


def peaked(n: int, at: int, height: float) -> list[float]:
    """σ along n points rising to ``height`` at point ``at`` and falling after it."""
    return [height * (1 - abs(k - at) / n) for k in range(n)]


def test_fig9_fig10_peak_findings_follow_the_peaks():
    """Paper Fig. 9 (σ maxima at higher ε as δ grows) and Fig. 10 (larger maxima as i
    decreases, at higher ε; rigid σ nearly constant at moderate currents): swapping which
    chain peaks later flips 'yes' to 'no', a rising rigid σ is 'not nearly constant', and
    a chain that ends before the paper's range is reported."""
    early, late = peaked(18, 3, 0.05), peaked(18, 8, 0.04)   # the later peak is lower
    rigid = [0.05] * 18
    fig9 = [chain(0.4, 20.0, early, rigid), chain(1.2, 20.0, late, rigid)]
    fig10 = [chain(0.4, 20.0, early, rigid), chain(0.4, 30.0, late, rigid)]
    text = " ".join(findings.sigma_peak_findings(fig9, fig10))
    assert "the peak ε rises with δ: yes." in text
    assert "the peak σ grows as δ decreases: yes." in text
    assert "the peak σ grows as i decreases: yes; the peak ε rises as i decreases: no" in text
    assert "rigid out-of-plane pair is unstable (σ > 0 at low ε) in every case" in text
    assert "the rigid σ varies by at most 0.0% for ε sin i ≤ 0.1 — nearly constant." in text
    assert "ended before the paper's range" not in text
    swapped = [chain(0.4, 20.0, late, rigid), chain(1.2, 20.0, early, rigid)]
    text = " ".join(findings.sigma_peak_findings(swapped, fig10))
    assert "the peak ε rises with δ: no." in text
    assert "the peak σ grows as δ decreases: no." in text
    rising = [chain(0.4, 20.0, early, [0.05 * (1 + k / 4) for k in range(18)])] * 2
    assert "— not nearly constant." in " ".join(findings.sigma_peak_findings(rising, fig10))
    short = [chain(0.4, 20.0, early, rigid, fail_from=13), chain(1.2, 20.0, late, rigid)]
    assert "ended before the paper's range (ε sin i = 0.6) for δ = 0.4, i = 20° (last " \
        "orbit at ε = 1.17 of 1.75; first failure: ConvergenceError)" in \
        " ".join(findings.sigma_peak_findings(short, fig10))


# ---- Ref. 8 (one-bar) and the extensions -------------------------------------------------------

def test_one_bar_finding_checks_the_asymptotic_law():
    """Paper's Ref. 8: σ/(π/9 ci s²i) → ±1 as ε → 0."""
    law = OneBarSigma(45, 0.1234, (0.01, 0.2), (1.00003, 1.0104), (-0.99998, -1.0094), 9e-11)
    off = OneBarSigma(45, 0.1234, (0.01, 0.2), (1.01, 1.0104), (-0.99998, -1.0094), 9e-11)
    assert "shrinking as ε → 0: the asymptotic law of Ref. 8 holds" in \
        findings.one_bar_finding([law])
    assert "not shrinking as ε → 0" in findings.one_bar_finding([off])


def extension(parameter, value, largest, rigid):
    return ExtensionCase(parameter, value, np.zeros(2), np.zeros(2), np.zeros(2), largest,
                         rigid)


def test_damping_finding_follows_the_rigid_pair_and_the_largest_modulus():
    """Paper, Summary (damping would stabilize): with the rigid pair pushed above 1 by
    damping the finding says so; with every damped orbit stable it says stable."""
    modes = [DampedLinearization(0.03, 1e-15, 0.16)]
    unstable = [extension("hinge_damping", 0.0, 2.9466, 0.99999626),
                extension("hinge_damping", 0.03, 1.000723, 1.00072287)]
    text = findings.damping_finding(unstable, modes)
    assert "becomes unstable with damping" in text and "removes most" in text
    assert "stays unstable for every c up to 0.03" in text and "undamped" in text
    stable = [extension("hinge_damping", 0.0, 2.9466, 0.99999626),
              extension("hinge_damping", 0.03, 0.99999, 0.9999)]
    text = findings.damping_finding(stable, [DampedLinearization(0.03, 0.02, 0.16)])
    assert "stays stable" in text and "the orbit is stable for c = 0.03" in text
    assert "(damped too)" in text


def test_modulation_finding_follows_the_rigid_out_of_plane_pair():
    """Paper, Summary (2ν current in resonance with the out-of-plane oscillations)."""
    resonant = [extension("current_modulation", 0.0, 2.94, 0.99999),
                extension("current_modulation", 1.0, 3.12, 1.0007)]
    text = findings.modulation_finding(resonant)
    assert "becomes unstable from k = 1 on" in text and "growing with k" in text
    flat = [extension("current_modulation", 0.0, 2.94, 0.99999),
            extension("current_modulation", 1.0, 2.64, 0.99999)]
    text = findings.modulation_finding(flat)
    assert "stability does not change" in text and "not growing steadily" in text


# ---- slides: spin plane ---------------------------------------------------------------------

def point(theta, beta, kind, index=1):
    return MapFixedPoint(theta, beta, kind, np.array([0.9 + 0.1j, 0.9 - 0.1j]), index)


def test_slides_case_finding_compares_the_map_with_the_slides_label():
    """Slides, cases I and III: an elliptic fixed point of the one-orbit map is the
    'stable equilibrium'; case III as a fixed point of the two-orbit map is the 'periodic
    orbit', and as one of the one-orbit map it is not."""
    case1, case3 = SLIDES_CASES["I"], SLIDES_CASES["III"]
    one = CaseClassification("I", case1, 1, point(0.0, 50.0, "elliptic"), 1.0, None)
    assert findings.slides_case_finding(one).endswith(": the slides' 'stable equilibrium'.")
    hyper = CaseClassification("I", case1, 1, point(0.0, 50.0, "hyperbolic"), 1.0, None)
    assert "not the slides' 'stable equilibrium'" in findings.slides_case_finding(hyper)
    two = CaseClassification("III", case3, 2, point(-142.21, 123.55, "elliptic"), 0.0,
                             (142.21, 123.55))
    text = findings.slides_case_finding(two)
    assert text.startswith("Case III is not a fixed point of the one-orbit map but of the "
                           "two-orbit map")
    assert "(37.79°, -123.55°) in the slides' equivalent angles" in text
    assert text.endswith("the slides' 'periodic orbit'.")
    as_one = CaseClassification("III", case3, 1, point(37.79, -123.55, "elliptic"), 0.0, None)
    assert "not the slides' 'periodic orbit'" in findings.slides_case_finding(as_one)
    assert "within 5°" in findings.slides_case_finding(
        CaseClassification("III", case3, None, None, math.nan, None))


def test_equivalent_angles_of_slides_case_three():
    """(θ, β) and (θ ± 180°, −β) are the same spin-plane normal: (−142.21°, 123.55°) is the
    slides' (37.79°, −123.55°)."""
    assert equivalent_angles(-142.21, 123.55) == pytest.approx((37.79, -123.55))
    assert equivalent_angles(37.79, -123.55) == pytest.approx((-142.21, 123.55))


def test_index_sum_and_fast_spin_findings_follow_the_numbers():
    """Lefschetz (index sum 2 on the sphere) and the averaging caveat (Ω²/K(0) = 1/3 at
    Ω = 8, e = 0.75)."""
    points = [point(0, 50, "elliptic"), point(180, 130, "hyperbolic")]
    assert "the Euler characteristic of the sphere" in findings.index_sum_finding(points)
    assert findings.index_sum_finding(points[:1]).startswith("index sum = 1 (not")
    far = FastSpinCheck(8.0, 0.75, 1 / 3, 20, 176.1)
    near = FastSpinCheck(50.0, 0.75, 13.0, 20, 0.2)
    assert "does not represent the full one" in findings.fast_spin_finding(far)
    assert "follows the full one" in findings.fast_spin_finding(near)


# ---- thesis: formation ---------------------------------------------------------------------

def test_half_cone_finding_counts_the_matching_printed_angles():
    """Thesis eq. (4.41) and §4.3: Φ to the printed 4 decimals, I_t, I_a (eqs. 4.36-4.37),
    k_t (eq. 4.40)."""
    rows = [HalfConeAngle(c, p.value, p.value + 1e-5, -0.9394)
            for c, p in FORMATION_HALF_CONE_ANGLE_DEG.items()]
    reference = {"inertia_transverse": 330_000e6, "inertia_axial": 20_000e6, "k_t": -0.93939}
    text = findings.half_cone_finding(rows, reference)
    assert "4 of 4 cases" in text and "I_t, I_a equal" in text and "k_t equals" in text
    rows[0] = HalfConeAngle("reference", rows[0].thesis_deg, rows[0].thesis_deg + 1e-3, -0.9)
    text = findings.half_cone_finding(rows, {**reference, "k_t": -0.95,
                                             "inertia_axial": 21_000e6})
    assert "3 of 4 cases" in text and "differ from" in text and "k_t differs" in text


def test_five_body_finding_follows_the_moduli_and_eigenvectors():
    """Five-body multipliers about the Likins-Pringle motion: neutral (on the unit circle)
    or not; a Jordan block at +1 when the two eigenvectors are parallel."""
    near = np.array([1.0 + 1e-4, 1.0 - 1e-4])
    text = findings.five_body_finding(1.0000001, near, 0.99999, 360, 30)
    assert "on the unit circle to 1e-3" in text and "Jordan block" in text
    text = findings.five_body_finding(1.056, near, 0.2, 180, 30)
    assert "off the unit circle, with 180" in text and "independent eigenvectors" in text


def test_stability_map_finding_checks_the_thesis_conclusion():
    """Thesis §4.5, Fig. 4.21 (stability increases with L/D and lower spin, up to the
    minimum spin): spans that widen with L/D and end at the slack limit agree."""
    code = np.array([[1, 4, 4, 2], [4, 4, 4, 2]])
    grid = StabilityMap(np.array([-4.0, -3.0, -2.0, -1.0]), np.array([8.0, 9.0]), code, 88.0)
    assert grid.good_spans() == [(8.0, -3.0, -2.0, 2), (9.0, -4.0, -2.0, 3)]
    assert grid.slack_after_spans() == [True, True]
    text = findings.stability_map_finding(grid.good_spans(), grid.slack_after_spans())
    assert "widens (or stays) as L/D grows" in text and "at every L/D: agreement" in text
    shrinking = StabilityMap(grid.spin_ratios, grid.size_ratios, code[::-1], 88.0)
    gap = StabilityMap(grid.spin_ratios, grid.size_ratios, np.array([[4, 3, 2, 2],
                                                                     [4, 4, 3, 2]]), 88.0)
    assert "does not widen steadily" in findings.stability_map_finding(
        shrinking.good_spans(), shrinking.slack_after_spans())
    assert "no full agreement" in findings.stability_map_finding(gap.good_spans(),
                                                                 gap.slack_after_spans())
    assert findings.stability_map_finding([], []) is None
