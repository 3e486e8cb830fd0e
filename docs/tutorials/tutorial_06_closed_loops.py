"""
Closed loops: LQR and MPC
=========================

Two controllers designed on the FMUs' own linearizations (no model equation is written
again in Python), each run in the loop with a Co-Simulation FMU through the master:

* a periodic LQR that holds the ProSEDS two-bar tether on its periodic orbit, which a
  constant drag current makes unstable
  (:class:`~spintether_fmu.controllers.lqr.PeriodicOrbitLQR`);
* a 30° slew of a spinning tether's spin plane by its current, with an LQR and with a
  model-predictive controller that keeps the current's slew rate inside a limit
  (:class:`~spintether_fmu.controllers.lqr.SpinAxisLQR`,
  :class:`~spintether_fmu.controllers.mpc.CurrentMPC`).
"""

# %%
# Holding the two-bar tether on its unstable periodic orbit
# ---------------------------------------------------------
# At i = 45° a constant current ε1 = 0.5 makes the lateral out-of-plane mode grow by
# about 7 % per orbit (tutorial 3). The LQR is designed at construction: the periodic
# orbit by shooting, the FMU linearized along it (directional derivatives), discretized
# over each of 64 samples per orbit, and the periodic Riccati equation solved. It
# modulates ε1 within [0, 1] around the same mean 0.5.
import math

import matplotlib.pyplot as plt
import numpy as np

from spintether_fmu.controllers.baselines import ConstantCommand
from spintether_fmu.controllers.lqr import PeriodicOrbitLQR, SpinAxisLQR
from spintether_fmu.controllers.mpc import CurrentMPC
from spintether_fmu.cosim.master import Master
from spintether_fmu.cosim.tether_stability import PROSEDS, TWO_BAR_SYMMETRY

ORBIT = 2 * math.pi
tether = {**PROSEDS, "inclination": math.radians(45.0)}
lqr = PeriodicOrbitLQR("TwoBarTether", tether, nominal={"eps1": 0.5},
                       bounds={"eps1": [0.0, 1.0]}, symmetry=TWO_BAR_SYMMETRY, samples=64)
print(f"largest Floquet multiplier {np.max(np.abs(lqr.open_loop_multipliers)):.4f} per "
      f"orbit open loop, {np.max(np.abs(lqr.gain.closed_loop_multipliers)):.4f} with the LQR")

# %%
# Both loops start on the orbit with the outer bar kicked 0.005 rad out of the orbit
# plane; the lateral deviation is the bend of the tether away from the orbit's bend at
# the same phase.
start = lqr.orbit.x0.copy()
start[3] += 0.005                   # phi2
deviation = {}
for label, controller, measured in (
        ("constant current", ConstantCommand({"eps1": 0.5}, period=lqr.h), {}),
        ("periodic LQR", lqr, {s: f"t.{s}" for s in lqr.states})):
    with Master() as m:
        m.add_fmu("t", "TwoBarTether", kind="CoSimulation",
                  parameters={**tether, **dict(zip(lqr.states, start))})
        m.add_controller(controller, measured, {"eps1": "t.eps1"}, period=lqr.h)
        r = m.run(stop_time=12 * ORBIT, output_interval=lqr.h,
                  outputs=[f"t.{s}" for s in lqr.states])
    x = np.column_stack([r[f"t.{s}"] for s in lqr.states])
    on_orbit = np.resize(lqr.x_orbit, x.shape)
    bend = (x[:, 2:4] - x[:, 0:2]) - (on_orbit[:, 2:4] - on_orbit[:, 0:2])
    deviation[label] = (r.time / ORBIT, np.hypot(bend[:, 0], bend[:, 1]))

fig, ax = plt.subplots(figsize=(8, 3.8))
for label, (orbits, dev) in deviation.items():
    ax.semilogy(orbits, np.degrees(dev) + 1e-12, label=label, lw=0.8)
ax.set(xlabel="orbits", ylabel="lateral deviation [deg]",
       title="ProSEDS, i = 45°, mean ε1 = 0.5")
ax.legend()
fig.tight_layout()
for label, (orbits, dev) in deviation.items():
    first, last = dev[orbits <= 1].max(), dev[orbits >= 11].max()
    print(f"{label:16s}: peak deviation {math.degrees(first):.3g}° in orbit 1, "
          f"{math.degrees(last):.3g}° in orbit 12")

