"""The stability layer (spintether_fmu.cosim.stability) on the TwoBarTether FMU against the two-bar paper
(Peláez et al., "Two-bar model for the dynamics and stability of electrodynamic tethers"):
the exact periodic orbit (half-period shooting) expanded in ε against the printed
perturbation solutions, and properties of the monodromy matrix that hold exactly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.cosim.published import (APPENDIX_TERMS, PROSEDS_PERIODIC_SOLUTION,
                                            paper_appendix, printed_decimals,
                                            truncation_agrees, uniform_first_order)

from spintether_fmu.cosim.stability import Flow, monodromy, periodic_orbit
from spintether_fmu.cosim.tether_stability import (FD_STEP, PROSEDS, TWO_BAR_ORDER, TWO_BAR_STEP,
                                    TWO_BAR_SYMMETRY, TWO_PI, inclination_parts,
                                    orbit_expansion, two_bar_modes, two_bar_problem,
                                    uniform_tether)


def proseds_expansions(nodes: int = 14) -> dict:
    return {deg: orbit_expansion("TwoBarTether", {**PROSEDS, "inclination": math.radians(deg)},
                                 lambda e: {"eps1": e}, nodes=nodes) for deg in (30, 60)}


@pytest.fixture(scope="module")
def proseds_expansion():
    """ε-expansion of the exact ProSEDS orbit (ε2 = 0) at i = 30° and 60°, from which the
    s²i/c²i parts of each printed coefficient are separated."""
    return proseds_expansions()


@pytest.fixture(scope="module")
def proseds_expansion_check():
    """The same from 12 interpolation nodes: the spread between the two fits is our
    uncertainty of a coefficient."""
    return proseds_expansions(nodes=12)


#: the θ1 ε³ constant term of eq. (12), [276.8 s²i − 5.92 c²i] ci, whose c²i part is
#: misprinted (tested on its own)
THETA1_CUBIC = next(t for t in PROSEDS_PERIODIC_SOLUTION
                    if (t.component, t.harmonic, t.kind, t.power) == ("theta1", 0, "cos", 3))
PROSEDS_TERMS = [t for t in PROSEDS_PERIODIC_SOLUTION if t is not THETA1_CUBIC]


@pytest.mark.long
@pytest.mark.parametrize("term", PROSEDS_TERMS,
                         ids=lambda t: f"{t.component}-{t.kind}{t.harmonic}-eps{t.power}")
def test_proseds_expansion_matches_eqs_12_to_15(proseds_expansion, proseds_expansion_check,
                                                term):
    """Paper eqs. (12)-(15): every printed coefficient of the ProSEDS perturbation solution
    equals our exact orbit's ε-expansion cut to the printed digits (the paper's numbers
    are truncated, not rounded, and computed with the unrounded δ1 = 10/20.4,
    δ2 = 2/20.4), within our uncertainty (the spread of two fits, at most 1e-4 of the
    coefficient: 0.02 on the θ2 ε⁴ term 1127.00, whose truncation it straddles). For
    single-term coefficients both inclinations must give it."""
    args = (term.component, term.harmonic, term.kind, term.power, term.factors, term.scale)
    ours = inclination_parts(proseds_expansion, *args)
    check = inclination_parts(proseds_expansion_check, *args)
    values = term.printed * (len(ours) if len(term.printed) == 1 else 1)
    for v, w, value in zip(ours, check, values):
        spread = abs(v - w)
        assert spread <= 1e-4 * abs(v), (v, w)
        assert truncation_agrees(v, spread, value, printed_decimals(value)), \
            (v, spread, value)


def test_proseds_third_order_constant_in_theta1(proseds_expansion):
    """Eq. (12), ε³ term of θ1: [(…) s²i + 276.8 s²i − 5.92 c²i] ci. The s²i part is the
    printed 276.8; the c²i part is −59.23 (the printed "5.92" lost a digit: no value near
    −5.92 fits both inclinations)."""
    t = THETA1_CUBIC
    s2i, c2i = t.printed                              # 276.8, -5.92 as printed
    a, b = inclination_parts(proseds_expansion, t.component, t.harmonic, t.kind, t.power,
                             t.factors, t.scale)
    assert truncation_agrees(a, 0.0, s2i, printed_decimals(s2i))        # cut, exactly
    assert b == pytest.approx(-59.24, abs=0.01)
    assert not truncation_agrees(b, 0.0, c2i, printed_decimals(c2i))
    assert truncation_agrees(b, 0.0, round(10 * c2i, 1), printed_decimals(c2i) - 1)  # -59.2


appendix = paper_appendix   # the paper's formulas, transcribed once (cosim.published)


@pytest.mark.parametrize("delta, degrees", [(1.0, 45.0), (0.4, 30.0)])
def test_uniform_expansion_matches_appendix(delta, degrees):
    """Paper eqs. (16)-(19) and Appendix A0-D2 (exact rational functions of δ and i): our
    exact orbit's ε, ε² and ε³ coefficients equal them to 1e-8 relative."""
    i = math.radians(degrees)
    ex = orbit_expansion("TwoBarTether", {**uniform_tether(delta), "inclination": i},
                         lambda e: {"eps1": e, "eps2": e}, order=3)
    for key, value in uniform_first_order(delta, i).items():
        assert ex[key][1] == pytest.approx(value, rel=1e-9), key
    for name, value in appendix(delta, i).items():
        comp, n, kind, power = APPENDIX_TERMS[name]
        assert ex[(comp, n, kind)][power] == pytest.approx(value, rel=1e-8), name


