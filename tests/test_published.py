"""spintether_fmu.cosim.published: every transcribed number and statement carries its
source, and the helpers that compare with printed digits tell truncation from rounding."""

from __future__ import annotations

import pytest

from spintether_fmu.cosim import published as pub


def _entries():
    for name in pub.__all__:
        value = getattr(pub, name)
        items = value.values() if isinstance(value, dict) else (
            value if isinstance(value, list) else [value])
        for item in items:
            if hasattr(item, "source") and not isinstance(item, type):
                yield name, item


def test_every_published_entry_names_its_source():
    """Each Published, Claim, PrintedCoefficient and SlidesCase gives a document of
    DOCUMENTS, a location a reader can find (equation, figure, passage) and the line of the
    OCR'd text; the report cites them as "paper, eq. (12)"."""
    entries = list(_entries())
    assert len(entries) >= 50
    for name, item in entries:
        src = item.source
        assert src.document in pub.DOCUMENTS, name
        assert src.location.strip() and src.line > 0, name
        assert src.cite().startswith(f"{src.document}, "), name


def test_printed_periodic_solution_coefficients_have_their_equation():
    """Eqs. (12)-(15): θ1, φ1, θ2, φ2 in that order, 23 printed numbers in all."""
    eqs = {t.component: t.source.location for t in pub.PROSEDS_PERIODIC_SOLUTION}
    assert eqs == {"theta1": "eq. (12)", "phi1": "eq. (13)", "theta2": "eq. (14)",
                   "phi2": "eq. (15)"}
    assert sum(len(t.printed) for t in pub.PROSEDS_PERIODIC_SOLUTION) == 23


@pytest.mark.parametrize("ours, printed, cut, rounded", [
    (-11867.70, -11867, True, False),     # eq. (12), θ1's ε ci: the paper cuts
    (26.0598, 26.05, True, False),        # eq. (12), s⁴i sin 4ν
    (996.809, 996.8, True, True),
    (996.741, 996.8, False, False),       # the rounded-δ value against the print
    (-59.2388, -5.92, False, False),      # the misprint
])
def test_truncation_and_rounding_are_told_apart(ours, printed, cut, rounded):
    d = pub.printed_decimals(printed)
    assert pub.truncation_agrees(ours, 0.0, printed, d) is cut
    assert pub.rounding_agrees(ours, 0.0, printed, d) is rounded


def test_uncertainty_widens_the_agreement():
    """A value just below the cut interval agrees once its uncertainty reaches it."""
    assert not pub.truncation_agrees(996.7999, 0.0, 996.8, 1)
    assert pub.truncation_agrees(996.7999, 2e-4, 996.8, 1)
