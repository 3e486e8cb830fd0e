"""Benchmark: TetheredFormation's default case in Model Exchange against Co-Simulation
(issue 16: "one orbit in ME in <= 30 s"). The same horizon in CVode-based importers
(``fmpy.simulate_fmu`` and the tests' CVode importer, both with Python right-hand sides;
rtol 1e-6, output interval 1 s) and in the FMU's own integrator (cs_tolerance 1e-10): the
ratio ME / CS CPU time. One orbit (7121 s) in full, 600 s with --quick; the ME/CS ratio
carries over from the quick horizon to the orbit."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import fmpy

import spintether_fmu

from common import Row

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def run(quick: bool = False) -> list[Row]:
    from importers.cvode_me import simulate_me

    fmu = str(spintether_fmu.fmu_path("TetheredFormation"))
    stop = 600.0 if quick else 7121.0
    out = ["axis_1"]
    cs = _cpu(lambda: fmpy.simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop,
                                        output_interval=stop / 10, output=out,
                                        start_values={"cs_tolerance": 1e-10}))
    fmu3 = str(spintether_fmu.fmu_path("TetheredFormation", fmi_version=3))
    via_fmpy = {path: _cpu(lambda: fmpy.simulate_fmu(
        path, fmi_type="ModelExchange", stop_time=stop, output_interval=1.0,
        relative_tolerance=1e-6, output=out, record_events=False)) for path in (fmu, fmu3)}
    run_ = simulate_me(fmu, stop, stop / 10, out, rtol=1e-6)
    detail = (f"TetheredFormation default case, {stop:g} s; CS {cs:.1f} s CPU, "
              f"{run_.counters['steps']} CVode steps, {run_.counters['rhs']} right-hand "
              f"sides, {run_.counters['jacobians']} difference-quotient Jacobians")
    return [Row(f"ME in fmpy.simulate_fmu (FMI {v}) / CS", via_fmpy[path] / cs,
                f"{detail}; ME {via_fmpy[path]:.1f} s", "one orbit <= 30 s")
            for v, path in ((2, fmu), (3, fmu3))] + [
            Row("ME in the tests' CVode importer / CS", run_.cpu_seconds / cs,
                f"{detail}; ME {run_.cpu_seconds:.1f} s", "one orbit <= 30 s")]


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run(quick="--quick" in sys.argv)))
