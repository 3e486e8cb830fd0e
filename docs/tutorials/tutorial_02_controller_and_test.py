"""
Writing a controller and a test around it
=========================================

A controller for the co-simulation master is any object with a sampling ``period``, a
``reset(t0)`` and a ``step(t, measurements) -> commands``
(:class:`spintether_fmu.cosim.controller.Controller`). This tutorial writes one — a
libration damper for the two-bar tether — runs it in the loop with the FMU, and turns
the claim it makes into pytest tests with the fixtures and control assertions of the
package's pytest plugin.
"""

# %%
# The controller
# --------------
# The two-bar tether carries a mean drag current ``eps0`` in its inner bar (the FMU input
# ``eps1``). A constant current pumps the in-plane libration; modulating the current with
# the libration rate ``θ1' = dθ1/dν`` takes that energy out again. The command is clipped
# to ``[0, 2 eps0]``, so the mean current stays ``eps0`` only while the clip is not
# reached: the controller counts how often it is.
import math
from collections.abc import Mapping

import matplotlib.pyplot as plt
import numpy as np

from spintether_fmu.cosim.master import Master


class LibrationDamper:
    """``eps1 = eps0 + gain * θ1'``, clipped to ``[0, 2 eps0]``, sampled every ``period``
    (FMU time: radians of orbit)."""

    def __init__(self, eps0: float, gain: float, period: float = 0.05):
        self.eps0, self.gain, self.period = eps0, gain, period
        self.clipped = 0

    def reset(self, t0: float) -> None:          # once, before the first sample
        self.clipped = 0

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
        command = self.eps0 + self.gain * measurements["rate"]
        bounded = min(max(command, 0.0), 2 * self.eps0)
        self.clipped += bounded != command
        return {"eps1": bounded}


# %%
# In the loop
# -----------
# The master instantiates the FMU (Model Exchange by default, integrated by CVode), samples
# the controller every ``period`` and holds its commands in between. Measurements and
# commands are wired by name: ``"<fmu>.<variable>"``.
ORBIT = 2 * math.pi


def fly(master: Master, gain: float, orbits: float = 8, eps0: float = 0.3):
    """Wire the tether and a damper of ``gain`` into ``master`` and run ``orbits``
    orbits; returns the result and the damper."""
    damper = LibrationDamper(eps0, gain)
    master.add_fmu("tether", "TwoBarTether", parameters={"inclination": math.radians(30)})
    master.add_controller(damper, measurements={"rate": "tether.theta1_rate"},
                          commands={"eps1": "tether.eps1"}, name="damper")
    result = master.run(stop_time=orbits * ORBIT, output_interval=0.05,
                        outputs=["tether.theta1", "tether.eps1"])
    return result, damper


with Master() as m:                  # a Master frees its FMU instances when closed
    open_loop, _ = fly(m, gain=0.0)
with Master() as m:
    closed_loop, damper = fly(m, gain=1.0)
print(f"closed loop: {damper.clipped} of {len(closed_loop.controllers['damper'].times)} "
      "samples clipped")

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for label, r in (("constant current", open_loop), ("damper", closed_loop)):
    ax1.plot(r.time / ORBIT, np.degrees(r["tether.theta1"]), label=label, lw=0.8)
    ax2.plot(r.time / ORBIT, r["tether.eps1"], label=label, lw=0.8)
ax1.set_ylabel("θ1 [deg]")
ax2.set_ylabel("commanded ε1")
ax2.set_xlabel("orbits")
ax2.legend(loc="lower right")
fig.tight_layout()

# %%
# The result records every series (``result["tether.theta1"]``), the controller's log
# (``result.controllers["damper"]``: sample times, measurements, commands) and the run's
# metadata. :meth:`~spintether_fmu.cosim.results.Result.max` and friends take a time
# window:
late = 6 * ORBIT
for label, r in (("constant current", open_loop), ("damper", closed_loop)):
    print(f"{label:16s}: theta1 from {math.degrees(r.min('tether.theta1', after=late)):.3f} "
          f"to {math.degrees(r.max('tether.theta1', after=late)):.3f} deg over the last "
          "two orbits")

# %%
# The test
# --------
# The package installs a pytest plugin, :mod:`spintether_fmu.cosim.testing` (registered
# through the ``pytest11`` entry point: nothing to configure). It gives the fixtures
# ``master`` (a Master closed after the test, also when the test fails) and
# ``make_master`` (as many as the test needs), and assertions that speak control:
# :func:`~spintether_fmu.cosim.testing.assert_settles`,
# :func:`~spintether_fmu.cosim.testing.assert_within`,
# :func:`~spintether_fmu.cosim.testing.assert_overshoot_below` and
# :func:`~spintether_fmu.cosim.testing.assert_commands_within`. A failed one raises
# :class:`~spintether_fmu.cosim.testing.ControlAssertionError`, whose message says when
# and by how much the signal left its bound, and the plugin saves a plot of it.
#
# A test names the claim it checks and asserts it with a margin. The claim here: the
# damper brings θ1 within 0.2° of the centre of the constant current's libration by
# orbit 4 (the run above gets there by orbit 3, see
# :func:`~spintether_fmu.cosim.testing.settling_time`), which the constant current never
# does; its command stays in ``[0, 2 eps0]`` and slews by at most 2 per radian of orbit
# (say, the current supply's limit); and no sample is clipped, so that the comparison is
# at the same mean current. The second test claims the same by orbit 2, which the damper
# does not meet: it is there to show a failure.
import pytest

