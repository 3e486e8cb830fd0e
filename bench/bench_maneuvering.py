"""Benchmark: orbital maneuvering with the spinning EDT (issue 18). The 50-orbit coupled
orbit-attitude run in Co-Simulation with the optimal-current law in the loop (goal: well
under 10 s), against SpinningTether's 50 orbits on its prescribed orbit (the cost of the
coupling and the controller); and optimal_spin_plane for one orbit (goal: under 1 s), its
vectorized quadrature over the orbit and the sphere against the same quadrature one normal
at a time."""

from __future__ import annotations

import math
import time

import numpy as np

from spintether_fmu.controllers.maneuver import SpinningManeuver
from spintether_fmu.cosim.maneuvering import optimal_spin_plane, sample_orbit, spin_plane_rates
from spintether_fmu.cosim.master import Master
from spintether_fmu.fmi import open_fmu
from spintether_fmu.spinning_orbit import normal_angles, spinning_orbit_parameters

from common import Row, best_time


def _coupled_run(orbits: int) -> float:
    p = spinning_orbit_parameters(inclination_deg=60.0, spin_rate=20.0)
    ctrl = SpinningManeuver(element="a", sign=-1.0, orbit=p)
    p["theta0"], p["beta0"] = normal_angles(ctrl.normal)
    with Master() as m:
        m.add_fmu("sat", "SpinningTetherOrbit", kind="CoSimulation",
                  parameters=dict(p, cs_tolerance=1e-8))
        meas, cmds = ctrl.wiring("sat")
        m.add_controller(ctrl, meas, cmds)
        t0 = time.perf_counter()
        m.run(stop_time=2 * math.pi * orbits, output_interval=2 * math.pi / 16,
              outputs=["sat.semi_major_axis"])
        return time.perf_counter() - t0


def _prescribed_run(orbits: int) -> float:
    with open_fmu("SpinningTether").instantiate("CoSimulation") as inst:
        inst.initialize(dict(eccentricity=0.0, inclination=math.radians(60.0),
                             semi_major_axis=7078137.0, spin_rate0=20.0, cs_tolerance=1e-8))
        t, h = 0.0, 2 * math.pi / 128
        t0 = time.perf_counter()
        for _ in range(128 * orbits):
            inst.do_step(t, h)
            t += h
        return time.perf_counter() - t0


def run(quick: bool = False) -> list[Row]:
    orbits = 10 if quick else 50
    coupled = min(_coupled_run(orbits) for _ in range(1 if quick else 2))
    prescribed = min(_prescribed_run(orbits) for _ in range(2))
    rows = [Row(f"SpinningTetherOrbit {orbits} orbits in CS with the deorbit law in the loop "
                f"vs SpinningTether {orbits} orbits (prescribed orbit, no controller)",
                coupled / prescribed, f"{coupled:.2f} s vs {prescribed:.2f} s (Omega = 20, "
                "128 controller samples per orbit, cs_tolerance 1e-8)",
                "50 orbits well under 10 s")]
    params = spinning_orbit_parameters(inclination_deg=60.0)
    optimal_spin_plane(params, "a")                         # imports, FMU extraction
    t_opt = best_time(lambda: optimal_spin_plane(params, "a"), repeat=3)
    orbit = sample_orbit(params)
    opt = optimal_spin_plane(orbit, "a")
    normals = np.stack(np.meshgrid(*[np.linspace(-1, 1, 20)] * 3), -1).reshape(-1, 3)
    normals = normals[np.linalg.norm(normals, axis=1) > 0.1]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    vector = best_time(lambda: spin_plane_rates(orbit, "a", normals), repeat=3)
    loop = best_time(lambda: [spin_plane_rates(orbit, "a", k) for k in normals[:400]],
                     repeat=1) * len(normals) / 400
    rows.append(Row("optimal_spin_plane, one orbit (FMU samples + 2 deg grid + L-BFGS-B) vs "
                    "the 1 s goal", 1.0 / t_opt, f"{t_opt * 1e3:.0f} ms; grid of "
                    f"{opt.grid_rates.size} normals x {len(orbit.tau)} samples", "< 1 s"))
    rows.append(Row("R_q over the sphere: one normal at a time vs vectorized (orbit x sphere)",
                    loop / vector, f"{len(normals)} normals: {loop * 1e3:.0f} ms vs "
                    f"{vector * 1e3:.1f} ms"))
    return rows


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run()))
