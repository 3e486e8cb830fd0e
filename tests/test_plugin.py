"""The controller-in-the-loop testing kit (spintether_fmu.cosim.testing): the control
assertions on results with known answers, and the pytest plugin (entry point pytest11)
run by pytester in a user's test suite: its fixtures and the plot a failure leaves."""

from __future__ import annotations

import importlib.metadata
import math
import re

import numpy as np
import pytest

from spintether_fmu.cosim.results import ControllerLog, Result
from spintether_fmu.cosim.testing import (ControlAssertionError, assert_commands_within,
                                          assert_overshoot_below, assert_settles,
                                          assert_within, settling_time)
from fmu_cases import fmu_file

pytest_plugins = ["pytester"]


def step_response(zeta: float = 0.3, omega: float = 2.0, stop: float = 10.0, n: int = 1001,
                  unit: str = "1") -> Result:
    """A unit step response of a second-order system, y = 1 - e^(-ζωt)(cos ω_d t +
    ζω/ω_d sin ω_d t), recorded on an even grid, with a command log."""
    t = np.linspace(0.0, stop, n)
    wd = omega * math.sqrt(1 - zeta**2)
    y = 1 - np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta * omega / wd * np.sin(wd * t))
    r = Result(["p.y"], {"p.y": unit})
    for tk, yk in zip(t, y):
        r.record(float(tk), np.array([yk]))
    r.controllers["c"] = ControllerLog("c", 0.1, times=list(t[::10]),
                                       commands={"u": list(1 - y[::10])})
    return r


# ---- the assertions, on answers known in closed form ----------------------------------

def test_overshoot_is_the_textbook_value():
    """Second-order step response, ζ = 0.3: overshoot exp(-πζ/sqrt(1-ζ²)) = 37.2 % at the
    peak time π/ω_d (to the 0.01 s sampling); a limit of 30 % fails, naming both."""
    r = step_response()
    expected = math.exp(-math.pi * 0.3 / math.sqrt(1 - 0.09))
    measured = assert_overshoot_below(r, "p.y", target=1.0, limit=0.5, relative=True)
    assert measured == pytest.approx(expected, rel=1e-4)
    with pytest.raises(ControlAssertionError) as err:
        assert_overshoot_below(r, "p.y", target=1.0, limit=0.3, relative=True)
    peak_time = math.pi / (2.0 * math.sqrt(1 - 0.09))
    assert re.search(r"by 37\.2 % of the 1 step at t = 1\.6[45]", str(err.value))
    assert abs(err.value.when - peak_time) <= 0.01
    assert "limit 30 %" in str(err.value)


def test_settling_names_when_and_by_how_much():
    """The 2 % envelope e^(-ζωt)/sqrt(1-ζ²) <= 0.02 gives a settling time below 6.7 s
    (ζω = 0.6); the band is met by t = 7, and 'by t = 3' fails at 3 with the value then."""
    r = step_response()
    assert assert_settles(r, "p.y", target=1.0, tolerance=0.02, by=7.0) < 6.7
    assert settling_time(r, "p.y", 1.0, 0.02) == pytest.approx(
        assert_settles(r, "p.y", 1.0, 0.02, by=7.0))
    with pytest.raises(ControlAssertionError) as err:
        assert_settles(r, "p.y", target=1.0, tolerance=0.02, by=3.0)
    y3 = r.at("p.y", 3.0)
    message = str(err.value)
    assert "does not settle by t = 3" in message
    assert f"first leaves at t = 3 with {y3:.4g}, {abs(y3 - 1) - 0.02:.4g} outside" in message
    assert err.value.bounds == (0.98, 1.02)


def test_bounds_in_degrees_and_nan():
    """An angle in rad is reported in rad and degrees; NaN is outside any bound."""
    r = step_response(unit="rad")
    with pytest.raises(ControlAssertionError, match=r"1\.2 rad \(68\.75 deg\)"):
        assert_within(r, "p.y", low=-1.2, high=1.2, after=0.0)
    assert_within(r, "p.y", low=-0.1, high=1.4)
    values = r["p.y"].copy()
    values[500] = np.nan
    with pytest.raises(ControlAssertionError, match="NaN at t = 5"):
        assert_within(r, values, low=-1, high=2, label="with a NaN")


