"""
The spin-plane map and the slides' three cases
==============================================

A fast-spinning electrodynamic tether keeps its spin plane, whose normal ``k_B`` moves
slowly under the gravity-gradient torque averaged over a spin turn. The averaged model
(:ref:`SpinPlaneAveraged-reference`) on an elliptic orbit is periodic in the true anomaly
ν, so its one-orbit map ``k_B(ν = 0) ↦ k_B(ν = 2π)`` — a stroboscopic (Poincaré) map of
the sphere onto itself, area preserving — holds the whole long-term behaviour: its fixed
points are the spin plane's equilibria and one-orbit periodic motions. This tutorial
draws the map's phase portrait at the slides' orbit (i = 50°, e = 0.75) and classifies
their three cases from it.
"""

# %%
# The one-orbit map
# -----------------
# :class:`~spintether_fmu.cosim.tether_stability.SpinPlaneMap` runs the Co-Simulation FMU
# over one orbit per call (one ``fmi2DoStep`` in fixed steps), started at perigee through
# the parameters ``theta0, beta0`` and read through the unit-vector outputs
# ``kB_x, kB_y, kB_z``. The angles are the 3-1-3 angles (θ, β) of
# ``k_B = (sin θ sin β, −cos θ sin β, cos β)``; (θ, β) and (θ ± 180°, −β) are the same
# normal, so β is drawn in [0°, 180°].
import math

import matplotlib.pyplot as plt
import numpy as np

from spintether_fmu.cosim.published import SLIDES_CASES, SPIN_PLANE_ORBIT
from spintether_fmu.cosim.spin_plane_equilibria import (classify_slides_case,
                                                        equivalent_angles, map_fixed_points)
from spintether_fmu.cosim.tether_stability import (SpinPlaneMap, euler_of_normal,
                                                   normal_of_euler)

inclination_deg, eccentricity = SPIN_PLANE_ORBIT.values
inclination = math.radians(inclination_deg)
print(f"orbit: i = {inclination_deg:g}°, e = {eccentricity:g} "
      f"({SPIN_PLANE_ORBIT.source.cite()})")


def angles(k) -> tuple[float, float]:
    """(θ, β) [deg] of a normal, β in [0°, 180°]."""
    theta, beta = (math.degrees(a) for a in euler_of_normal(k))
    return equivalent_angles(theta, beta) if beta < 0 else (theta, beta)


def orbit_of(spin_map, theta_deg, beta_deg, orbits):
    """(θ, β) [deg] after 0, 1, …, ``orbits`` orbits."""
    k = normal_of_euler(math.radians(theta_deg), math.radians(beta_deg))
    points = [angles(k)]
    for _ in range(orbits):
        k = spin_map(k)
        points.append(angles(k))
    return np.array(points)


# %%
# Phase portraits
# ---------------
# For each spin direction (Ω = ±8 spin rates per mean motion): the map's iterates from
# a few starts spread over the sphere (grey), its fixed points found by Newton's method
# from starts on the sphere (:func:`~spintether_fmu.cosim.spin_plane_equilibria.map_fixed_points`;
# circles: elliptic, i.e. stable; crosses: hyperbolic), and the slides' cases at that
# spin (coloured).
starts = [(theta, beta) for theta in (-120.0, 0.0, 120.0) for beta in (20.0, 60.0, 100.0,
                                                                       140.0)]
fixed_points = {}
fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
for ax, spin in zip(axes, (8.0, -8.0)):
    spin_map = SpinPlaneMap(inclination, eccentricity, spin)
    try:
        for theta0, beta0 in starts:
            path = orbit_of(spin_map, theta0, beta0, 30)
            ax.plot(path[:, 0], path[:, 1], ".", color="0.6", ms=2)
        for k, (name, case) in enumerate(SLIDES_CASES.items()):
            if case.spin_rate == spin:
                path = orbit_of(spin_map, case.theta0_deg, case.beta0_deg, 30)
                ax.plot(path[:, 0], path[:, 1], "o", ms=3, color=f"C{k}",
                        label=f"case {name}: {case.behaviour}")
    finally:
        spin_map.close()
    fixed_points[spin] = map_fixed_points(inclination, eccentricity, spin, starts=16)
    for fp in fixed_points[spin]:
        theta, beta = equivalent_angles(fp.theta_deg, fp.beta_deg) if fp.beta_deg < 0 \
            else (fp.theta_deg, fp.beta_deg)
        ax.plot(theta, beta, "ko" if fp.kind == "elliptic" else "kx", ms=7, mfc="none")
    ax.set(xlim=(-180, 180), ylim=(0, 180), xlabel="θ [deg]",
           title=f"one-orbit map, Ω = {spin:+g}")
    ax.legend(fontsize=7, loc="lower right")
axes[0].set_ylabel("β [deg]")
fig.tight_layout()

# %%
# The orbit normal ``±k_O`` (θ = 0, β = i and its antipode) is an equilibrium of the
# averaged model for every eccentricity; whether it is stable depends on the spin
# direction:
for spin, points in fixed_points.items():
    print(f"Ω = {spin:+g}:")
    for fp in points:
        print(f"   θ = {fp.theta_deg:8.2f}°, β = {fp.beta_deg:8.2f}°  {fp.kind:10s} "
              f"|λ| = {abs(fp.multipliers[0]):.4f}, {abs(fp.multipliers[1]):.4f}")

# %%
# The slides' three cases
# -----------------------
# :func:`~spintether_fmu.cosim.spin_plane_equilibria.classify_slides_case` runs Newton
# from each case's start on the one-orbit map, then on the two-orbit map, and reports the
# fixed point it converges to when that lies within 5° of the start: the slides' "stable
# equilibrium", "unstable equilibrium" and "periodic orbit" are then an elliptic and a
# hyperbolic fixed point of the one-orbit map and an elliptic fixed point of the
# two-orbit map (a period-two orbit).
for name, case in SLIDES_CASES.items():
    c = classify_slides_case(name, inclination, eccentricity, case)
    fp = c.fixed_point
    print(f"case {name} (θ0 = {case.theta0_deg}°, β0 = {case.beta0_deg}°, "
          f"Ω = {case.spin_rate:+g}; slides: {case.behaviour}): fixed point of the "
          f"{c.orbits}-orbit map at θ = {fp.theta_deg:.2f}°, β = {fp.beta_deg:.2f}°, "
          f"{c.distance_deg:.3f}° from the start, {fp.kind}")
