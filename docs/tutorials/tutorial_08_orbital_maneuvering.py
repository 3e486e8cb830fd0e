"""
Orbital maneuvering: the optimal spin plane and a closed-loop deorbit
=====================================================================

A spinning electrodynamic tether can thrust in directions a hanging one cannot: the
current, commanded in harmonics of the spin, gives a mean Lorentz force from its first
harmonic ``c`` only, ``⟨F⟩ = (L/2)(P⊥ c) × B`` with ``P⊥`` the projection onto the spin
plane. Which spin plane moves an orbital element fastest, and does a controller in the
loop get that rate? This tutorial computes the optimal spin plane of the semi-major axis
(:func:`~spintether_fmu.cosim.maneuvering.optimal_spin_plane`), compares it with the
hanging tether and with the spin plane in the orbit plane, and then flies two orbits of a
deorbit with :class:`~spintether_fmu.controllers.maneuver.SpinningManeuver` against the
coupled orbit-attitude FMU (:ref:`SpinningTetherOrbit-reference`), checking the achieved
change against the prediction.
"""

# %%
# The optimal spin plane
# ----------------------
# The spec's example tether (end masses 100 and 20 kg, a 10 kg tether 5 km long) on a
# circular 700 km orbit at 60° inclination, first-harmonic amplitude ``|c| ≤ I1 = 1 A``.
# :func:`~spintether_fmu.cosim.maneuvering.sample_orbit` runs the FMU for one orbit
# without current and reads the orbit, the geomagnetic field ``B`` and the Gauss vectors
# ``g_q`` (``dq/dt = g_q · f``) at 360 times; the best rate of ``q`` with the spin plane
# held at normal ``k`` is then ``(L I1/2m)⟨|k × (B × g_q)|⟩``, maximized over the sphere
# of normals.
import math

import matplotlib.pyplot as plt
import numpy as np

from spintether_fmu.controllers.maneuver import SpinningManeuver
from spintether_fmu.cosim.maneuvering import optimal_spin_plane, plot_rate_map, sample_orbit
from spintether_fmu.cosim.master import Master
from spintether_fmu.spinning_orbit import spinning_orbit_parameters

parameters = spinning_orbit_parameters(altitude_km=700, inclination_deg=60)
orbit = sample_orbit(parameters)
optimum = optimal_spin_plane(orbit, "a", current=1.0)
azimuth, elevation = optimum.orbital_angles
print(f"k*: azimuth {math.degrees(azimuth):.1f} deg from the node, elevation "
      f"{math.degrees(elevation):.1f} deg toward the orbit normal")
for label, rate in (("hanging tether", optimum.rate_hanging),
                    ("spin plane = orbit plane", optimum.rate_orbit_plane),
                    ("optimal spin plane k*", optimum.rate)):
    print(f"{label:25s} best |da| per orbit {optimum.per_orbit(rate) / 1e3:.3f} km")

# %%
# The map of the rate over the spin-plane normals (one hemisphere: ``k`` and ``−k`` are
# the same plane). The spin plane in the orbit plane (the top edge, elevation 90°) gets
# less than half of the optimum for the semi-major axis; the optimal normal lies close
# to the orbit plane (its elevation is printed above), so the optimal spin plane is
# nearly perpendicular to the orbit, and it beats the hanging tether at this inclination
# (``spintether maneuver table`` compares them from 0° to 90°).
fig, ax = plt.subplots(figsize=(8, 3.8))
plot_rate_map(optimum, ax=ax)
fig.tight_layout()

