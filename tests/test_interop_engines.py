"""Our FMUs in co-simulation engines that are not ours (issue 16): libcosim (the Open
Simulation Platform's engine, PyPI libcosimpy) and Ecos (PyPI ecospy), against FMPy.

libcosim imports FMI 2.0 only (0.0.6: adding an FMI 3.0 FMU crashes the process, the
Reference FMUs' BouncingBall as much as ours); Ecos imports FMI 2.0 and 3.0. Both are
Co-Simulation masters (no Model Exchange). Steps of 1/16 are whole nanoseconds, so
libcosim's integer time loses nothing and every engine hands the FMU the same
communication points.
"""

from __future__ import annotations

import numpy as np
import pytest

from importers.engines import run_ecos, run_fmpy, run_libcosim
from interop_cases import ALL_FMUS, N_STEPS, STEP, fmu_of, start_values
from fmu_cases import declaration

ENGINES = {"libcosim": run_libcosim, "ecos": run_ecos}
#: (engine, FMI version): what each engine imports
RUNS = [("libcosim", 2), ("ecos", 2), ("ecos", 3)]


def _recorded(case: str) -> list[str]:
    """The states and Real outputs of a model."""
    decl = declaration(case)
    return [v.name for v in decl.by_kind("state", "output") if v.type == "Real"]


@pytest.mark.long
@pytest.mark.parametrize("case", ALL_FMUS)
@pytest.mark.parametrize("engine, version", RUNS)
def test_two_instances_in_one_engine_match_fmpy_bit_for_bit(case, engine, version):
    """Two instances with different start values in one execution of the engine, 32 steps
    of 1/16: at every communication point every state and output of each equals, bit for
    bit, a separate FMPy run of that instance alone (the same calls reach the same FMU
    code: a difference would be an engine's other call sequence, a rounded time or one
    instance leaking into the other)."""
    fmu = fmu_of(case, version)
    names = _recorded(case)
    instances = {"first": start_values(case, 1), "second": start_values(case, 2)}
    run = ENGINES[engine](fmu, instances, STEP, N_STEPS, names)
    np.testing.assert_array_equal(run.time, STEP * np.arange(1, N_STEPS + 1))
    for name, values in instances.items():
        alone = run_fmpy(fmu, values, STEP, N_STEPS, names).values["fmpy"]
        for var in names:
            np.testing.assert_array_equal(run.values[name][var], alone[var],
                                          err_msg=f"{engine} FMI {version}: {name}.{var}")
    first, second = run.values["first"], run.values["second"]
    if any(v.start is not None for v in declaration(case).states):
        assert any(np.any(first[v] != second[v]) for v in names)   # the instances differ


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_engines_pass_no_tolerance_so_cs_tolerance_decides(engine):
    """What the FMU documentation tells libcosim and Ecos users: neither engine passes a
    tolerance to fmi2SetupExperiment, so the integrator runs at cs_tolerance's default
    (1e-10), not at the default experiment's 1e-12: the engine's run equals FMPy's with
    cs_tolerance = 1e-10 bit for bit and differs from FMPy's at the experiment's 1e-12."""
    case = "TwoBarTether"
    fmu = fmu_of(case, 2)
    values = {k: v for k, v in start_values(case).items() if k != "cs_tolerance"}
    run = ENGINES[engine](fmu, {"only": values}, STEP, N_STEPS, ["theta1"]).values["only"]
    default = run_fmpy(fmu, {**values, "cs_tolerance": 1e-10}, STEP, N_STEPS, ["theta1"])
    experiment = run_fmpy(fmu, values, STEP, N_STEPS, ["theta1"])      # passes 1e-12
    np.testing.assert_array_equal(run["theta1"], default.values["fmpy"]["theta1"])
    assert np.any(run["theta1"] != experiment.values["fmpy"]["theta1"])
