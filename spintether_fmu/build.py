"""Build FMUs from ``fmu_src/``: declaration -> config.h + modelDescription.xml -> shared
library (the system C compiler) -> ``.fmu`` with binaries, sources and documentation.

The build is deterministic: the GUID is a hash of everything that goes into the binary, so
:func:`is_stale` can tell whether a built FMU matches the sources.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path

from .codegen import config_header, documentation_html, model_description_xml
from .declaration import ModelDeclaration, read_declaration
from .files import atomic_write, remove_litter, temporary_name_prefix

__all__ = ["BuildError", "build_fmu", "source_digest", "fmu_guid", "is_stale", "compiler",
           "COMPILE_FLAGS", "fmi_headers_dir", "common_dir"]

#: Flags every FMU is compiled with (warnings are errors: the sources must stay clean).
#: -fno-math-errno: the models never read errno (a domain error is caught as a non-finite
#: value), and without errno sin/cos are pure, so repeated calls are shared and sin, cos
#: of one angle become one sincos call.
COMPILE_FLAGS = ["-std=c11", "-O2", "-fno-math-errno", "-fPIC", "-shared",
                 "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-Wpedantic"]
_BUILD_FORMAT = "3"   # bump when the build itself changes what it produces


class BuildError(RuntimeError):
    """The model could not be built; the message includes the compiler's output."""


def common_dir(src_root: Path) -> Path:
    return src_root / "common"


def fmi_headers_dir() -> Path:
    """The FMI 2.0 headers, as shipped by FMPy (the standard's own files, not copied here)."""
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise BuildError(f"FMPy's FMI 2.0 headers are missing from {path}")
    return path


def compiler() -> str:
    """The C compiler: ``$CC`` or the first of cc, gcc, clang on the PATH."""
    cc = os.environ.get("CC")
    candidates = [cc] if cc else ["cc", "gcc", "clang"]
    for name in candidates:
        found = shutil.which(name)
        if found:
            return found
    raise BuildError("no C compiler found: install gcc (or set CC)")


def _source_files(decl: ModelDeclaration, src_root: Path) -> list[Path]:
    files = []
    for folder in (common_dir(src_root), decl.folder):
        files += sorted(p for p in folder.iterdir()
                        if p.is_file() and p.suffix in (".c", ".h"))
    return files


def source_digest(decl: ModelDeclaration, src_root: Path) -> str:
    """SHA-256 over the declaration, the C sources and the build format."""
    h = hashlib.sha256()
    h.update(_BUILD_FORMAT.encode())
    h.update(" ".join(COMPILE_FLAGS).encode())
    from . import codegen, declaration

    for path in [decl.folder / "variables.toml", *_source_files(decl, src_root),
                 Path(codegen.__file__), Path(declaration.__file__)]:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    readme = decl.folder / "README.md"
    if readme.is_file():
        h.update(readme.read_bytes())
    return h.hexdigest()


def fmu_guid(digest: str) -> str:
    return "{" + str(uuid.UUID(hex=digest[:32])) + "}"


def is_stale(fmu: Path, decl: ModelDeclaration, src_root: Path) -> bool:
    """True when ``fmu`` is missing or was built from other sources."""
    if not fmu.is_file():
        return True
    try:
        with zipfile.ZipFile(fmu) as zf:
            xml = zf.read("modelDescription.xml").decode("utf-8")
    except (zipfile.BadZipFile, KeyError, OSError):
        return True
    return f'guid="{fmu_guid(source_digest(decl, src_root))}"' not in xml


def _compile(cc: str, sources: Sequence[Path], include_dirs: Iterable[Path], output: Path,
             extra_flags: Sequence[str] = ()) -> None:
    cmd = [cc, *COMPILE_FLAGS, *extra_flags, *(f"-I{d}" for d in include_dirs),
           *map(str, sources), "-o", str(output), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"compiling {output.name} failed:\n{' '.join(cmd)}\n"
                         f"{result.stdout}{result.stderr}")


# -- dependency probe: which states/inputs each output and derivative depends on ----------

def _perturbed(var, rng) -> float:
    """A random value near the start value, inside the variable's range."""
    x = var.start
    for _ in range(20):
        y = x * (1.0 + 0.05 * rng.standard_normal()) + 0.01 * rng.standard_normal()
        lo_ok = var.min is None or (y > var.min or (not var.min_exclusive and y == var.min))
        hi_ok = var.max is None or (y < var.max or (not var.max_exclusive and y == var.max))
        if lo_ok and hi_ok:
            return y
    return x