from spintether_fmu.cosim.testing import (ControlAssertionError, assert_commands_within,
                                          assert_settles, settling_time)

BAND = math.radians(0.2)            # [rad]


def libration_centre(result) -> float:
    """The mean θ1 of a run [rad]."""
    return float(np.mean(result["tether.theta1"]))


def test_damper_settles_the_libration_by_orbit_4(make_master):
    """Within 0.2 deg of the constant current's libration centre from orbit 4 on (the
    constant current is not), the command in [0, 0.6], slewing <= 2 per rad, unclipped."""
    open_loop, _ = fly(make_master(), gain=0.0)
    closed_loop, damper = fly(make_master(), gain=1.0)
    centre = libration_centre(open_loop)
    assert_settles(closed_loop, "tether.theta1", target=centre, tolerance=BAND, by=4 * ORBIT)
    with pytest.raises(ControlAssertionError):
        assert_settles(open_loop, "tether.theta1", target=centre, tolerance=BAND,
                       by=4 * ORBIT)
    assert_commands_within(closed_loop, "damper.eps1", low=0.0, high=0.6, max_rate=2.0)
    assert damper.clipped == 0


def test_damper_settles_the_libration_by_orbit_2(make_master):
    """Too strong a claim (the damper settles at about orbit 3): this test fails."""
    centre = libration_centre(fly(make_master(), gain=0.0)[0])
    closed_loop, _ = fly(make_master(), gain=1.0)
    assert_settles(closed_loop, "tether.theta1", target=centre, tolerance=BAND, by=2 * ORBIT)


settled = settling_time(closed_loop, "tether.theta1", libration_centre(open_loop), BAND)
print(f"the damper settles within 0.2 deg at orbit {settled / ORBIT:.2f}")

# %%
# Running it
# ----------
# In your project the controller is a module and the tests are in, say,
# ``tests/test_libration_damper.py``; ``pytest`` collects and runs them. On this page a
# throw-away project does the same: its test file imports the two functions above, and
# ``pytest.main`` runs it as the ``pytest`` command would (``--spintether-plots`` names
# the folder for the plots of failed control assertions; the default is the folder of
# ``--junitxml``, else ``test-results/``). Here pytest's terminal report is switched off
# (``-p no:terminal``) and the small hook ``Outcomes`` prints what it says about each
# test.
import shutil
import sys
import tempfile
import types
from pathlib import Path


class Outcomes:
    """A pytest plugin printing each test's outcome, its failure message and the report
    sections the spintether plugin adds."""

    def pytest_runtest_logreport(self, report):
        if report.when != "call":
            return
        print(f"{report.head_line}: {report.outcome.upper()}")
        if report.failed:
            print(f"  {report.longrepr.reprcrash.message}")
            for title, text in report.sections:
                if title == "spintether plot":
                    print(f"  {text.replace(str(project), '<project>')}")


project = Path(tempfile.mkdtemp(prefix="damper-project-"))
(project / "pytest.ini").write_text("[pytest]\n")
sys.modules["damper_tests"] = types.ModuleType("damper_tests")
sys.modules["damper_tests"].__dict__.update(
    {name: globals()[name] for name in ("test_damper_settles_the_libration_by_orbit_4",
                                        "test_damper_settles_the_libration_by_orbit_2")})
(project / "test_libration_damper.py").write_text("from damper_tests import *\n")
status = pytest.main([str(project), "--rootdir", str(project), "-p", "no:terminal",
                      "-p", "no:randomly", "-p", "no:cacheprovider",
                      "--spintether-plots", str(project / "plots")], plugins=[Outcomes()])
print(f"pytest exit status {int(status)} (1: a test failed)")

# %%
# The failure says when the signal left the band and by how much; the plugin saved this
# plot of it (the band shaded, the checked window grey, the first violation marked),
# shown here pixel for pixel:
saved = sorted((project / "plots").glob("*.png"))
image = plt.imread(saved[0])
fig = plt.figure(figsize=(image.shape[1] / 100, image.shape[0] / 100), dpi=100)
fig.figimage(image)
shutil.rmtree(project)
for module in ("damper_tests", "test_libration_damper"):
    sys.modules.pop(module, None)

# %%
# A controller that fails stops the run: the master raises
# :class:`~spintether_fmu.cosim.master.SimulationError` naming the controller and the
# sample time, and keeps the partial result on the exception, so a test can assert on
# what happened up to the failure.
from spintether_fmu.cosim.master import SimulationError


def lost_sensor(t, measurements):
    if t > 1.0:
        raise ValueError("rate sensor lost")
    return {"eps1": 0.3}


try:
    with Master() as m:
        m.add_fmu("tether", "TwoBarTether")
        m.add_controller(lost_sensor, ["tether.theta1_rate"], {"eps1": "tether.eps1"},
                         period=0.1)
        m.run(stop_time=ORBIT)
except SimulationError as error:
    print(error)
    print(f"partial result: status {error.result.status!r}, recorded up to "
          f"t = {error.result.time[-1]:.3f}")