# ---- the monodromy matrix --------------------------------------------------------------

FINE = TWO_BAR_STEP / 2


def proseds_orbit(eps1, step=FINE, degrees=45.0, order=TWO_BAR_ORDER, guess=None,
                  **options):
    flow = Flow("TwoBarTether", {**PROSEDS, "inclination": math.radians(degrees)},
                {"eps1": eps1}, fixed_step=step, order=order, fd_step=FD_STEP)
    return periodic_orbit(flow, TWO_PI, np.zeros(8) if guess is None else guess,
                          symmetry=TWO_BAR_SYMMETRY, **options)


def variational_multipliers(orbit, eps1, degrees):
    """Multipliers from the variational equations integrated independently of the FMU's
    integrator (SciPy DOP853, the FMU's exact Jacobian along the orbit)."""
    M = monodromy("TwoBarTether", orbit.x0, TWO_PI, method="variational",
                  parameters={**PROSEDS, "inclination": math.radians(degrees)},
                  inputs={"eps1": eps1}, rtol=1e-12)
    return np.linalg.eigvals(M)


def closest(a, b) -> float:
    """Largest distance from an element of ``a`` to the nearest element of ``b``."""
    return float(np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :]).min(axis=1).max())


@pytest.fixture(scope="module")
def orbit_plus():
    return proseds_orbit(0.4)


def test_determinant_of_monodromy_is_one(orbit_plus):
    """The flow preserves volume (spec: det M = 1) even with current; to 1e-9."""
    assert orbit_plus.residual < 1e-11
    assert abs(orbit_plus.determinant - 1) < 1e-9


def test_multipliers_at_minus_eps_are_reciprocals(orbit_plus):
    """(θ, φ)(ν) → (−θ, −φ)(−ν) maps the orbit at ε to the orbit at −ε (spec): the
    multipliers at −ε are the reciprocals of those at +ε."""
    minus = proseds_orbit(-0.4)
    ours = np.sort_complex(np.round(minus.multipliers, 12))
    recip = np.sort_complex(np.round(1 / orbit_plus.multipliers, 12))
    assert np.max(np.abs(np.sort(np.abs(minus.multipliers))
                         - np.sort(1 / np.abs(orbit_plus.multipliers)))) < 1e-9
    assert np.max(np.abs(ours - recip)) < 1e-8


