"""Step-size/tolerance convergence study of the thesis's four tethered-formation cases.

The thesis (L3143-3417) judged "departure from the initial position" by eye: reference
stable ~60 orbits, spin -3 departs after the 2nd orbit, m_s/m_e = 3 after the 5th,
L/D = 9 after ~68. Here each case is run with the FMU's error-controlled Co-Simulation
integrator at several tolerances, from the thesis's initial state (rigid rotation at the
Likins-Pringle equilibrium, tethers at their unstretched lengths) and, for comparison,
from the pre-tensioned state (no initial axial oscillation). Nothing is tuned to the
thesis's orbit counts.

Departure criterion (numeric): the spin axis (e1 -> e2) more than DEPARTURE_DEG from the
Likins-Pringle axis. Reported per run: the departure orbit (or "none"), the largest angle
from the LP axis, the largest number of slack tethers and the fraction of samples with any
slack tether, the energy change, and the run time. Convergence: the largest difference of
the spin axis between successive tolerances.

    python scripts/formation_convergence.py                  # full study (~1.5 h, 2 cores)
    python scripts/formation_convergence.py --orbits 2 --tolerances 1e-7 1e-8   # quick
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from spintether_fmu import formation as fm  # noqa: E402
from spintether_fmu import fmu_path  # noqa: E402

DEPARTURE_DEG = 1.0
OUTPUTS = ["lp_axis_error", "axis_1", "axis_2", "axis_3", "energy", "n_slack",
           "tension_s1_s2", "tension_e1_s2"]


def run(case: str, pretension: float, tolerance: float, orbits: float,
        fmu: str | None = None) -> dict:
    params = dict(fm.THESIS_CASES[case], pretension_fraction=pretension)
    period = 2.0 * math.pi / fm.orbit_rate(8.0e6)
    limit = math.radians(DEPARTURE_DEG)
    departed = []

    def stop(row):        # one orbit past the departure is enough to see it
        if row["lp_axis_error"] > limit and not departed:
            departed.append(row["time"])
        return bool(departed) and row["time"] > departed[0] + period

    r = fm.simulate(params, orbits * period, period / 120.0, OUTPUTS, tolerance, stop, fmu)
    axis = np.stack([r["axis_1"], r["axis_2"], r["axis_3"]], axis=1)
    return dict(case=case, pretension=pretension, tolerance=tolerance,
                time=r["time"].tolist(), axis=axis.tolist(),
                departure_orbit=departed[0] / period if departed else None,
                max_lp_deg=float(np.degrees(r["lp_axis_error"].max())),
                max_slack=int(r["n_slack"].max()),
                slack_fraction=float(np.mean(r["n_slack"] > 0)),
                energy_change=float(r["energy"][-1] - r["energy"][0]),
                min_tension=float(min(r["tension_s1_s2"].min(), r["tension_e1_s2"].min())),
                orbits=float(r["time"][-1] / period), cpu_seconds=r["cpu_seconds"])


def _run(args):
    return run(*args)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orbits", type=float, default=70.0)
    parser.add_argument("--tolerances", type=float, nargs="+",
                        default=[1e-7, 1e-8, 1e-9, 1e-10])
    parser.add_argument("--pretensioned-tolerance", type=float, default=1e-8,
                        help="tolerance of the pre-tensioned runs (one per case)")
    parser.add_argument("--cases", nargs="+", default=list(fm.THESIS_CASES),
                        choices=list(fm.THESIS_CASES))
    parser.add_argument("--no-pretensioned", action="store_true",
                        help="skip the pre-tensioned runs")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--json", help="write all runs to this file")
    parser.add_argument("--fmu", help="use this built FMU (default: build from fmu_src/)")
    args = parser.parse_args(argv)

    fmu = args.fmu or str(fmu_path("TetheredFormation"))
    jobs = [(case, 0.0, tol, args.orbits, fmu) for tol in args.tolerances
            for case in args.cases]
    if not args.no_pretensioned:
        jobs += [(case, 1.0, args.pretensioned_tolerance, args.orbits, fmu)
                 for case in args.cases]
    start = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        runs = list(pool.map(_run, jobs))
    print(f"# {len(runs)} runs, {args.orbits:g} orbits each, departure = axis more than "
          f"{DEPARTURE_DEG:g} deg from the LP axis; wall time "
          f"{time.perf_counter() - start:.0f} s")
    print(f"{'case':<12} {'initial':<11} {'tol':>6} {'departs':>8} {'max LP err':>11} "
          f"{'slack':>5} {'slack t':>7} {'dE (J)':>10} {'orbits':>6} {'run (s)':>7}")
    for r in runs:
        dep = "none" if r["departure_orbit"] is None else f"{r['departure_orbit']:.1f}"
        initial = "pretension" if r["pretension"] else "unstretched"
        print(f"{r['case']:<12} {initial:<11} {r['tolerance']:6.0e} {dep:>8} "
              f"{r['max_lp_deg']:9.2e} d {r['max_slack']:5d} {r['slack_fraction']:7.1%} "
              f"{r['energy_change']:10.2e} {r['orbits']:6.1f} {r['cpu_seconds']:7.0f}")
    print("# convergence: largest spin-axis difference (rad) between successive tolerances,"
          " over the common time span")
    for case in args.cases:
        series = [r for r in runs if r["case"] == case and not r["pretension"]]
        for a, b in zip(series, series[1:]):
            n = min(len(a["axis"]), len(b["axis"]))
            d = np.abs(np.array(a["axis"][:n]) - np.array(b["axis"][:n])).max()
            print(f"{case:<12} {a['tolerance']:.0e} vs {b['tolerance']:.0e}: {d:.2e}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(runs, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
