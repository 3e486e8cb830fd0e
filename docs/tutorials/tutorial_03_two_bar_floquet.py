"""
Floquet analysis of the two-bar tether (the paper's Fig. 5)
===========================================================

With no current the ProSEDS two-bar tether rests on the local vertical and oscillates in
four pairs of normal modes: the rigid librations (frequencies √3 in-plane and 2
out-of-plane, per orbital rate) and the lateral "skip-rope" modes of the bent tether
(ω2 ≈ 8.81 and ω4 ≈ 8.87). A constant current ε1 replaces the vertical by a periodic
orbit; its Floquet multipliers tell whether that orbit is stable. This tutorial computes
them step by step through FMI calls only, then sweeps the current and inclination on a
reduced grid of the paper's Fig. 5.
"""

# %%
# The unforced modes, from the FMU's Jacobian
# -------------------------------------------
# :func:`~spintether_fmu.cosim.stability.linearize` asks the Model Exchange FMU for its
# exact Jacobian (``fmi2GetDirectionalDerivative``, complex step in our FMUs). The
# ProSEDS mass ratios are :data:`~spintether_fmu.cosim.tether_stability.PROSEDS`.
import math

import matplotlib.pyplot as plt
import numpy as np

from spintether_fmu.cosim.published import PERIODIC_SOLUTION_RANGE, PROSEDS_LATERAL_FREQUENCIES
from spintether_fmu.cosim.stability import Flow, label_modes, linearize, periodic_orbit
from spintether_fmu.cosim.sweep import sweep
from spintether_fmu.cosim.tether_floquet import LATERAL, RIGID, chain_eps, pair_moduli
from spintether_fmu.cosim.tether_stability import (PROSEDS, TWO_BAR_ORDER, TWO_BAR_STEP,
                                                   TWO_BAR_SYMMETRY, TWO_PI,
                                                   two_bar_modes, two_bar_problem)

lin = linearize("TwoBarTether", np.zeros(8), parameters=PROSEDS)
print("free frequencies per orbital rate:", np.round(lin.frequencies(), 4))
print(f"{PROSEDS_LATERAL_FREQUENCIES.source.cite()}: ω2, ω4 = "
      f"{PROSEDS_LATERAL_FREQUENCIES.printed()}")

# %%
# One periodic orbit, by shooting
# -------------------------------
# At i = 45° and ε1 = 0.5 the orbit is found by Newton's method on the Co-Simulation FMU:
# one ``fmi2DoStep`` per trajectory, in fixed steps (``cs_fixed_step``) so that the map
# from start point to end point is smooth and central differences give its Jacobian to
# ~1e-9. The orbit has a half-period mirror symmetry, ``(θ, φ)(ν + π) = (θ, −φ)(ν)``, so
# shooting runs over half an orbit only.
point = {"inclination": math.radians(45.0), "eps1": 0.5}
flow = Flow("TwoBarTether", {**PROSEDS, "inclination": point["inclination"]},
            {"eps1": point["eps1"]}, fixed_step=TWO_BAR_STEP, order=TWO_BAR_ORDER)
try:
    orbit = periodic_orbit(flow, TWO_PI, np.zeros(8), symmetry=TWO_BAR_SYMMETRY)
    times = np.linspace(0.0, TWO_PI, 129)
    path = flow.trajectory(orbit.x0, times)
finally:
    flow.close()
print(f"Newton: {orbit.iterations} iterations, {orbit.runs} FMU runs, scaled residual "
      f"{orbit.residual:.1e}; det M = {orbit.determinant:.10f} (1: the flow preserves "
      "volume)")

