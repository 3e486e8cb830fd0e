"""Issue 9: long Co-Simulation runs of every model stay finite and keep their first
integrals within the stated drift.

Each model runs with its FMU-internal integrator (Co-Simulation, one fmi2DoStep per orbit
or per 1/120 orbit for the formation) from a non-trivial start where a quantity is
conserved:

| model | conserved | conditions | stated drift (source) |
|---|---|---|---|
| TwoBarTether, OneBarTether | `jacobi` | eps = 0, no damping | < 1e-7 per 100 orbits (as the spinning models; READMEs: conserved at eps = 0) |
| SpinningTether | `jacobi` | e = 0, no current | < 1e-7 over 100 orbits (README, tests/test_spinning_tether.py) |
| SpinPlaneAveraged | `jacobi` | e = 0, no current | < 1e-7 over 100 orbits (README, tests/test_spin_plane_averaged.py) |
| SpinningTetherOrbit | `specific_energy` | no current, J2 on, e = 0.01 | < 1e-4 J/kg per orbit (3.6e-12 of it; README) |
| TetheredFormation | `energy`, `angular_momentum_1..3` | damping 0, pre-tensioned LP start | < 1e-8 of the spin's over 60 orbits (README, tests/test_formation.py) |

A non-symplectic integrator's error grows with the run, so the stated drift is scaled
linearly with the number of orbits. A model without an entry here still runs: its default
experiment repeated, every output finite.

The default suite runs 1000 orbits (the formation is left to its own 6-orbit test); the
10^4-orbit runs are marked slow. ``python tests/test_reliability_longrun.py --orbits 10000``
prints the drift table with the wall times.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import spintether_fmu  # noqa: E402
from spintether_fmu.fmi import ExtractedFMU  # noqa: E402

DEG = math.pi / 180


@dataclass
class LongRun:
    parameters: dict
    conserved: list[str]
    drift_per_orbit: float | None      # None: relative to the spin (formation)
    tolerance: float = 1e-10
    steps_per_orbit: int = 1


LONG_RUNS = {
    "TwoBarTether": LongRun(dict(theta1=0.3, phi1=0.2, theta2=0.25, phi2=0.15), ["jacobi"],
                            1e-9),
    "OneBarTether": LongRun(dict(theta=0.3, phi=0.2), ["jacobi"], 1e-9),
    "SpinningTether": LongRun(dict(eccentricity=0.0, theta0=40 * DEG, beta0=70 * DEG,
                                   phi0=1.0, spin_rate0=5.0), ["jacobi"], 1e-9),
    "SpinPlaneAveraged": LongRun(dict(eccentricity=0.0, theta0=40 * DEG, beta0=70 * DEG,
                                      spin_rate0=5.0), ["jacobi"], 1e-9),
    "SpinningTetherOrbit": LongRun(dict(j2=1.08263e-3, eccentricity0=0.01, spin_rate0=5.0),
                                   ["specific_energy"], 1e-4),
    "TetheredFormation": LongRun(dict(pretension_fraction=1.0), ["energy", "angular_momentum_1",
                                                                 "angular_momentum_2",
                                                                 "angular_momentum_3"],
                                 None, tolerance=1e-8, steps_per_orbit=120),
}
DEFAULT_ORBITS = 1000
SLOW_ORBITS = 10_000
FORMATION_SLOW_ORBITS = 100     # ~3 s per orbit: 10^4 orbits would take 8 h


@dataclass
class LongRunResult:
    model: str
    orbits: int
    seconds: float
    finite: bool
    drift: dict[str, float] = field(default_factory=dict)
    bound: dict[str, float] = field(default_factory=dict)
    initial: dict[str, float] = field(default_factory=dict)


def _orbit_period(model: str, inst) -> float:
    if model == "TetheredFormation":
        return 2 * math.pi / inst.get("orbit_rate")
    if model in LONG_RUNS:
        return 2 * math.pi          # argument of latitude, true anomaly or tau = omega_O t
    md = inst.fmu.model_description
    exp = md.defaultExperiment
    return float(exp.stopTime) if exp is not None and exp.stopTime else 1.0


def long_run(model: str, orbits: int) -> LongRunResult:
    """Run ``orbits`` orbits in Co-Simulation; drift = max |q(t_k) - q(0)| at the
    communication points."""
    spec = LONG_RUNS.get(model, LongRun({}, [], None))
    fmu = ExtractedFMU(spintether_fmu.fmu_path(model))
    md = fmu.model_description
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    states = [d.variable.derivative.name for d in md.derivatives]
    watched = list(dict.fromkeys(states + outputs))
    try:
        with fmu.instantiate("CoSimulation") as inst:
            inst.initialize(parameters={**spec.parameters, "cs_tolerance": spec.tolerance})
            period = _orbit_period(model, inst)
            h = period / spec.steps_per_orbit
            read = inst.real_reader(watched)
            index = [watched.index(q) for q in spec.conserved]
            q0 = read()[index].copy()
            worst = np.zeros(len(index))
            finite = True
            t = 0.0
            t0 = time.perf_counter()
            for k in range(orbits * spec.steps_per_orbit):
                inst.do_step(t, h)
                t = (k + 1) * h
                values = read()
                finite &= bool(np.all(np.isfinite(values)))
                worst = np.maximum(worst, np.abs(values[index] - q0))
            seconds = time.perf_counter() - t0
            if spec.drift_per_orbit is not None:
                bounds = [spec.drift_per_orbit * orbits] * len(index)
            else:   # formation: 1e-8 of the spin's energy / momentum per 60 orbits
                i_a, nu = inst.get("inertia_axial"), inst.get("spin_rate")
                scale = {"energy": 0.5 * i_a * nu**2}
                bounds = [1e-8 * orbits / 60 * scale.get(q, i_a * abs(nu))
                          for q in spec.conserved]
    finally:
        fmu.close()
    return LongRunResult(model, orbits, seconds, finite, dict(zip(spec.conserved, worst)),
                         dict(zip(spec.conserved, bounds)), dict(zip(spec.conserved, q0)))


def _check(r: LongRunResult) -> None:
    assert r.finite, f"{r.model}: a non-finite state or output within {r.orbits} orbits"
    for q, d in r.drift.items():
        assert d <= r.bound[q], f"{r.model}: {q} drifted {d:.3g} > {r.bound[q]:.3g}"


@pytest.mark.long
@pytest.mark.parametrize("model", [m for m in spintether_fmu.models() if m != "TetheredFormation"])
def test_thousand_orbits_stay_finite_and_conserve(model):
    """10^3 orbits in Co-Simulation: every state and output finite, the first integral
    within the stated drift (scaled to 10^3 orbits)."""
    _check(long_run(model, DEFAULT_ORBITS))


@pytest.mark.slow
@pytest.mark.parametrize("model", spintether_fmu.models())
def test_ten_thousand_orbits_stay_finite_and_conserve(model):
    """10^4 orbits (the formation: 100) in Co-Simulation: finite, within the stated drift."""
    orbits = FORMATION_SLOW_ORBITS if model == "TetheredFormation" else SLOW_ORBITS
    result = long_run(model, orbits)
    print(_table([result]))
    _check(result)


def _table(results: list[LongRunResult]) -> str:
    lines = ["| model | orbits | wall s | s/orbit | quantity | initial | max drift | bound |",
             "|---|---|---|---|---|---|---|---|"]
    for r in results:
        for q in r.drift or {"(none)": 0.0}:
            lines.append(f"| {r.model} | {r.orbits} | {r.seconds:.1f} | "
                         f"{r.seconds / r.orbits:.2e} | {q} | {r.initial.get(q, float('nan')):.6g} | "
                         f"{r.drift.get(q, 0.0):.2e} | {r.bound.get(q, float('nan')):.1e} |")
    return "\n".join(lines)


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="Long Co-Simulation runs: drift table")
    parser.add_argument("--orbits", type=int, default=SLOW_ORBITS)
    parser.add_argument("--formation-orbits", type=int, default=FORMATION_SLOW_ORBITS)
    parser.add_argument("--models", nargs="*", default=None)
    args = parser.parse_args()
    results = []
    for m in args.models or spintether_fmu.models():
        n = args.formation_orbits if m == "TetheredFormation" else args.orbits
        results.append(long_run(m, n))
        print(_table(results[-1:]).splitlines()[-1], flush=True)
    print(_table(results))
