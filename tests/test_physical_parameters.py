"""Physical-parameter constructors of the two-bar models (spec README: "the Python side
offers constructors from physical quantities")."""

from __future__ import annotations

import math

import pytest

from spintether_fmu import two_bar
from spintether_fmu.cosim.published import PROSEDS_CRITICAL, PROSEDS_LATERAL_FREQUENCIES


def test_prosed_groups_and_frequencies():
    """ProSEDS (spec two_bar.md): Lambda = 1/3, delta ~ 0.49, 0.098; omega_2 ~ 8.81,
    omega_4 ~ 8.87 and Lambda* ~ 0.475, omega_2* ~ 8.437 (unrounded masses)."""
    p = two_bar.prosed(rounded=False)
    assert p.Lambda == pytest.approx(1 / 3) and p.delta1 == pytest.approx(10 / 20.4)
    w2 = two_bar.lateral_frequency(p.Lambda, p.delta1, p.delta2)
    w2_printed, w4_printed = PROSEDS_LATERAL_FREQUENCIES.values         # 8.81, 8.87
    assert round(w2, 2) == w2_printed and round(math.sqrt(1 + w2 ** 2), 2) == w4_printed
    lam = two_bar.critical_length_ratio(p.delta1, p.delta2)
    lam_printed, w2_star_printed, _ = PROSEDS_CRITICAL.values           # 0.475, 8.437
    assert round(lam, 3) == lam_printed
    assert round(two_bar.lateral_frequency(lam, p.delta1, p.delta2), 3) == w2_star_printed
    assert "Lambda = L1/(L1+L2) = 0.333333" in p.explain()


def test_uniform_tether_matches_its_closed_form():
    """Uniform tether: omega_2 = sqrt(3(5d + 24)(11d + 24)/(d(7d + 48))) (spec)."""
    for d in (0.3, 1.0, 4.0):
        p = two_bar.uniform_tether(d)
        expected = math.sqrt(3 * (5 * d + 24) * (11 * d + 24) / (d * (7 * d + 48)))
        assert two_bar.lateral_frequency(p.Lambda, p.delta1, p.delta2) == pytest.approx(
            expected, rel=1e-12)


def test_eps_round_trip_and_scaling():
    """eps is linear in the current and inverts exactly."""
    eps = two_bar.eps_from_current(1.0, 0.5, 12.0, 20.4)
    assert eps == pytest.approx(3 * 0.5 * 8.0e15 / ((12.0 + 3 * 20.4) * 3.986004418e14))
    assert two_bar.current_from_eps(0.4, 0.5, 12.0, 20.4) == pytest.approx(0.4 / eps)


@pytest.mark.parametrize("kwargs, message", [
    (dict(L1=-1.0, L2=1.0, m1=1.0, m2=1.0, m_B=1.0), "L1 = -1.0 must be"),
    (dict(L1=1.0, L2=1.0, m1=0.0, m2=0.0, m_B=1.0), "at least one bar"),
    (dict(L1=1.0, L2=1.0, m1=1.0, m2=float("nan"), m_B=1.0), "m2 = nan"),
])
def test_bad_physical_values_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        two_bar.two_bar_parameters(**kwargs)
