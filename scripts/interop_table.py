"""The interop table: every registered model's FMU (FMI 2.0 and 3.0) in every tool the
tests use (FMPy, libcosim, Ecos, the independent CVode Model Exchange importer): does it
load, does it run the test horizon, how far from the reference, in how many CPU seconds.

    .venv/bin/python scripts/interop_table.py [MODEL ...]

The reference of a model is the FMU's own integrator at cs_tolerance 1e-12 (FMPy,
Co-Simulation, FMI 2.0); "agreement" is the largest state difference over the run's
communication points in units of (|x| + nominal). Co-Simulation runs use steps of 1/16
(whole nanoseconds for libcosim) at cs_tolerance 1e-10, Model Exchange runs rtol 1e-10.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import fmpy  # noqa: E402

import spintether_fmu  # noqa: E402
from fmu_cases import declaration, horizon  # noqa: E402
from importers.cvode_me import simulate_me  # noqa: E402
from importers.engines import run_ecos, run_fmpy, run_libcosim  # noqa: E402
from interop_cases import STEP, fmu_of, start_values  # noqa: E402


def _agreement(times, values, reference, states, nominal):
    ref_t = np.asarray(reference["time"])
    worst = 0.0
    for s, n in zip(states, nominal):
        ref = np.interp(times, ref_t, reference[s])
        worst = max(worst, float(np.max(np.abs(np.asarray(values[s]) - ref)
                                        / (np.abs(ref) + n))))
    return worst


def rows_for(case: str):
    decl = declaration(case)
    states = [s.name for s in decl.states]
    nominal = [s.nominal for s in decl.states]
    _, stop = horizon(case)
    n_steps = max(1, int(round(stop / STEP)))
    stop = n_steps * STEP
    values = start_values(case)
    reference = fmpy.simulate_fmu(str(fmu_of(case, 2)), fmi_type="CoSimulation",
                                  stop_time=stop, output_interval=STEP, output=states,
                                  start_values={**values, "cs_tolerance": 1e-12})
    for version in (2, 3):
        fmu = fmu_of(case, version)
        runs = {
            ("FMPy", "CS"): lambda: run_fmpy(fmu, values, STEP, n_steps, states),
            ("libcosim", "CS"): lambda: run_libcosim(fmu, {"a": values}, STEP, n_steps,
                                                     states),
            ("Ecos", "CS"): lambda: run_ecos(fmu, {"a": values}, STEP, n_steps, states),
            ("FMPy", "ME"): lambda: run_fmpy(fmu, values, STEP, n_steps, states,
                                             fmi_type="ModelExchange",
                                             relative_tolerance=1e-10, record_events=False),
            ("CVode importer", "ME"): lambda: simulate_me(
                fmu, stop, STEP, states, {k: v for k, v in values.items()
                                          if k != "cs_tolerance"}, rtol=1e-10),
        }
        for (tool, interface), run in runs.items():
            if tool == "libcosim" and version == 3:
                yield (tool, case, interface, version, "no (crashes on any FMI 3.0 FMU)",
                       "-", "-", "-")
                continue
            cpu = time.process_time()
            try:
                result = run()
            except Exception as exc:              # noqa: BLE001 (the table says why)
                yield (tool, case, interface, version, "yes", f"no: {exc}"[:60], "-", "-")
                continue
            cpu = time.process_time() - cpu
            if hasattr(result, "values") and isinstance(result.values, dict) and \
                    result.values and isinstance(next(iter(result.values.values())), dict):
                name = next(iter(result.values))
                times, vals = result.time, result.values[name]
            else:
                times, vals = result.time, result.values
            yield (tool, case, interface, version, "yes", "yes",
                   f"{_agreement(times, vals, reference, states, nominal):.1e}",
                   f"{cpu:.2f}")


def main(argv: list[str]) -> int:
    cases = argv or spintether_fmu.models()
    print("| tool | FMU | interface | FMI | loads | runs | agreement | CPU s |")
    print("|---|---|---|---|---|---|---|---|")
    for case in cases:
        for row in rows_for(case):
            print("| " + " | ".join(map(str, row)) + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
