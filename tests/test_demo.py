"""The flagship demo (README's main command): constant current lets the lateral motion of
the two-bar tether grow; both modulation laws bound it at the same mean current."""

from __future__ import annotations

import pytest

from spintether_fmu.app.demo import run_demo


@pytest.mark.long
def test_demo_shows_instability_and_its_control(tmp_path):
    """12 orbits: constant current grows the lateral deviation (multiplier ~1.07/orbit:
    >= 1.8x), the energy law shrinks it, the LQR shrinks it >= 1000x; mean eps1 = 0.5."""
    out = run_demo(tmp_path, orbits=12)
    g = out["growth"]
    assert g["constant current"] > 1.8
    assert g["energy-rate law"] < 0.7
    assert g["periodic LQR"] < 1e-3
    for law, mean in out["mean_eps"].items():
        assert abs(mean - 0.5) < 2e-3, law
    assert out["plot"].is_file() and (tmp_path / "two_bar_periodic.csv").is_file()
