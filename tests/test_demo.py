"""The flagship demo (README's main command): constant current lets the lateral motion of
the two-bar tether grow; both modulation laws bound it at the same mean current; the
README's numbers are the demo's."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest

from spintether_fmu.app.demo import run_demo

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    return run_demo(tmp_path_factory.mktemp("demo"))


def number(pattern: str) -> str:
    """The number the README states where ``pattern`` (with one group) matches."""
    text = " ".join(README.read_text(encoding="utf-8").split())
    found = re.findall(pattern, text)
    assert len(found) == 1, pattern
    return found[0]


@pytest.mark.long
def test_demo_shows_instability_and_its_control(demo):
    """50 orbits: constant current grows the lateral deviation (multiplier ~1.07/orbit:
    >= 10x), the energy law shrinks it, the LQR shrinks it >= 1e6x; mean eps1 = 0.5."""
    g = demo["growth"]
    assert g["constant current"] > 10
    assert g["energy-rate law"] < 0.2
    assert g["periodic LQR"] < 1e-6
    for law, mean in demo["mean_eps"].items():
        assert abs(mean - 0.5) < 2e-3, law
    assert demo["plot"].is_file() and (demo["plot"].parent / "two_bar_periodic.csv").is_file()


@pytest.mark.long
def test_the_readme_states_the_demos_numbers(demo):
    """Every number of the README's demo paragraph is what `spintether demo` computes, to
    the digits the README gives (the LQR's floor, set by the integration accuracy, to its
    order of magnitude)."""
    g, mult = demo["growth"], demo["multipliers"]
    assert int(number(r"grows (\d+)x in 50 orbits")) == round(g["constant current"])
    assert number(r"largest Floquet multiplier is ([\d.]+) per orbit") == \
        f"{mult['open loop']:.3f}"
    assert number(r"baseline law it shrinks to ([\d.]+) of its start") == \
        f"{g['energy-rate law']:.2g}"
    assert number(r"closed-loop multiplier ([\d.]+) per orbit") == f"{mult['periodic LQR']:.3f}"
    floor = float(number(r"it shrinks to (\de-\d+) of its start"))
    assert floor / 10 < g["periodic LQR"] < floor * 10
    # "within N orbits": from orbit N on the LQR's deviation stays within 3x its final value
    lqr = demo["per_orbit"]["periodic LQR"]
    within = int(number(r"accuracy of the integration, within (\d+) orbits"))
    assert max(lqr[within - 1:]) < 3 * lqr[-1] and lqr[within - 11] > 100 * lqr[-1]
    kick = float(number(r"each started ([\d.]+) rad off the periodic orbit"))
    assert inspect.signature(run_demo).parameters["kick"].default == kick