# %%
# Each multiplier is named after the unforced normal mode its eigenvector continues
# (:func:`~spintether_fmu.cosim.tether_stability.two_bar_modes`,
# :func:`~spintether_fmu.cosim.stability.label_modes`). They come in complex-conjugate
# pairs whose product is ``det M = 1``: a pair outside the unit circle is a mode that
# grows every orbit — here the lateral out-of-plane ("skip-rope") mode, which is the
# growth ``spintether demo`` shows in the time domain.
lam, vectors = np.linalg.eig(orbit.monodromy)
labels = label_modes(vectors, *two_bar_modes(PROSEDS))
for name in sorted(set(labels)):
    moduli = sorted(abs(lam[k]) for k in range(8) if labels[k] == name)
    print(f"{name:22s} |λ| = {', '.join(f'{m:.6f}' for m in moduli)}")

# %%
# The multipliers in the complex plane, and the orbit itself: the bars swing out of the
# orbit plane and back once per orbit, mirror images of each other half an orbit apart.
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
circle = np.linspace(0, TWO_PI, 200)
ax1.plot(np.cos(circle), np.sin(circle), "k", lw=0.5)
ax1.plot(orbit.multipliers.real, orbit.multipliers.imag, "o")
ax1.set(aspect="equal", xlabel="Re λ", ylabel="Im λ",
        title="Floquet multipliers, i = 45°, ε1 = 0.5")
names = flow.observe
for k in (0, 1, 2, 3):
    ax2.plot(times / TWO_PI, np.degrees(path[:, k]), label=names[k])
ax2.set(xlabel="orbits", ylabel="angle [deg]", title="the periodic orbit")
ax2.legend(fontsize=8)
fig.tight_layout()

# %%
# The paper's Fig. 5, on a reduced grid
# -------------------------------------
# :func:`~spintether_fmu.cosim.tether_stability.two_bar_problem` wraps the same
# computation as a picklable problem that also names every multiplier after the unforced
# mode its eigenvector continues; :func:`~spintether_fmu.cosim.sweep.sweep` runs it along
# chains of currents (continuation: each point starts from its neighbour's orbit) on two
# worker processes. The paper's grid has 8 inclinations and 61 currents up to
# ``ε1 sin i = 0.6``; this one has 4 inclinations and 8 currents, on to 0.9.
inclinations = (15.0, 30.0, 45.0, 75.0)
chains = [[{"inclination": math.radians(deg), "eps1": float(eps)}
           for eps in chain_eps(0.9, 8, deg)] for deg in inclinations]
result = sweep(two_bar_problem(PROSEDS), chains, workers=2)
print(f"{len(result.records)} points in {result.wall_seconds:.1f} s, "
      f"{sum(r['status'] != 'ok' for r in result.records)} failed")

fig, ax = plt.subplots(figsize=(8, 4.5))
for k, deg in enumerate(inclinations):
    eps = np.array([p["eps1"] for p in result.chains[k]])
    moduli = pair_moduli(result.chain_records(k), RIGID + LATERAL)
    for label in RIGID + LATERAL:
        ax.plot(eps * math.sin(math.radians(deg)), moduli[label][:, 0],
                "-" if label in LATERAL else ":", color=f"C{k}",
                label=f"i = {deg:g}°" if label == LATERAL[1] else None)
ax.axvline(PERIODIC_SOLUTION_RANGE.value, color="k", lw=0.6)
ax.set(xlabel="ε1 sin i", ylabel="|λ| (larger of each pair)", yscale="log",
       title="ProSEDS: lateral pairs solid, rigid pairs dotted")
ax.legend(fontsize=8)
fig.tight_layout()

# %%
# The lateral out-of-plane pair leaves the unit circle as soon as a current flows, at
# every inclination of the grid; the rigid pairs stay on or inside it. The vertical line
# is the end of the paper's range (``ε1 sin i = 0.6``); the reproduction report
# (``spintether reproduce``) runs the full grid and compares every number with the
# paper's.
for k, deg in enumerate(inclinations):
    worst = max((r for r in result.chain_records(k) if r["status"] == "ok"),
                key=lambda r: np.max(np.abs(r["multipliers"])))
    print(f"i = {deg:4g}°: largest |λ| {np.max(np.abs(worst['multipliers'])):.4f} "
          f"({worst['labels'][0]})")