def probe_dependencies(decl: ModelDeclaration, library: Path, guid: str,
                       n_points: int = 4, seed: int = 1) -> dict[str, list[str]]:
    """Sparsity of the Jacobian, from the FMU's exact directional derivatives.

    Evaluates d(outputs, derivatives)/d(states, inputs) at the start point and at
    ``n_points - 1`` random points near it, with the parameters perturbed too (so that a
    term that vanishes for the default parameters, e.g. zero damping, is still found); a
    dependency is kept if any evaluation is nonzero.
    """
    import numpy as np
    from fmpy.fmi2 import FMU2Model

    knowns = decl.by_kind("state", "input")
    unknowns = [u for u in decl.by_kind("output", "derivative") if u.type == "Real"]
    deps: dict[str, set[str]] = {u.name: set() for u in unknowns}
    if not knowns or not unknowns:
        return {name: [] for name in deps}
    rng = np.random.default_rng(seed)
    states, inputs = decl.states, decl.by_kind("input")
    parameters = [p for p in decl.by_kind("parameter") if not p.name.startswith("cs_")]
    known_vrs = [k.value_reference for k in knowns]
    unknown_vrs = [u.value_reference for u in unknowns]
    fmu = FMU2Model(guid=guid, unzipDirectory=str(library.parent.parent.parent),
                    modelIdentifier=decl.name, instanceName="probe")
    fmu.instantiate()
    try:
        evaluated = 0
        for point in range(n_points):
            try:
                fmu.reset()
                fmu.setupExperiment(startTime=0.0)
                fmu.enterInitializationMode()
                if point > 0 and parameters:
                    fmu.setReal([p.value_reference for p in parameters],
                                [_perturbed(p, rng) for p in parameters])
                fmu.exitInitializationMode()
                if point > 0 and states:
                    x0 = np.array(fmu.getReal([v.value_reference for v in states]))
                    nominal = np.array([v.nominal for v in states])
                    x = x0 + 1e-3 * nominal * rng.standard_normal(len(states))
                    fmu.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))
                if point > 0 and inputs:
                    u0 = np.array(fmu.getReal([v.value_reference for v in inputs]))
                    u = u0 + 1e-3 * (np.abs(u0) + 1.0) * rng.standard_normal(len(inputs))
                    fmu.setReal([v.value_reference for v in inputs], list(u))
                columns = []
                for j in range(len(knowns)):
                    seed_vec = [0.0] * len(knowns)
                    seed_vec[j] = 1.0
                    columns.append(fmu.getDirectionalDerivative(unknown_vrs, known_vrs,
                                                                seed_vec))
            except Exception:
                if point == 0:
                    raise
                continue      # a perturbed point outside the model's domain: skip it
            evaluated += 1
            for j, known in enumerate(knowns):
                for i, unk in enumerate(unknowns):
                    if columns[j][i] != 0.0:
                        deps[unk.name].add(known.name)
    finally:
        fmu.freeInstance()
    return {name: sorted(d) for name, d in deps.items()}


def build_fmu(folder: str | Path, out_dir: str | Path, src_root: str | Path | None = None,
              extra_flags: Sequence[str] = ()) -> Path:
    """Build one model's FMU.

    Parameters
    ----------
    folder : path
        The model folder (``variables.toml``, ``model.c``, ``README.md``).
    out_dir : path
        Where ``<modelIdentifier>.fmu`` is written (atomically: a reader sees the old or the
        new file, never a partial one).
    src_root : path, optional
        The folder holding ``common/`` (default: the parent of ``folder``).
    extra_flags : list of str
        Additional compiler flags (e.g. sanitizers for tests).

    Returns
    -------
    pathlib.Path
        The built ``.fmu``.
    """
    folder = Path(folder).resolve()
    src_root = Path(src_root).resolve() if src_root else folder.parent
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    decl = read_declaration(folder)
    digest = source_digest(decl, src_root)
    guid = fmu_guid(digest)
    cc = compiler()
    # the work folder lives beside the FMU and carries this process's id: a later build
    # removes what a killed one left (spintether_fmu.files.remove_litter)
    remove_litter(out_dir, f"{decl.name}.build")
    with tempfile.TemporaryDirectory(prefix=temporary_name_prefix(f"{decl.name}.build"),
                                     suffix=".part", dir=out_dir) as tmp:
        root = Path(tmp) / decl.name
        sources = root / "sources"
        binaries = root / "binaries" / "linux64"
        docs = root / "documentation"
        for d in (sources, binaries, docs):
            d.mkdir(parents=True)
        for path in _source_files(decl, src_root):
            if (sources / path.name).exists():
                raise BuildError(f"{path.name} exists in both common/ and {folder.name}/")
            shutil.copy2(path, sources / path.name)
        c_files = sorted(p.name for p in sources.glob("*.c"))
        (sources / "config.h").write_text(config_header(decl, guid, c_files), encoding="utf-8")
        library = binaries / f"{decl.name}.so"
        _compile(cc, [sources / f for f in c_files], [sources, fmi_headers_dir()], library,
                 extra_flags)
        deps = probe_dependencies(decl, library, guid)
        (root / "modelDescription.xml").write_bytes(
            model_description_xml(decl, guid, c_files, deps))
        readme = folder / "README.md"
        text = readme.read_text(encoding="utf-8") if readme.is_file() else f"# {decl.name}\n"
        (docs / "index.html").write_text(documentation_html(decl, text), encoding="utf-8")
        target = out_dir / f"{decl.name}.fmu"

        def write(handle) -> None:
            with zipfile.ZipFile(handle, "w", zipfile.ZIP_DEFLATED) as zf:
                for path in sorted(root.rglob("*")):
                    if path.is_file():
                        zf.write(path, path.relative_to(root).as_posix())

        atomic_write(target, write)
    return target


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(description="Build one model folder into an FMU")
    parser.add_argument("folder")
    parser.add_argument("--out", default=".")
    args = parser.parse_args(argv)
    print(build_fmu(args.folder, args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
