"""The FMUs the generic FMI tests run on: every registered model and the test models."""

from __future__ import annotations

import subprocess
import zipfile
from functools import lru_cache
from pathlib import Path

import spintether_fmu
from spintether_fmu.build import build_fmu
from spintether_fmu.declaration import ModelDeclaration, read_declaration

TEST_MODELS = Path(__file__).resolve().parent / "models"
C_PROGRAMS = Path(__file__).resolve().parent / "c"

#: parametrization ids: registered model names, and "test:<folder>" for tests/models/
ALL_FMUS = spintether_fmu.models() + [f"test:{p.name}" for p in sorted(TEST_MODELS.iterdir())
                                       if (p / "variables.toml").is_file()]


@lru_cache(maxsize=None)
def fmu_file(case: str) -> Path:
    """Build (if stale) and return the FMU of a case id."""
    if case.startswith("test:"):
        folder = TEST_MODELS / case[5:]
        out = spintether_fmu.registry.fmu_dir() / "tests"
        decl = read_declaration(folder)
        target = out / f"{decl.name}.fmu"
        from spintether_fmu.build import is_stale

        if is_stale(target, decl, spintether_fmu.source_root()):
            build_fmu(folder, out, spintether_fmu.source_root())
        return target
    return spintether_fmu.fmu_path(case)


def declaration(case: str) -> ModelDeclaration:
    if case.startswith("test:"):
        return read_declaration(TEST_MODELS / case[5:])
    return spintether_fmu.describe(case)


def horizon(case: str) -> tuple[float, float]:
    """(start, stop) of the generic tests: the DefaultExperiment, shortened to the
    declaration's ``test_stop_time`` where a model sets one (stiff or slow models)."""
    import fmpy

    md = fmpy.read_model_description(str(fmu_file(case)))
    exp = md.defaultExperiment
    start = float(exp.startTime) if exp and exp.startTime is not None else 0.0
    stop = float(exp.stopTime) if exp and exp.stopTime is not None else 1.0
    limit = declaration(case).test_stop_time
    return start, (min(stop, float(limit)) if limit is not None else stop)


def output_sensitivity(case: str, states: dict[str, float], outputs: list[str],
                       parameters: dict[str, float] | None = None):
    """|d outputs / d states| at a state (exact, from the FMU's directional derivatives):
    how far a state difference moves each output. Used to judge output agreement where an
    output amplifies state differences (e.g. a stiff tether's tension)."""
    import numpy as np

    from spintether_fmu.fmi import ExtractedFMU

    decl = declaration(case)
    names = [s.name for s in decl.states]
    fmu = ExtractedFMU(fmu_file(case))
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize(parameters or {})
        inst.set_states([states[n] for n in names])
        return names, np.abs(inst.jacobian(outputs, names))


def extract_built_fmu(model: str, work: Path) -> Path:
    """The model's built FMU extracted into ``work`` (sources/, binaries/, ...); ``work``."""
    with zipfile.ZipFile(spintether_fmu.fmu_path(model)) as zf:
        zf.extractall(work)
    return work


def program_with_shipped_sources(model: str, program: str, work: Path,
                                 sources: tuple[str, ...] = ("model.c",)) -> Path:
    """tests/c/<program> compiled (warnings as errors) with ``sources`` from the model's
    built FMU's sources/ (what an importer building from source gets), in ``work``."""
    from spintether_fmu.build import compiler, fmi_headers_dir

    shipped = extract_built_fmu(model, work) / "sources"
    exe = work / Path(program).stem
    subprocess.run([compiler(), "-std=c11", "-O1", "-Wall", "-Wextra", "-Werror",
                    f"-I{shipped}", f"-I{fmi_headers_dir()}", str(C_PROGRAMS / program),
                    *(str(shipped / name) for name in sources), "-o", str(exe), "-lm"],
                   check=True)
    return exe
