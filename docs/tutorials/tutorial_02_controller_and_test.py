"""
Writing a controller and a test around it
=========================================

A controller for the co-simulation master is any object with a sampling ``period``, a
``reset(t0)`` and a ``step(t, measurements) -> commands``
(:class:`spintether_fmu.cosim.controller.Controller`). This tutorial writes one — a
libration damper for the two-bar tether — runs it in the loop with the FMU, and turns
the claim it makes into a pytest test.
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


def run(gain: float, orbits: float = 8, eps0: float = 0.3):
    damper = LibrationDamper(eps0, gain)
    with Master() as m:
        m.add_fmu("tether", "TwoBarTether", parameters={"inclination": math.radians(30)})
        m.add_controller(damper, measurements={"rate": "tether.theta1_rate"},
                         commands={"eps1": "tether.eps1"}, name="damper")
        result = m.run(stop_time=orbits * ORBIT, output_interval=0.05,
                       outputs=["tether.theta1", "tether.eps1"])
    return result, damper


open_loop, _ = run(gain=0.0)
closed_loop, damper = run(gain=1.0)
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
# window, which is what a test asserts on:
def spread(result) -> float:
    """Peak-to-peak θ1 over the last quarter of the run [rad]."""
    late = result.time >= 0.75 * result.time[-1]
    return float(np.ptp(result["tether.theta1"][late]))


print(f"theta1 peak-to-peak over the last two orbits: "
      f"{math.degrees(spread(open_loop)):.3f} deg open loop, "
      f"{math.degrees(spread(closed_loop)):.4f} deg closed loop "
      f"({spread(open_loop) / spread(closed_loop):.0f}x smaller)")

# %%
# The test
# --------
# A test names the claim it checks and asserts it with a stated margin (here: at most a
# fifth of the open loop's libration, where the run above measures a much larger factor,
# and no sample clipped, so that the comparison is at the same mean current). Put the
# controller in a module of your project and this function in
# ``tests/test_libration_damper.py``, and ``pytest`` collects and runs it; here it is
# called directly.


def test_damper_shrinks_the_libration_at_the_same_mean_current():
    """The rate damper leaves less than a fifth of the constant current's in-plane
    libration after 8 orbits, without ever clipping its command."""
    open_loop, _ = run(gain=0.0)
    closed_loop, damper = run(gain=1.0)
    assert spread(closed_loop) < spread(open_loop) / 5
    assert damper.clipped == 0
    assert np.all(closed_loop["tether.eps1"] >= 0.0)


test_damper_shrinks_the_libration_at_the_same_mean_current()
print("test passed")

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