# %%
# Slewing a spinning tether's spin plane: LQR and MPC
# ---------------------------------------------------
# The spec's example spinning tether (ε = 0.333 per ampere) on an orbit i = 50°, e = 0.2,
# spinning at Ω = 30 times the mean motion, starts with its spin plane in the orbit plane
# (normal θ = 0, β = i) and is commanded to θ = 0, β = 80°: 30° away. The current is the
# sum of two harmonics of the spin phase, ``cos 2φ`` and ``sin 2φ``, peak 10 A. The
# controllers are designed on the averaged model (SpinPlaneAveraged) and run on the full
# one (SpinningTether). Three laws:
#
# * ``lqr``: the saturated LQR, magnitude bound only;
# * ``clipped``: the same LQR with its commands rate-clipped to 15 A per radian of true
#   anomaly;
# * ``mpc``: MPC over half an orbit (a QP solved by DAQP at every update), both limits
#   inside the optimization.
DEG = math.pi / 180
design = dict(inclination=50 * DEG, eccentricity=0.2, spin_rate=30.0, theta_ref=0.0,
              beta_ref=80 * DEG, current_limit=10.0,
              inputs=["current_cos2phi", "current_sin2phi"])
laws = {"lqr": SpinAxisLQR(**design),
        "clipped": SpinAxisLQR(slew_rate_limit=15.0, **design),
        "mpc": CurrentMPC(slew_rate_limit=15.0, horizon=16, **design)}
runs = {}
for name, controller in laws.items():
    with Master() as m:
        m.add_fmu("t", "SpinningTether", kind="CoSimulation",
                  parameters=dict(inclination=50 * DEG, eccentricity=0.2, spin_rate0=30.0,
                                  theta0=0.0, beta0=50 * DEG))
        m.add_controller(controller, *controller.wiring("t"), name="ctrl")
        r = m.run(stop_time=3.5 * ORBIT, output_interval=ORBIT / 64,
                  outputs=["t.kB_x", "t.kB_y", "t.kB_z"])
    normal = np.column_stack([r["t.kB_x"], r["t.kB_y"], r["t.kB_z"]])
    runs[name] = (r.time / ORBIT, np.degrees(np.arccos(np.clip(normal @ controller.normal,
                                                               -1.0, 1.0))))

# %%
# The pointing error (angle between the spin-plane normal and the commanded one), and the
# harmonic amplitudes the controllers command at their 32 updates per orbit: the
# controllers' own logs (:meth:`~spintether_fmu.controllers.spin.SpinController.update_log`,
# :meth:`~spintether_fmu.controllers.spin.SpinController.slew_rates`).
fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
for name, controller in laws.items():
    orbits, error = runs[name]
    ax1.semilogy(orbits, error, label=name)
    log = controller.update_log()
    ax2.plot(log["nu"] / ORBIT, log["current_cos2phi"], label=f"{name}: cos 2φ", lw=0.8)
ax1.axhline(1.0, color="k", lw=0.6)
ax1.set(ylabel="pointing error [deg]", title="30° spin-plane slew")
ax2.set(xlabel="orbits", ylabel="amplitude [A]")
ax1.legend()
ax2.legend(fontsize=7)
fig.tight_layout()

for name, controller in laws.items():
    orbits, error = runs[name]
    above = np.nonzero(error > 1.0)[0]
    settled = (f"within 1° for good after {orbits[above[-1] + 1]:.2f} orbits"
               if above[-1] + 1 < len(orbits) else f"not within 1° by {orbits[-1]:g} orbits")
    print(f"{name:8s}: {settled}; amplitudes ramp at "
          f"up to {np.max(controller.slew_rates()):.1f} A/rad (limit 15), peak current "
          f"{np.max(controller.peak_currents()):.2f} A")

# %%
# The saturated LQR is fastest but ramps its amplitudes faster than the limit; clipping
# its commands to the limit makes it slower than the MPC, which plans with the limit.
# ``scenarios/spin_slew.toml`` runs the same comparison for 8 orbits
# (``spintether run scenarios/spin_slew.toml --plot``).
