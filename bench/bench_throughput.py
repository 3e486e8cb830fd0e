"""Benchmark 1: simulation throughput, two-bar tether, 100 orbits, at equal accuracy.

Paths compared (each at the loosest tolerance whose end state is within ``target`` of a
reference computed at tolerance 1e-13):
  * our Co-Simulation step (FMU-internal integrator, GBS extrapolation) through the master,
  * our Model Exchange path through the master (CVode, FMU Jacobian),
  * ``fmpy.simulate_fmu`` (CVode),
  * the baseline a researcher would write: ``scipy.integrate.solve_ivp`` (DOP853) on the
    numpy right-hand side generated from the same derivation (fmu_src/two_bar/reference_rhs.py).
"""

from __future__ import annotations

import importlib.util
import math
import time

import fmpy
import numpy as np
from scipy.integrate import solve_ivp

import spintether_fmu
from spintether_fmu.cosim.master import Master

from common import Row

ORBITS = 100
PARAMS = {"inclination": math.radians(20.0)}
EPS1 = 0.3
X0 = {"theta1": -0.05, "phi1": 0.02, "theta2": 0.03, "phi2": -0.01}
STATES = ["theta1", "phi1", "theta2", "phi2", "theta1_rate", "phi1_rate", "theta2_rate",
          "phi2_rate"]


def _reference_rhs():
    path = spintether_fmu.model_folder("TwoBarTether") / "reference_rhs.py"
    spec = importlib.util.spec_from_file_location("two_bar_reference_rhs", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.rhs


def _x0():
    return np.array([X0.get(n, 0.0) for n in STATES])


_MASTERS: dict[str, Master] = {}


def run_master(kind: str, tol: float, stop: float, eps1: float = EPS1) -> np.ndarray:
    """One run through the master; the FMU is extracted and instantiated once per path
    and reused (reset) across runs, as a user running many simulations would."""
    m = _MASTERS.get((kind, eps1))
    if m is None:
        m = _MASTERS[kind, eps1] = Master()
        m.add_fmu("t", "TwoBarTether", kind=kind, parameters=dict(PARAMS, **X0),
                  solver="adams")
        m.add_controller(lambda t, y: {"eps1": eps1}, [], ["t.eps1"], period=stop)
    node = m.nodes["t"]
    if kind == "CoSimulation":
        node.parameters["cs_tolerance"] = tol
    r = m.run(stop_time=stop, output_interval=stop / ORBITS, rtol=tol,
              outputs=[f"t.{s}" for s in STATES])
    return np.array([r.final(f"t.{s}") for s in STATES])


_UNZIPPED: list = []


def run_fmpy(tol: float, stop: float) -> np.ndarray:
    """fmpy.simulate_fmu on an FMU extracted once (as FMPy users do for repeated runs)."""
    if not _UNZIPPED:
        _UNZIPPED.append(fmpy.extract(str(spintether_fmu.fmu_path("TwoBarTether"))))
    inputs = np.array([(0.0, EPS1, 0.0), (stop, EPS1, 0.0)],
                      dtype=[("time", float), ("eps1", float), ("eps2", float)])
    r = fmpy.simulate_fmu(_UNZIPPED[0], fmi_type="ModelExchange", stop_time=stop,
                          relative_tolerance=tol,
                          output_interval=stop / ORBITS, input=inputs,
                          start_values=dict(PARAMS, **X0), output=STATES)
    return np.array([r[s][-1] for s in STATES])


def run_scipy(tol: float, stop: float, eps1: float = EPS1) -> np.ndarray:
    rhs = _reference_rhs()
    sol = solve_ivp(lambda nu, x: rhs(nu, x, eps1=eps1, **PARAMS), (0.0, stop), _x0(),
                    method="DOP853", rtol=tol, atol=tol * 1e-2)
    return sol.y[:, -1]


def _timed(fn, *args):
    t0 = time.perf_counter()
    out = fn(*args)
    return time.perf_counter() - t0, out


def run(quick: bool = False, target: float = 1e-6) -> list[Row]:
    orbits = 20 if quick else ORBITS
    stop = 2 * math.pi * orbits
    reference = run_master("CoSimulation", 1e-13, stop)
    run_master("ModelExchange", 1e-6, stop)          # warm up both paths
    paths = {
        "CS (FMU-internal GBS extrapolation) via master": lambda tol: run_master("CoSimulation", tol, stop),
        "ME (CVode Adams, FMU Jacobian) via master": lambda tol: run_master("ModelExchange", tol, stop),
        "fmpy.simulate_fmu (CVode)": lambda tol: run_fmpy(tol, stop),
        "scipy solve_ivp DOP853, numpy RHS": lambda tol: run_scipy(tol, stop),
    }
    results = {}
    for name, fn in paths.items():
        err = math.nan
        for tol in (1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
            try:
                seconds, x = _timed(fn, tol)
            except Exception:          # e.g. a solver's step limit at a loose tolerance
                continue
            err = float(np.max(np.abs(x - reference)))
            if err <= target:
                seconds = min(seconds, _timed(fn, tol)[0])     # best of two
                results[name] = (seconds, tol, err)
                break
        else:
            results[name] = (math.nan, math.nan, err)
    base = results["scipy solve_ivp DOP853, numpy RHS"][0]
    rows = []
    for name, (seconds, tol, err) in results.items():
        if seconds == seconds:
            detail = f"{seconds * 1e3:.1f} ms at tol {tol:g}, end-state error {err:.1e}"
            detail += f" (scipy {base * 1e3:.0f} ms)" if base == base else \
                " (scipy did not reach the target: no ratio)"
        else:
            detail = (f"did not reach the end-state error {target:g} at any tolerance "
                      f"1e-5..1e-12 (last {err:.1e}; tighter runs stop at the solver's "
                      "step limit)")
        rows.append(Row(f"two-bar {orbits} orbits: {name} vs scipy solve_ivp",
                        base / seconds if seconds == seconds else math.nan, detail,
                        goal=">= 50x (best path)" if name.startswith("CS") else ""))
    return rows


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run()))
