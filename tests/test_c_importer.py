"""Our FMUs run in an importer written in C, without Python (issue: foundation)."""

from __future__ import annotations

import subprocess
import zipfile

import fmpy
import numpy as np
import pytest

from spintether_fmu.build import compiler, fmi_headers_dir
from fmu_cases import ALL_FMUS, declaration, fmu_file, horizon

from pathlib import Path

C_DIR = Path(__file__).resolve().parent / "c"


@pytest.fixture(scope="module")
def importer(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("importer") / "me_importer"
    subprocess.run([compiler(), "-std=c11", "-O2", "-Wall", "-Wextra", "-Werror",
                    f"-I{fmi_headers_dir()}", str(C_DIR / "me_importer.c"), "-o", str(exe),
                    "-ldl"], check=True)
    return exe


@pytest.mark.parametrize("case", ALL_FMUS)
def test_c_importer_reproduces_cvode(case, importer, tmp_path):
    """The C importer's RK4 (fixed step, 20 000 steps) and FMPy's CVode agree on the final
    state to 1e-6 of (|x| + nominal) over the test horizon (with the model's test
    parameters, set by the importer through fmi2SetReal)."""
    decl = declaration(case)
    fmu = fmu_file(case)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(tmp_path)
    md = fmpy.read_model_description(str(fmu))
    stop = horizon(case)[1]
    lib = tmp_path / "binaries" / "linux64" / f"{decl.name}.so"
    params = decl.test_parameters
    settings = [f"{decl.variable(k).value_reference}={v!r}" for k, v in params.items()]
    out = subprocess.run([str(importer), str(lib), md.guid, str(md.numberOfContinuousStates),
                          str(md.numberOfEventIndicators), repr(stop), "20000", *settings],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    first = out.stdout.splitlines()[0].split()
    t, x = float(first[0]), np.array([float(v) for v in first[1:]])
    assert t == pytest.approx(stop)
    ref = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=stop,
                            relative_tolerance=1e-11, output=[s.name for s in decl.states],
                            start_values=params)
    x_ref = np.array([ref[s.name][-1] for s in decl.states])
    nominal = np.array([s.nominal for s in decl.states])
    np.testing.assert_array_less(np.abs(x - x_ref), 1e-6 * (np.abs(x_ref) + nominal))
