"""
Simulating each model in FMPy
=============================

Every model of the registry is a standalone FMI 2.0 FMU: FMPy (or any FMI tool) runs it
with no code of ours. This tutorial loops over :func:`spintether_fmu.models`, so a model
added to ``fmu_src/`` shows up here too, reads each model's declaration
(:func:`spintether_fmu.describe`: time unit, states, default experiment) and runs it in
Co-Simulation, the FMU integrating itself.
"""

# %%
# The models and their FMU time
# -----------------------------
# The tether models run in dimensionless time (the argument of latitude ν, or τ = ω_O t:
# 2π per orbit); the formation runs in seconds. :func:`spintether_fmu.fmu_path` builds
# an FMU the first time it is asked for and returns the cached file afterwards.
import math

import fmpy
import matplotlib.pyplot as plt
import numpy as np

import spintether_fmu
from spintether_fmu.constants import MU_EARTH

for name in spintether_fmu.models():
    decl = spintether_fmu.describe(name)
    print(f"{name:18s} time unit {decl.time_unit!r:5s} {len(decl.states):2d} states, "
          f"{len(decl.variables):3d} variables; FMU time: {decl.time_description[:50]}…")

# %%
# One run of each
# ---------------
# One orbit of each tether model, started a little off its equilibrium, and one spin
# period of the formation (its ``spin_ratio`` is −2: the formation turns twice per orbit
# relative to the orbit frame). ``pretension_fraction = 1`` starts the formation's
# tethers stretched as the rigid motion needs, so the axial oscillations are not excited.
# A model this table does not know runs its default experiment.
orbit = 2 * math.pi
radius = spintether_fmu.describe("TetheredFormation").variable("orbit_radius").start
omega_c = math.sqrt(MU_EARTH / radius**3)           # the formation's orbit rate [rad/s]
runs = {
    "OneBarTether": (orbit, {"theta": 0.1, "phi": 0.05}),
    "TwoBarTether": (orbit, {"theta1": 0.1, "phi2": 0.05}),
    "SpinningTether": (orbit, {}),
    "SpinPlaneAveraged": (orbit, {}),
    "TetheredFormation": (math.pi / omega_c, {"pretension_fraction": 1.0, "tilt0": 0.01}),
}

results = {}
for name in spintether_fmu.models():
    decl = spintether_fmu.describe(name)
    stop, start_values = runs.get(name, (decl.default_experiment.get("stop", 1.0), {}))
    results[name] = fmpy.simulate_fmu(
        str(spintether_fmu.fmu_path(name)), fmi_type="CoSimulation", stop_time=stop,
        output_interval=stop / 200, start_values=start_values,
        output=[v.name for v in decl.states[:3]])
    print(f"{name}: {len(results[name])} output points to t = {stop:.4g} "
          f"[{decl.time_unit}]")

# %%
# The first three states of each model, against FMU time in its own unit:
fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.2 * len(results)))
for ax, (name, r) in zip(np.atleast_1d(axes), results.items()):
    decl = spintether_fmu.describe(name)
    for v in decl.states[:3]:
        ax.plot(r["time"], r[v.name], label=f"{v.name} [{v.unit}]")
    ax.set_title(name, fontsize=10)
    ax.set_xlabel(f"FMU time [{decl.time_unit}]")
    ax.legend(fontsize=7, loc="upper right")
fig.tight_layout()

# %%
# What the FMU checks
# -------------------
# A value outside a variable's declared range is refused by the FMU itself, with a
# message naming the variable; FMPy raises it as an exception. The range of every
# variable is on the model's reference page, e.g. :ref:`TwoBarTether-reference`.
try:
    fmpy.simulate_fmu(str(spintether_fmu.fmu_path("TwoBarTether")), stop_time=1.0,
                      start_values={"Lambda": 1.5})
except Exception as error:          # FMPy's FMICallException
    print(f"refused: {type(error).__name__}: {error}")
