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
# One orbit of each tether model, started a little off its equilibrium, twenty orbits of
# the spin plane's slow averaged motion (its normal ``k_B`` in orbit-frame components,
# started about 37° from the orbit normal), and one spin period of the formation (its
# ``spin_ratio`` is −2: it turns twice per orbit relative to the orbit frame) started 3°
# off its Likins–Pringle axis, with its tethers pre-stretched as the rigid motion needs
# (``pretension_fraction = 1``). A model this table does not know runs its default
# experiment and shows its first three states.
orbit = 2 * math.pi
radius = spintether_fmu.describe("TetheredFormation").variable("orbit_radius").start
omega_c = math.sqrt(MU_EARTH / radius**3)           # the formation's orbit rate [rad/s]
runs = {   # model: (stop time, start values, variables to plot)
    "OneBarTether": (orbit, {"theta": 0.1, "phi": 0.05}, ["theta", "phi"]),
    "TwoBarTether": (orbit, {"theta1": 0.1, "phi2": 0.05},
                     ["theta1", "phi1", "theta2", "phi2"]),
    "SpinningTether": (orbit, {}, ["iB_x", "iB_y", "iB_z"]),
    "SpinPlaneAveraged": (20 * orbit, {"theta0": 0.6, "beta0": 1.2},
                          ["kB_O_x", "kB_O_y", "kB_O_z"]),
    "TetheredFormation": (math.pi / omega_c,
                          {"pretension_fraction": 1.0, "tilt0": math.radians(3.0)},
                          ["lp_axis_error", "off_nadir_angle"]),
}

results, plotted = {}, {}
for name in spintether_fmu.models():
    decl = spintether_fmu.describe(name)
    stop, start_values, names = runs.get(
        name, (decl.default_experiment.get("stop", 1.0), {}, [v.name for v in decl.states[:3]]))
    plotted[name] = [decl.variable(n) for n in names]
    results[name] = fmpy.simulate_fmu(
        str(spintether_fmu.fmu_path(name)), fmi_type="CoSimulation", stop_time=stop,
        output_interval=stop / 400, start_values=start_values, output=names)
    print(f"{name}: {len(results[name])} output points to t = {stop:.4g} "
          f"[{decl.time_unit}]")

# %%
# Against FMU time, in each model's own unit:
fig, axes = plt.subplots(len(results), 1, figsize=(8, 2.2 * len(results)))
for ax, (name, r) in zip(np.atleast_1d(axes), results.items()):
    for v in plotted[name]:
        ax.plot(r["time"], r[v.name], label=f"{v.name} [{v.unit}]")
    ax.set_title(name, fontsize=10)
    ax.set_xlabel(f"FMU time [{spintether_fmu.describe(name).time_unit}]")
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
