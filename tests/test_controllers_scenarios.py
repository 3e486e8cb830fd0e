"""The closed-loop scenario files (scenarios/*.toml) load, build their controllers and run
(a short stretch here; the full runs are the demonstrations quoted in each file, checked by
tests/test_controllers_closed_loop.py)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from spintether_fmu.cosim.scenario import load_scenario

SCENARIOS = sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.toml"))


def test_every_closed_loop_has_a_scenario():
    """One scenario per closed loop of the controllers (hold, slew, spin rate, two-bar,
    robustness)."""
    names = {p.stem for p in SCENARIOS}
    assert {"spin_hold", "spin_slew", "spin_rate_deorbit", "two_bar_lateral",
            "spin_robustness"} <= names


@pytest.mark.long
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_runs(path):
    """The scenario's FMUs and controllers are set up from the file, and the first eighth
    of an orbit runs to completion with every controller sampled."""
    scenario = load_scenario(path)
    try:
        options = dict(scenario.run_options, stop_time=2 * math.pi / 8)
        result = scenario.master.run(**options)
    finally:
        scenario.close()
    assert result.status == "completed"
    assert result.controllers and all(len(log.times) > 0
                                      for log in result.controllers.values())


def test_the_format_example_in_the_scenario_docstring_runs():
    """The example in spintether_fmu.cosim.scenario's docstring is a working scenario: 10 orbits of the
    two-bar tether at the constant command eps1 = 0.2, sampled every 0.05, recorded to the
    stop time (which is off the output grid)."""
    import textwrap
    import tomllib

    import spintether_fmu.cosim.scenario
    from spintether_fmu.cosim.scenario import Scenario

    doc = spintether_fmu.cosim.scenario.__doc__
    example = textwrap.dedent(doc[doc.index("::\n") + 3:])
    scenario = Scenario(tomllib.loads(example))
    try:
        result = scenario.run()
    finally:
        scenario.close()
    assert result.time[-1] == pytest.approx(20 * math.pi)
    log = result.controllers["modulation"]
    assert len(log.times) == math.floor(20 * math.pi / 0.05) + 1
    assert set(log.commands["eps"]) == {0.2}
    assert len(log.measurements["phi"]) == len(log.times)
    assert all(math.isfinite(v) for v in result["tether.phi1"])
