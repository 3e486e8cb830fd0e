"""Benchmark 4: right-hand-side cost in C per evaluation (ns) for every model, through the
FMI API (fmi2SetContinuousStates + fmi2GetDerivatives), and one exact Jacobian column
(complex step). The floor the Python paths are compared against."""

from __future__ import annotations

import subprocess
import tempfile
import zipfile
from pathlib import Path

import fmpy

import spintether_fmu
from spintether_fmu.build import compiler, fmi_headers_dir

from common import Row

HERE = Path(__file__).resolve().parent


def measure(model: str, n_evals: int, work: Path, exe: Path) -> tuple[float, float]:
    fmu = spintether_fmu.fmu_path(model)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(work / model)
    md = fmpy.read_model_description(str(fmu))
    states = [d.variable.derivative.valueReference for d in md.derivatives]
    ders = [d.variable.valueReference for d in md.derivatives]
    out = subprocess.run([str(exe), str(work / model / "binaries" / "linux64" / f"{model}.so"),
                          md.guid, str(len(states)), str(n_evals),
                          *map(str, states), *map(str, ders)],
                         capture_output=True, text=True, check=True)
    values = dict(line.split() for line in out.stdout.splitlines())
    return float(values["rhs_ns"]), float(values["jac_column_ns"])


def run(quick: bool = False) -> list[Row]:
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        exe = work / "rhs_cost"
        subprocess.run([compiler(), "-O2", "-std=c11", f"-I{fmi_headers_dir()}",
                        str(HERE / "rhs_cost.c"), "-o", str(exe), "-ldl"], check=True)
        for model in spintether_fmu.models():
            rhs, jac = measure(model, 20_000 if quick else 200_000, work, exe)
            rows.append(Row(f"{model}: Jacobian column (complex step) vs RHS, in C",
                            jac / rhs, f"RHS {rhs:.0f} ns/eval, Jacobian column {jac:.0f} ns"))
    return rows


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run()))
