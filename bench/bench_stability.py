"""Benchmark 2: periodic orbit + monodromy + Floquet multipliers of the two-bar tether
(ProSEDS, 8 states), one point and the paper's Fig. 5 grid (8 inclinations x 61 values of
eps with continuation), on 1 process and on 2 worker processes."""

from __future__ import annotations

import math
import time

import numpy as np

from spintether_fmu.cosim.sweep import sweep
from spintether_fmu.cosim.tether_stability import (PROSEDS, TWO_BAR_ORDER, TWO_BAR_STEP,
                                                   two_bar_problem)

from common import Row, alternated_best

INCLINATIONS = (7.5, 10, 15, 20, 30, 45, 60, 75)


#: how the shooting runs were set up before fixed-order steps (cs_fixed_step) existed:
#: GBS with adaptive order, steps capped at π/100, cs_tolerance 1e-12, difference step 1e-5
PREVIOUS = {"tolerance": 1e-12, "fd_step": 1e-5, "cap": math.pi / 100}


def one_point(scheme: str = "central", repeat: int = 10, runs: str = "default"
              ) -> tuple[float, int, float]:
    """Best of ``repeat`` timings of one continuation point (ProSEDS, i = 45°, ε1 = 0.3,
    seeded like a point inside a chain by its predecessors 0.285, 0.29 and 0.295), its
    number of FMU runs and det M − 1. ``runs``: "default" (fixed steps), "adaptive"
    (the FMU's adaptive steps at cs_tolerance 1e-12) or "previous" (PREVIOUS)."""
    parameters = dict(PROSEDS)
    if runs == "previous":
        parameters["cs_max_step"] = PREVIOUS["cap"]
    problem = two_bar_problem(parameters, labels=False, scheme=scheme)
    if runs in ("adaptive", "previous"):
        problem.fixed_step, problem.order, problem.tolerance = None, None, 1e-12
    if runs == "previous":
        problem.fd_step = PREVIOUS["fd_step"]
    i45 = math.radians(45)
    seed = None                                         # warm instance + seed
    for eps in (0.285, 0.29, 0.295):
        _, seed = problem({"inclination": i45, "eps1": eps}, seed)
    best, count = math.inf, 0
    for _ in range(repeat):
        t0 = time.perf_counter()
        rec, _ = problem({"inclination": i45, "eps1": 0.3}, seed)
        best = min(best, time.perf_counter() - t0)
        count = rec["runs"]
    return best, count, rec["determinant"] - 1.0


def grid(n_eps: int, workers: int) -> float:
    # the paper's range: eps sin i from 0 to 0.6 along each inclination
    chains = [[{"inclination": math.radians(d), "eps1": float(e)}
               for e in np.linspace(0.0, 0.6 / math.sin(math.radians(d)), n_eps)]
              for d in INCLINATIONS]
    return sweep(two_bar_problem(PROSEDS, labels=False), chains, workers=workers).wall_seconds


def run(quick: bool = False) -> list[Row]:
    central, runs_c, det_c = one_point()
    previous, runs_p, det_p = one_point(runs="previous")
    adaptive, runs_a, det_a = one_point(runs="adaptive")
    forward, runs_f, det_f = one_point("forward")
    n_eps = 16 if quick else 61
    # in turn, least of 3 rounds: one-shot times drifted with the machine
    serial, parallel = alternated_best([lambda: grid(n_eps, 0), lambda: grid(n_eps, 2)],
                                       repeat=2 if quick else 3, budget=0.0)
    points = len(INCLINATIONS) * n_eps
    default = (f"default (fixed steps pi/{math.pi / TWO_BAR_STEP:.0f}, GBS order "
               f"{TWO_BAR_ORDER}, central differences) {central * 1e3:.1f} ms ({runs_c} runs, "
               f"det M - 1 = {det_c:.0e})")
    return [
        Row("one two-bar point: previous setup (adaptive-order GBS, steps capped at pi/100) "
            "vs default", previous / central,
            f"{default}; previous {previous * 1e3:.1f} ms ({runs_p} runs, det M - 1 = "
            f"{det_p:.0e})", goal="<= 10 ms per point"),
        Row("one two-bar point: adaptive steps (cs_tolerance 1e-12) vs default",
            adaptive / central, f"adaptive {adaptive * 1e3:.1f} ms ({runs_a} runs, "
            f"det M - 1 = {det_a:.0e}: step-size decisions in the differences)"),
        Row("one two-bar point: default vs forward differences", central / forward,
            f"forward {forward * 1e3:.1f} ms ({runs_f} runs, det M - 1 = {det_f:.0e})"),
        Row(f"Fig. 5 grid ({len(INCLINATIONS)} x {n_eps}, continuation): 1 process vs 2 "
            "workers", serial / parallel,
            f"1 process {serial:.2f} s ({serial / points * 1e3:.1f} ms/point), 2 workers "
            f"{parallel:.2f} s (timed in turn, least of {2 if quick else 3} rounds)",
            goal=">= 1.7x; grid <= 10 s"),
    ]


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run(quick=True)))