def test_command_limits_and_slew_rate():
    """The command log u = 1 - y: within [-0.5, 1]; its fastest change (dy/dt peaks at
    ω e^(-ζω t*) / sqrt(1-ζ²) ≈ 1.4 per s early on) passes 2 per s and fails 1 per s."""
    r = step_response()
    assert_commands_within(r, "c.u", low=-0.5, high=1.0, max_rate=2.0)
    with pytest.raises(ControlAssertionError, match=r"c\.u slews faster than 1 per time unit"):
        assert_commands_within(r, "c.u", max_rate=1.0)
    with pytest.raises(ControlAssertionError, match="leaves the command limits"):
        assert_commands_within(r, "c.u", low=0.0)
    with pytest.raises(KeyError, match="the run has c.u"):
        assert_commands_within(r, "c.current")


def test_the_failure_plot_shows_signal_bounds_and_failure(tmp_path):
    """The plot of a failure: the signal, its bound, and the first sample outside."""
    r = step_response()
    with pytest.raises(ControlAssertionError) as err:
        assert_within(r, "p.y", high=1.2)
    fig = err.value.plot(tmp_path / "f.png")
    labels = [line.get_label() for line in fig.axes[0].lines]
    assert labels[0] == "p.y" and "high bound" in labels
    first = [line for line in fig.axes[0].lines if line.get_label().startswith("first outside")]
    assert len(first) == 1 and first[0].get_ydata()[0] > 1.2
    assert (tmp_path / "f.png").stat().st_size > 10_000


# ---- the pytest plugin in a user's suite -------------------------------------------------

def test_the_plugin_is_registered_through_pytest11():
    points = [e for e in importlib.metadata.entry_points(group="pytest11")
              if e.value == "spintether_fmu.cosim.testing"]
    assert len(points) == 1


USER_TESTS = '''
from spintether_fmu.cosim.testing import assert_commands_within, assert_settles

FMU = {fmu!r}
MASTERS = []


def damping(gain):
    def law(t, y):
        return {{"u": -gain * y["v"]}}
    return law


def run(master, gain):
    MASTERS.append(master)
    master.add_fmu("h", FMU, parameters={{"omega": 2.0}})
    master.add_controller(damping(gain), {{"v": "h.v"}}, {{"u": "h.u"}}, period=0.05,
                          name="damper")
    return master.run(stop_time=20.0, output_interval=0.05)


def test_damped_settles(master):
    result = run(master, 2.0)
    assert_settles(result, "h.x", target=0.0, tolerance=0.01, by=10.0)
    assert_commands_within(result, "damper.u", low=-5, high=5, max_rate=100)


def test_weakly_damped_fails(master):
    result = run(master, 0.05)
    assert_settles(result, "h.x", target=0.0, tolerance=0.01, by=10.0)


def test_masters_were_closed(make_master):
    assert MASTERS and all(n.inst is None for m in MASTERS for n in m.nodes.values())
    make_master()
'''


@pytest.fixture(scope="module")
def harmonic_fmu():
    return fmu_file("test:harmonic")


@pytest.mark.long
@pytest.mark.parametrize("where", ["option", "junitxml", "default"])
def test_plugin_fixtures_and_failure_plot_in_a_user_suite(pytester, harmonic_fmu, where):
    """In a user's suite (pip install is enough: no conftest): the ``master`` fixture
    runs a damped oscillator (ẍ = -4x - k ẋ by a Python controller) and is closed after each
    test; with k = 2 x settles within 0.01 by t = 10, with k = 0.05 (decay e^(-0.025 t)) it
    does not, and the failure says when and by how much and saves the plot as
    <test id>.png where asked (--spintether-plots), next to --junitxml, or in
    test-results/."""
    pytester.makepyfile(test_loop=USER_TESTS.format(fmu=str(harmonic_fmu)))
    args = ["-p", "no:randomly", "-p", "no:cacheprovider"]
    folder = {"option": pytester.path / "plots", "junitxml": pytester.path / "reports",
              "default": pytester.path / "test-results"}[where]
    if where == "option":
        args += ["--spintether-plots", str(folder)]
    elif where == "junitxml":
        args += [f"--junitxml={folder / 'junit.xml'}"]
    run = pytester.runpytest_subprocess(*args)
    run.assert_outcomes(passed=2, failed=1)
    out = run.stdout.str()
    assert re.search(r"h\.x does not settle by t = 10 within \[-0\.01 m, 0\.01 m\]: it "
                     r"first leaves at t = 10 with -?0\.\d+ m, 0\.\d+ m outside", out), out
    plot = folder / "test_loop.py_test_weakly_damped_fails.png"
    assert plot.is_file() and plot.stat().st_size > 10_000
    assert f"plot of the offending signal: {plot}" in out.replace("\n", "")
    if where == "junitxml":
        assert "spintether_plot" in (folder / "junit.xml").read_text()
