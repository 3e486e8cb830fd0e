"""Benchmark 6: one orbit of the reference TetheredFormation (7121 s, pre-tensioned start)
in Co-Simulation, DOPRI5 against the symplectic splitting (cs_integrator = 3), at equal
accuracy: the spin-axis direction within 1e-8 rad of a converged run after the orbit and
the energy change (the `energy` output, exactly conserved without damping) at most 1e-6 J.
The same on the default start (tethers at their rest lengths, slack/taut switching every
few tens of milliseconds) with the axis bound alone: across the kinks neither integrator
holds the energy to 1e-6 J at a practical cost; the converged run there is DOPRI5 at
cs_tolerance 1e-12 (1e-11 with --quick).

Each integrator runs at the loosest tolerance that meets both (best of 3 wall times); the
run is 10 communication steps of 712.1 s (one fmi2DoStep may take at most 10^6 internal
steps). The converged run: the splitting with steps of 2.5 ms (5 ms with --quick), which
agrees with DOPRI5 at cs_tolerance 1e-10 to 1e-14 rad.
"""

from __future__ import annotations

import math
import time

import numpy as np

import spintether_fmu
from spintether_fmu.fmi import FMIError, open_fmu

from common import Row

ORBIT = 7121.0
CHUNKS = 10
AXIS_TARGET, ENERGY_TARGET = 1e-8, 1e-6
PRETENSIONED, UNSTRETCHED = {"pretension_fraction": 1.0}, {"pretension_fraction": 0.0}
INTEGRATORS = {"DOPRI5": (0, [1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]),
               "splitting": (3, [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11])}


class Formation:
    def __init__(self, parameters: dict):
        self.parameters = parameters
        self.inst = open_fmu(spintether_fmu.fmu_path("TetheredFormation")).instantiate(
            "CoSimulation")

    def run(self, integrator: int, tol: float, fixed: float = 0.0):
        """(wall seconds, axis at the end, energy change) of one orbit."""
        inst = self.inst
        inst.reset()
        inst.initialize(dict(self.parameters, cs_integrator=integrator, cs_tolerance=tol,
                             cs_fixed_step=fixed), 0.0, ORBIT)
        e0 = inst.get("energy")
        t0 = time.perf_counter()
        for k in range(CHUNKS):
            inst.do_step(k * ORBIT / CHUNKS, ORBIT / CHUNKS)
        seconds = time.perf_counter() - t0
        return seconds, inst.get(["axis_1", "axis_2", "axis_3"]), inst.get("energy") - e0


def angle(a, b) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(a, b))), float(np.dot(a, b)))


def cheapest(f: Formation, ref: np.ndarray, energy_target: float | None) -> dict:
    """Per integrator: (best-of-3 seconds, tol, axis error, energy change) at the loosest
    tolerance meeting the bounds, or (nan, ...) of the run with the least energy error."""
    found = {}
    for name, (code, tolerances) in INTEGRATORS.items():
        best = None
        for tol in tolerances:
            try:
                seconds, axis, de = f.run(code, tol)
            except FMIError:
                continue
            err = angle(axis, ref)
            if err <= AXIS_TARGET and (energy_target is None or abs(de) <= energy_target):
                seconds = min(seconds, *(f.run(code, tol)[0] for _ in range(2)))
                found[name] = (seconds, tol, err, de)
                break
            if best is None or abs(de) < abs(best[3]):
                best = (seconds, tol, err, de)
        if name not in found:
            found[name] = (math.nan,) + best[1:]
    return found


def _text(found: dict, name: str) -> str:
    s, tol, err, de = found[name]
    head = f"{s:.2f} s" if s == s else "not reached"
    return f"{name} {head} (cs_tolerance {tol:g}: axis {err:.1e} rad, energy {de:+.1e} J)"


def _ratio(found: dict) -> float:
    split, dopri = found["splitting"][0], found["DOPRI5"][0]
    return dopri / split if dopri == dopri and split == split else math.nan


def run(quick: bool = False) -> list[Row]:
    f = Formation(PRETENSIONED)
    _, ref, _ = f.run(3, 1e-8, fixed=0.005 if quick else 0.0025)
    found = cheapest(f, ref, ENERGY_TARGET)
    split, dopri = found["splitting"][0], found["DOPRI5"][0]
    note = "" if dopri == dopri else (
        "; DOPRI5 meets the energy bound at no tolerance (rounding of ~10^6 steps: at 1e-10 "
        "and tighter the energy error grows again)")
    rows = [
        Row("formation, one orbit at equal accuracy: DOPRI5 / splitting", _ratio(found),
            f"{_text(found, 'DOPRI5')}; {_text(found, 'splitting')}{note}", goal=">= 10x"),
        Row("formation, one orbit with the splitting: 1 s / wall time", 1.0 / split,
            f"{split:.2f} s per orbit (axis within {AXIS_TARGET:g} rad, energy within "
            f"{ENERGY_TARGET:g} J)", goal="<= 1 s per orbit (>= 1.0x)"),
    ]
    f = Formation(UNSTRETCHED)
    _, ref, _ = f.run(0, 1e-11 if quick else 1e-12)
    found = cheapest(f, ref, None)
    split = found["splitting"][0]
    rows += [
        Row("formation, default start (slack/taut switching), one orbit at equal axis "
            "accuracy: DOPRI5 / splitting", _ratio(found),
            f"{_text(found, 'DOPRI5')}; {_text(found, 'splitting')}"),
        Row("formation, default start, one orbit with the splitting: 1 s / wall time",
            1.0 / split, f"{split:.2f} s per orbit (axis within {AXIS_TARGET:g} rad; the "
            "energy is not held to 1e-6 J across the kinks)", goal="<= 1 s per orbit"),
    ]
    return rows


if __name__ == "__main__":
    import sys

    from common import machine, table

    print(machine())
    print(table(run(quick="--quick" in sys.argv)))