@pytest.mark.long
def test_multipliers_converge_under_step_refinement(orbit_plus):
    """Fixed-step runs (GBS of order 12) with steps π/10 → π/20 → π/80 converge the
    multipliers at the order of the method (halving the step: error / 2^12 ≈ 4000; ours:
    1.9e-3 → 4.7e-7), and the finest agree with the variational equations integrated
    independently to 1e-9."""
    coarse = [proseds_orbit(0.4, step=math.pi / n).multipliers for n in (10, 20)]
    fine = orbit_plus.multipliers
    d1 = closest(coarse[0], coarse[1])
    d2 = closest(coarse[1], fine)
    assert d2 < d1 / 1000
    assert d2 < 1e-6
    assert closest(variational_multipliers(orbit_plus, 0.4, 45.0), fine) < 1e-9


@pytest.mark.long
@pytest.mark.parametrize("degrees, eps1", [(45.0, 0.3), (7.5, 2.0), (20.0, 1.5)])
def test_default_shooting_settings_meet_their_accuracy(degrees, eps1):
    """The defaults of the sweeps (TWO_BAR_STEP, TWO_BAR_ORDER, FD_STEP) across the Fig. 5
    range, up to ε sin i = 0.5: multipliers within 5e-9 (relative) of the variational
    equations, |det M − 1| < 1e-8 (measured: ≤ 1.7e-9 and ≤ 3.4e-9 at seven points)."""
    problem = two_bar_problem(PROSEDS, labels=False)
    seed = None
    for e in np.linspace(0.0, eps1, 6):       # continuation out from the local vertical
        _, seed = problem({"inclination": math.radians(degrees), "eps1": float(e)}, seed)
    orbit = proseds_orbit(eps1, step=TWO_BAR_STEP, degrees=degrees,
                          guess=seed["history"][-1][1])
    reference = variational_multipliers(orbit, eps1, degrees)
    assert closest(orbit.multipliers, reference) < 5e-9 * np.max(np.abs(reference))
    assert abs(orbit.determinant - 1) < 1e-8


def test_zero_current_multipliers_are_the_free_frequencies():
    """At ε = 0 the orbit is the local vertical and its multipliers are exp(±2πiω) for the
    paper's free frequencies √3, 2, ω2, ω4 (eq. 9), ω4² = 1 + ω2² (ProSEDS)."""
    orbit = proseds_orbit(0.0, step=TWO_BAR_STEP)
    d1, d2, L = PROSEDS["delta1"], PROSEDS["delta2"], PROSEDS["Lambda"]
    w2 = math.sqrt(3 * (6 + 2 * d2 + L * d2) * ((3 * d2 + 2 * d1) * L + 3 * d2 + 6)
                   / (L * (1 - L) * (3 * d2**2 + (12 + 4 * d1) * d2 + 12 * d1)))
    expected = [np.exp(s * 2j * np.pi * w) for w in (math.sqrt(3), 2.0, w2,
                                                     math.sqrt(1 + w2**2)) for s in (1, -1)]
    assert np.max(np.abs(np.abs(orbit.multipliers) - 1)) < 1e-8
    for lam in expected:
        assert np.min(np.abs(orbit.multipliers - lam)) < 1e-7


def test_mode_labels_follow_the_unforced_normal_modes():
    """label_modes names the multipliers after the ε = 0 normal mode their eigenvector
    continues: each of the four modes gets exactly one conjugate pair, and the rigid
    out-of-plane pair is the one near +1 (ω = 2: exp(4πi) = 1)."""
    from spintether_fmu.cosim.stability import label_modes

    orbit = proseds_orbit(0.2, step=TWO_BAR_STEP)
    basis, names = two_bar_modes(PROSEDS)
    lam, vec = np.linalg.eig(orbit.monodromy)
    labels = label_modes(vec, basis, names)
    assert sorted(labels) == sorted(names)
    near_one = [l for l, x in zip(labels, lam) if abs(x - 1) < 1e-3]
    assert near_one == ["rigid out-of-plane"] * 2
