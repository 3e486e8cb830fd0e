"""
The tethered formation about the Likins–Pringle axis
====================================================

Three satellites and two end bodies joined by nine tethers spin about their symmetry
axis on a circular orbit. A rigid body spinning relative to the orbit frame has relative
equilibria — the Likins–Pringle (LP) equilibria — with the axis fixed in the orbit frame
at the half-cone angle Φ from the orbit normal, ``cos Φ = (1 + k_t) ν̂_s / (4 k_t)``
(``k_t`` the inertia ratio, ``ν̂_s`` the spin ratio). This tutorial checks the FMU's
formation against that rigid-body theory and the thesis it comes from: the half-cone
angles, the motion about the LP axis, the Floquet multipliers of the five-body model, and
the stability map over spin rate and size.
"""

# %%
# Half-cone angles of the thesis's cases
# --------------------------------------
# The FMU computes the rigid-body quantities as calculated parameters at initialization
# (:ref:`TetheredFormation-reference`); :func:`spintether_fmu.formation.simulate` runs
# the FMU in Co-Simulation with large communication steps and reads any variable.
import math

import matplotlib.pyplot as plt
import numpy as np

from spintether_fmu import formation as theory
from spintether_fmu.cosim.formation_stability import formation_floquet, stability_map
from spintether_fmu.cosim.published import FORMATION_HALF_CONE_ANGLE_DEG

for name, parameters in theory.THESIS_CASES.items():
    r = theory.simulate(parameters, 1.0, 1.0, ["half_cone_angle", "k_t"])
    published = FORMATION_HALF_CONE_ANGLE_DEG[name]
    print(f"{name:12s} k_t = {r['k_t'][0]:+.4f}  Φ = {math.degrees(r['half_cone_angle'][0]):.4f}° "
          f"(thesis {published.value}°, {published.source.location})")

# %%
# The motion about the Likins–Pringle axis
# ----------------------------------------
# Started 3° away from the LP axis (``tilt0``) with the tethers pre-stretched as the
# rigid motion needs (``pretension_fraction = 1``), the symmetry axis circles the LP
# axis — the rigid body's two nutation modes — while the deformation of the formation
# (the angle between its axis and its triangle's normal) stays tiny. One orbit,
# ``2π/ω_c`` ≈ 2 h:
reference = theory.THESIS_CASES["reference"]
omega_c = theory.orbit_rate(8.0e6)
run = theory.simulate({**reference, "pretension_fraction": 1.0, "tilt0": math.radians(3.0)},
                      2 * math.pi / omega_c, 30.0,
                      ["lp_axis_error", "off_nadir_angle", "axis_normal_angle", "n_slack"])
fig, ax = plt.subplots(figsize=(8, 3.6))
hours = run["time"] / 3600
ax.plot(hours, np.degrees(run["lp_axis_error"]), label="axis from the LP axis")
ax.plot(hours, np.degrees(run["axis_normal_angle"]) * 1e3, label="deformation × 1000")
ax.set(xlabel="time [h]", ylabel="angle [deg]",
       title="reference formation, started 3° off the LP axis")
ax.legend()
fig.tight_layout()
print(f"largest distance from the LP axis {math.degrees(run['lp_axis_error'].max()):.2f}°, "
      f"slack tethers at any time: {int(run['n_slack'].max())}")

# %%
# Floquet multipliers of the five-body model
# ------------------------------------------
# The LP motion is periodic with the spin period ``2π/|ν_s|``.
# :func:`~spintether_fmu.cosim.formation_stability.formation_floquet` computes the
# monodromy matrix of the 30-state FMU over one spin period by the exponential midpoint
# rule on its exact Jacobian along the motion. The rigid-body theory predicts four of the
# 30 multipliers, ``exp(±2πi ω_k/|ν̂_s|)`` from the modal frequencies ω_k of its
# characteristic polynomial; the others belong to the tethers' stretching modes and to
# the neutral directions near +1. With 90 and 180 steps per spin period (the report's
# full run uses 360):
for steps in (90, 180):
    floquet = formation_floquet(reference, steps=steps)
    print(f"{steps} steps: rigid-body multipliers matched to {floquet.match().max():.1e}; "
          f"largest |λ| {floquet.max_modulus:.4f}")
predicted = floquet.predicted()

# %%
# The rigid-body multipliers agree with the theory to the step's accuracy. The largest
# modulus is the error of the exponential rule, not an instability: its distance from
# the unit circle shrinks with the step (compare the two lines above).
fig, ax = plt.subplots(figsize=(5, 5))
circle = np.linspace(0, 2 * np.pi, 200)
ax.plot(np.cos(circle), np.sin(circle), "k", lw=0.5)
ax.plot(floquet.multipliers.real, floquet.multipliers.imag, "o", ms=4, label="five-body FMU")
ax.plot(predicted.real, predicted.imag, "x", ms=10, label="rigid-body theory")
ax.set(aspect="equal", xlabel="Re λ", ylabel="Im λ", title="multipliers over one spin period")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# The stability map
# -----------------
# Over spin ratio and L/D (m_s = 200 kg, m_e = 100 kg, D = 10 km):
# :func:`~spintether_fmu.cosim.formation_stability.stability_map` combines the rigid
# body's linear stability, the tautness of all nine tethers at the equilibrium (five-body
# statics) and the thesis's criterion on the half-cone angle (the axis near nadir).
grid = stability_map(np.linspace(-4.0, -0.5, 15), np.linspace(6, 15, 10))
labels = ["no equilibrium", "rigid unstable", "stable, a tether slack",
          f"stable, taut, Φ < {grid.criterion_deg:g}°", f"stable, taut, Φ ≥ {grid.criterion_deg:g}°"]
fig, ax = plt.subplots(figsize=(8, 4.5))
image = ax.pcolormesh(grid.spin_ratios, grid.size_ratios, grid.code, shading="nearest",
                      cmap=plt.get_cmap("viridis", 5), vmin=-0.5, vmax=4.5)
bar = fig.colorbar(image, ticks=range(5))
bar.ax.set_yticklabels(labels, fontsize=7)
ax.set(xlabel="spin ratio ν_s/ω_c", ylabel="L/D")
fig.tight_layout()
for size, low, high, count in grid.good_spans():
    print(f"L/D = {size:5.2f}: every criterion met for spin ratios {low:.2f} … {high:.2f}")
