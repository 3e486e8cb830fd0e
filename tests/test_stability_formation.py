"""The stability layer on the tethered formation (TetheredFormation FMU, spec formation.md,
thesis): the rigid-body stability polynomial's modes among the Floquet multipliers of the
five-body model about the Likins-Pringle motion."""

from __future__ import annotations

import numpy as np
import pytest

from spintether_fmu.cosim.formation_stability import formation_floquet
from spintether_fmu import formation as theory

#: closed loops, wheels and report sections over many orbits: out of the fast tier
pytestmark = pytest.mark.long


@pytest.fixture(scope="module")
def reference():
    return formation_floquet(theory.THESIS_CASES["reference"], steps=360)


def test_rigid_body_modes_appear_among_five_body_multipliers(reference):
    """Reference case (m_s = 200 kg, m_e = 100 kg, L = 80 km, D = 10 km, ν_s = −2ω_c):
    the rigid polynomial (s/ω_c)^4 + b1 (s/ω_c)^2 + b2 = 0 gives modes ω_k whose
    multipliers exp(±2πi ω_k/|ν̂_s|) are among the 30 five-body multipliers within 1e-3
    (the difference is the tethers' elasticity)."""
    fl = reference
    assert fl.calculated["axis_mode_freq_low"] > 0      # the rigid equilibrium is stable
    assert np.all(fl.match() < 1e-3)


def test_five_body_multipliers_lie_on_the_unit_circle(reference):
    """All multipliers away from the neutral block at +1 have |λ| = 1 to 1e-4 (undamped,
    linearly stable motion)."""
    away = reference.multipliers[np.abs(reference.multipliers - 1) > 0.05]
    assert len(away) >= 26
    assert np.max(np.abs(np.abs(away) - 1)) < 1e-4


@pytest.mark.slow
def test_five_body_multipliers_converge(reference):
    """Halving the exponential steps (360 → 180 per spin period) changes the rigid-body
    multipliers by < 1e-4."""
    a, b = formation_floquet(theory.THESIS_CASES["reference"], steps=180), reference
    for p in b.predicted():
        la = a.multipliers[np.argmin(np.abs(a.multipliers - p))]
        lb = b.multipliers[np.argmin(np.abs(b.multipliers - p))]
        assert abs(la - lb) < 1e-4
