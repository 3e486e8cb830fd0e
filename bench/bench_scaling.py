"""Benchmark 7: how the cost grows with the work.

* Wall time against the length of the run (10, 100, 1000, 10^4 orbits; ``--quick``: up to
  1000) for each simulation path of the throughput benchmark (two-bar tether, its start and
  inclination with eps1 = 0.1, every path at tolerance 1e-10; at the throughput case's
  eps1 = 0.3 the bars begin to tumble after about 2000 orbits, the rates grow and the steps
  shrink without bound, so the work per orbit is not constant: 0.1 stays bounded, |x| <=
  0.43 rad and rad per unit time over 10^4 orbits): the FMU's Co-Simulation integrators
  in fmi2DoSteps of 100 orbits (one call takes at most 10^6 internal steps; a shorter run
  is one call),
  heyoka on the same equations, the master (Model Exchange, CVode), and SciPy (up to 100
  orbits: 10^4 would take hours). Reported: the exponent of a power-law fit over the runs of
  100 orbits and more (1 = linear; the shortest runs carry the fixed costs).
* A stability sweep (the Fig. 5 problem of benchmark 2: chains of 8 values of eps from 0 to
  0.6/sin i, continuation along each) against the number of points and the workers: one
  process, two worker processes, and a Dask LocalCluster of two workers; efficiency =
  speed-up / workers. The grid grows by its inclinations (8 … 64, spread over the same
  7.5°–75°), not by its eps values: a denser chain takes shorter continuation steps, and
  each point costs less (on 8 inclinations, 16 points took longer than 64), so more eps
  values would measure the continuation's step, not the sweep's scaling. Each size and
  backend is timed in turn over a few rounds and the least time kept (this machine's speed
  drifts between minutes).
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from spintether_fmu.cosim.tether_stability import PROSEDS
from spintether_fmu.cosim.sweep import sweep
from spintether_fmu.cosim.tether_stability import two_bar_problem

from bench_heyoka import CASES, FMUPath, HeyokaPath
from bench_stability import INCLINATIONS
from bench_throughput import run_master, run_scipy
from common import Row, alternated_best

TOLERANCE = 1e-10
EPS1 = 0.1          # a bounded motion over 10^4 orbits (see the module docstring)
ROUNDS = 3          # timing rounds, every run of a table in turn


def slope(work, seconds, smallest: float = 100) -> float:
    """Exponent p of seconds ~ work^p over the runs of at least ``smallest`` (over all the
    runs where fewer than two are that long)."""
    pts = [(o, s) for o, s in zip(work, seconds) if o >= smallest]
    if len(pts) < 2:
        pts = list(zip(work, seconds))
    if len(pts) < 2:
        return math.nan
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def length_rows(quick: bool) -> list[Row]:
    counts = (10, 100, 1000) if quick else (10, 100, 1000, 10_000)
    case = next(c for c in CASES if c.model == "TwoBarTether")
    case = dataclasses.replace(case, parameters=dict(case.parameters, eps1=EPS1))
    fmu = FMUPath(case)
    chunk = 2 * math.pi * 100                     # orbits per fmi2DoStep of the long runs
    paths = {"FMU CS taylor": (lambda stop: fmu.run("taylor", TOLERANCE, stop, chunk), counts),
             "FMU CS gbs": (lambda stop: fmu.run("gbs", TOLERANCE, stop, chunk), counts),
             "ME (CVode) via master": (
                 lambda stop: run_master("ModelExchange", TOLERANCE, stop, EPS1), counts[:3]),
             "scipy DOP853": (lambda stop: run_scipy(TOLERANCE, stop, EPS1), counts[:2])}
    try:
        hey = HeyokaPath(fmu)
        hey.run(TOLERANCE, 1.0)                            # JIT compilation
        paths["heyoka"] = (lambda stop: hey.run(TOLERANCE, stop), counts)
    except ImportError:
        print("bench_scaling: heyoka not installed, no heyoka row", file=sys.stderr)
    # every path and length timed in turn, least of ROUNDS (one-shot times drifted with the
    # machine: a fitted exponent of 0.88 on the same linear cost)
    runs = [(name, o) for name, (_, orbits) in paths.items() for o in orbits]
    least = dict(zip(runs, alternated_best(
        [lambda fn=paths[name][0], o=o: fn(2 * math.pi * o) for name, o in runs],
        repeat=2 if quick else ROUNDS, budget=0.0)))
    rows = []
    for name, (fn, orbits) in paths.items():
        seconds = [least[(name, o)] for o in orbits]
        p = slope(orbits, seconds)
        per = ", ".join(f"{o}: {s * 1e3:.4g} ms" for o, s in zip(orbits, seconds))
        fitted = [o for o in orbits if o >= 100]
        first = fitted[0] if len(fitted) > 1 else orbits[0]
        per += (f" (p fitted over {first}-{orbits[-1]} orbits; least of "
                f"{2 if quick else ROUNDS} rounds in turn)")
        rows.append(Row(f"two-bar run length (eps1 {EPS1:g}): wall time ~ orbits^p, {name} (tol "
                        f"{TOLERANCE:g})", p, f"{per}; {seconds[-1] / orbits[-1] * 1e3:.3g} "
                        f"ms/orbit at {orbits[-1]} orbits", goal="p = 1.0 (linear)"))
    fmu.close()
    return rows


EPS_PER_CHAIN = 8


def grid_seconds(n_inclinations: int, **backend) -> float:
    """Wall time of the sweep over ``n_inclinations`` chains (7.5° … 75°, geometric) of
    ``EPS_PER_CHAIN`` values of eps each."""
    chains = [[{"inclination": math.radians(d), "eps1": float(e)}
               for e in np.linspace(0.0, 0.6 / math.sin(math.radians(d)), EPS_PER_CHAIN)]
              for d in np.geomspace(INCLINATIONS[0], INCLINATIONS[-1], n_inclinations)]
    return sweep(two_bar_problem(PROSEDS, labels=False), chains, **backend).wall_seconds


def sweep_rows(quick: bool) -> list[Row]:
    sizes = (8, 16) if quick else (8, 16, 32, 64)
    rounds = 2 if quick else 5
    n = sizes[-1]
    backends: dict[str, dict] = {"serial": dict(workers=0), "local": dict(workers=2)}
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print("bench_scaling: dask.distributed not installed, no Dask row (pip install "
              "'spintether-fmu[dask]')", file=sys.stderr)
        cluster = client = None
    else:
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        backends["dask"] = dict(scheduler=client)
    try:
        for kw in backends.values():                # imports and FMU builds, untimed
            grid_seconds(2, **kw)
        # in turn: a drift of the machine's speed reaches every size and backend alike
        runs = [("serial", m) for m in sizes] + [(b, n) for b in backends if b != "serial"]
        least = dict(zip(runs, alternated_best(
            [lambda b=b, m=m: grid_seconds(m, **backends[b]) for b, m in runs],
            repeat=rounds, budget=0.0)))
        serial = {m: least[("serial", m)] for m in sizes}
        best = {b: least[(b, n)] for b in backends if b != "serial"}
    finally:
        if client is not None:
            client.close()
            cluster.close()
    points = {m: m * EPS_PER_CHAIN for m in sizes}
    per = ", ".join(f"{points[m]}: {serial[m]:.2f} s" for m in sizes)
    rows = [Row("stability sweep: time ~ points^p, 1 process", slope(
        [points[m] for m in sizes], [serial[m] for m in sizes], smallest=0),
        f"{per} ({serial[n] / points[n] * 1e3:.1f} ms/point; chains of {EPS_PER_CHAIN} eps "
        f"values, least of {rounds} rounds)", goal="p = 1.0 (linear)")]
    labels = {"local": "2 worker processes", "dask": "Dask LocalCluster (2 workers)"}
    for name, label in labels.items():
        if name in best:
            rows.append(Row(f"stability sweep {points[n]} points: 1 process / {label}",
                            serial[n] / best[name], f"1 process {serial[n]:.2f} s, {label} "
                            f"{best[name]:.2f} s: efficiency {serial[n] / best[name] / 2:.0%} "
                            f"(timed in turn, least of {rounds} rounds)", goal=">= 1.7x"))
    return rows


def run(quick: bool = False) -> list[Row]:
    return length_rows(quick) + sweep_rows(quick)


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run(quick="--quick" in sys.argv)))