# %%
# A deorbit in the loop
# ---------------------
# :class:`~spintether_fmu.controllers.maneuver.SpinningManeuver` is the optimal-current
# law ``c = −s P⊥(B × g_a)/|P⊥(B × g_a)|``, sampled 128 times per orbit, with ``s`` as
# large as the peak bound ``max_φ |I(φ)| ≤ I_max`` leaves. It designs on the same orbit
# (it computes ``k*`` itself) and reads the FMU's outputs by name
# (:meth:`~spintether_fmu.controllers.maneuver.SpinningManeuver.wiring`). The FMU starts
# with its spin plane at ``k*`` (3-1-3 angles ``theta0, beta0``), spinning at 20 times
# the orbit rate, and the spin plane is left free. ``cs_tolerance`` is the FMU's own
# integrator tolerance in Co-Simulation; FMU time is ``τ = ω_0 t``, 2π per orbit.
theta0, beta0 = optimum.angles
law = SpinningManeuver(element="a", sign=-1.0, current_limit=1.0,
                       orbit={k: parameters[k] for k in ("semi_major_axis0", "length",
                                                         "inclination0")})
orbits = 2
with Master() as m:
    m.add_fmu("edt", "SpinningTetherOrbit", kind="CoSimulation",
              parameters={**parameters, "theta0": theta0, "beta0": beta0,
                          "cs_tolerance": 1e-8})
    measurements, commands = law.wiring("edt")
    m.add_controller(law, measurements, commands, name="deorbit")
    result = m.run(stop_time=orbits * 2 * math.pi, output_interval=2 * math.pi / 64,
                   outputs=["edt.semi_major_axis", "edt.current_peak"])

a = result["edt.semi_major_axis"]
achieved = (a[-1] - a[0]) / orbits
predicted = law.predicted_changes()
print(f"da per orbit: achieved {achieved / 1e3:.3f} km; predicted on the flown trajectory")
for key, label in (("law", "the law (measured spin plane)"), ("optimal", "plane held at k*"),
                   ("hanging", "hanging tether")):
    print(f"  {label:30s} {predicted[key] / orbits / 1e3:.3f} km")
ratio = achieved * orbits / predicted["optimal"]
print(f"achieved / optimal-plane prediction = {ratio:.4f}")
print(f"peak current at most {result.max('edt.current_peak'):.6f} A (bound 1 A); mean "
      f"thrust amplitude {law.thrust_use()['mean_thrust']:.3f} of the bound")

# %%
# The semi-major axis against the predictions accumulated along the run. The rate of
# ``a`` varies along the orbit (the field ``B`` and the Gauss vector ``g_a`` turn with
# the latitude), so the curves are wavy; the one of the plane held at ``k*`` lies on the
# FMU's:
tau = np.array([e["tau"] for e in law.log])
seconds_per_sample = law.period * orbit.period / (2 * math.pi)
fig, ax = plt.subplots(figsize=(8, 3.6))
ax.plot(result.time / (2 * math.pi), (a - a[0]) / 1e3, lw=2, label="FMU, closed loop")
for key, label, style in (("rate_optimal", "plane held at k*", "--"),
                          ("rate_hanging", "hanging tether, same peak current", ":")):
    cumulative = np.cumsum([e[key] for e in law.log]) * seconds_per_sample
    ax.plot((tau + law.period) / (2 * math.pi), cumulative / 1e3, style, label=label)
ax.set_xlabel("orbits")
ax.set_ylabel("a − a0 [km]")
ax.set_title("deorbit at i = 60°, spin plane started at k* and left free", fontsize=10)
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()

# %%
# The long runs
# -------------
# ``scenarios/maneuver_deorbit.toml``, ``maneuver_reboost.toml``,
# ``maneuver_inclination.toml`` and ``maneuver_deorbit_held.toml`` (the spin plane held
# at ``k*`` by an LQR or an MPC that shares the peak bound with the thrust) are the same
# loop for 50 orbits; ``spintether maneuver closed-loop`` runs them and tabulates each
# against its prediction, ``spintether maneuver optimal --inclination 60 --element a``
# draws the map above and ``spintether maneuver table`` compares the three strategies
# from 0° to 90° inclination (:func:`~spintether_fmu.cosim.maneuvering.performance_table`).
