"""What the interop tests run: every FMU of the registry and of tests/models/, in FMI 2.0
and FMI 3.0, with start values that move every model off its rest point."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import spintether_fmu
from spintether_fmu.build import build_fmu, is_stale
from fmu_cases import ALL_FMUS, TEST_MODELS, declaration, fmu_file

__all__ = ["ALL_FMUS", "fmu_of", "start_values", "STEP", "N_STEPS"]

#: communication step of the engine tests: whole nanoseconds (libcosim's time) and exact
#: in binary, so every engine computes the same communication points
STEP = 1.0 / 16.0
N_STEPS = 32


@lru_cache(maxsize=None)
def fmu_of(case: str, fmi_version: int = 2) -> Path:
    """The FMU of a case id (see fmu_cases) for FMI 2.0 or 3.0, built if stale."""
    if fmi_version == 2:
        return fmu_file(case)
    if not case.startswith("test:"):
        return spintether_fmu.fmu_path(case, fmi_version=fmi_version)
    decl = declaration(case)
    out = spintether_fmu.registry.fmu_dir() / f"fmi{fmi_version}" / "tests"
    target = out / f"{decl.name}.fmu"
    if is_stale(target, decl, spintether_fmu.source_root(), fmi_version):
        build_fmu(TEST_MODELS / case[5:], out, spintether_fmu.source_root(),
                  fmi_version=fmi_version)
    return target


def start_values(case: str, k: int = 1) -> dict[str, float]:
    """The model's test parameters, every state with a start value moved by 0.05 k of its
    nominal (instance k of a multi-instance run differs from the others), and cs_tolerance
    set, so every engine runs the integrator at the same tolerance whatever tolerance it
    passes to the FMU."""
    decl = declaration(case)
    values = dict(decl.test_parameters)
    for s in decl.states:
        if s.start is not None:
            values[s.name] = s.start + 0.05 * k * s.nominal
    values["cs_tolerance"] = 1e-10
    return values
