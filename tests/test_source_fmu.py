"""Source FMUs: another tool can recompile what we ship (issue: foundation, "sources/ ...
fmpy.build.build_platform_binary must rebuild it")."""

from __future__ import annotations

import shutil

import fmpy
import numpy as np
import pytest
from fmpy.build import build_platform_binary

from fmu_cases import ALL_FMUS, fmu_file, horizon

#: every case compiles or runs an instrumented build: out of the fast tier
pytestmark = pytest.mark.long


@pytest.mark.parametrize("case", ALL_FMUS)
def test_fmpy_rebuilds_the_source_fmu_and_it_simulates_identically(case, tmp_path):
    """Delete the binary, rebuild it from sources/ with FMPy's CMake build, simulate:
    the results equal those of our binary to 1e-9 (same code, other compiler flags)."""
    if shutil.which("cmake") is None:
        pytest.fail("cmake is needed to rebuild source FMUs (pip install cmake)")
    unzipdir = tmp_path / "fmu"
    fmpy.extract(str(fmu_file(case)), unzipdir=str(unzipdir))
    shutil.rmtree(unzipdir / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(unzipdir, build_dir=tmp_path / "build")
    md = fmpy.read_model_description(str(unzipdir))
    assert (unzipdir / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so").is_file()
    stop = horizon(case)[1]
    ours = fmpy.simulate_fmu(str(fmu_file(case)), fmi_type="CoSimulation", stop_time=stop,
                             output_interval=stop / 10)
    rebuilt = fmpy.simulate_fmu(str(unzipdir), fmi_type="CoSimulation", stop_time=stop,
                                output_interval=stop / 10)
    for name in ours.dtype.names:
        np.testing.assert_allclose(rebuilt[name], ours[name], rtol=1e-9, atol=1e-9)
