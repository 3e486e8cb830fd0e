"""The closed-loop scenario files (scenarios/*.toml) load, build their controllers and run
(a short stretch here; the full runs are the demonstrations quoted in each file, checked by
tests/test_controllers_closed_loop.py)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import numpy as np

from spintether_fmu.cosim.scenario import load_scenario, plot_scenario

SCENARIOS = sorted((Path(__file__).resolve().parents[1] / "scenarios").glob("*.toml"))


def test_every_closed_loop_has_a_scenario():
    """One scenario per closed loop of the controllers (hold, slew, spin rate, two-bar,
    robustness)."""
    names = {p.stem for p in SCENARIOS}
    assert {"spin_hold", "spin_slew", "spin_rate_deorbit", "two_bar_lateral",
            "spin_robustness"} <= names


@pytest.mark.long
@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_runs_and_plots(path):
    """The scenario's FMUs and controllers are set up from the file, and the first eighth
    of an orbit runs to completion with every controller sampled. Its [plot] draws every
    curve it names, each panel labelled by instance (a legend of instance names where
    they share a panel), against orbits, and each bound as a dashed line in its variable's
    panels; a plotted pointing error is the angle between the spin-plane normal and the
    normal its controller commands (what the closed-loop tests assert on)."""
    scenario = load_scenario(path)
    try:
        options = dict(scenario.run_options, stop_time=2 * math.pi / 8)
        result = scenario.master.run(**options)
        fig = plot_scenario(scenario, result)
        targets = {slot.commands["current"][0]: slot.controller.normal
                   for slot in scenario.master.slots if hasattr(slot.controller, "normal")}
    finally:
        scenario.close()
    assert result.status == "completed"
    assert result.controllers and all(len(log.times) > 0
                                      for log in result.controllers.values())
    names = [n for entry in scenario.plot_options["variables"]
             for n in ([entry] if isinstance(entry, str) else entry)]
    drawn = [ax for ax in fig.axes if ax.get_visible()]
    curves = {ax: [ln for ln in ax.lines if ln.get_gid() != "bound"] for ax in drawn}
    assert sum(map(len, curves.values())) == len(names)
    for variable, bound in scenario.plot_options.get("bounds", {}).items():
        panels = [ax for ax in drawn if ax.get_ylabel().startswith(variable)]
        assert panels and all(
            [ln.get_ydata()[0] for ln in ax.lines if ln.get_gid() == "bound"] == [bound]
            for ax in panels)
    for ax in drawn:
        legend = ax.get_legend()
        instances = {n.split(".")[0] for n in names}
        assert ax.get_ylabel().split(".")[0] in instances or (
            legend and {t.get_text().split(".")[0] for t in legend.get_texts()
                        if not t.get_text().startswith("bound ")} <= instances)
    assert drawn[-1].get_xlabel().startswith("orbits")
    for series in scenario.derived:
        instance = series.name.split(".")[0]
        if series.name.endswith("pointing_error") and instance in targets:
            k = np.column_stack([result[f"{instance}.kB_{c}"] for c in "xyz"]) \
                if f"{instance}.kB_x" in result else None
            if k is None:     # the commanded normal has no x component (theta_ref = 0)
                assert targets[instance][0] == pytest.approx(0.0, abs=1e-15)
                k = np.column_stack([np.zeros_like(result.time), result[f"{instance}.kB_y"],
                                     result[f"{instance}.kB_z"]])
            expected = np.arccos(np.clip(k @ targets[instance], -1.0, 1.0))
            # arccos near 1 resolves angles to sqrt(2 eps) = 1.5e-8 rad only
            np.testing.assert_allclose(series.evaluate(result), expected, atol=1e-7)
    if path.stem.startswith("maneuver_"):
        _check_maneuver_plot(scenario, result, drawn)
    import matplotlib.pyplot as plt

    plt.close(fig)


def _check_maneuver_plot(scenario, result, drawn):
    """A maneuver's [plot] shows what the maneuver did and with what: the element's change
    since the start in km or deg (not a 7.078e6 m semi-major axis), the spin plane's angle
    from its target (for a and the closed-loop table's "plane from its target": k* or the
    file's normal turned with the node) and the peak current against the 1 A bound."""
    labels = [ax.get_ylabel() for ax in drawn]
    assert labels[0] in ("semi_major_axis_change [km]", "inclination_change [deg]")
    assert labels[1].startswith("plane_") and labels[1].endswith(" [deg]")
    assert labels[-1] == "current_peak [A]"
    for line in drawn[0].lines:
        assert line.get_ydata()[0] == 0.0
    for slot in scenario.master.slots:
        f, normal = slot.name, slot.controller.normal
        plane = [s for s in scenario.derived if s.name.startswith(f"{f}.plane_")]
        if slot.controller.element != "a":
            continue
        raan = result[f"{f}.raan"]
        target = np.column_stack([np.cos(raan) * normal[0] - np.sin(raan) * normal[1],
                                  np.sin(raan) * normal[0] + np.cos(raan) * normal[1],
                                  np.full_like(raan, normal[2])])
        k = np.column_stack([result[f"{f}.kB_{a}"] for a in "xyz"])
        expected = np.arccos(np.clip(np.abs(np.sum(k * target, axis=1)), 0.0, 1.0))
        # the file writes the target with theta0 = 0 or 180 deg exactly: k*_x ~ 1e-8 dropped
        np.testing.assert_allclose(plane[0].evaluate(result), expected, atol=1e-7)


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
