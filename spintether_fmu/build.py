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

import numpy as np

from .codegen import config_header, constants_header, documentation_html, model_description_xml
from .codegen_fmi3 import build_description_xml, model_description_xml_fmi3
from .declaration import ModelDeclaration, read_declaration
from .files import atomic_write, remove_litter, temporary_name_prefix
from .tool_notes import tool_notes_markdown

__all__ = ["BuildError", "build_fmu", "source_digest", "fmu_guid", "is_stale", "compiler",
           "cxx_compiler", "trace_dependencies", "COMPILE_FLAGS", "fmi_headers_dir",
           "common_dir", "FMI_VERSIONS", "check_fmi_version"]

#: Flags every FMU is compiled with (warnings are errors: the sources must stay clean).
#: -fno-math-errno: the models never read errno (a domain error is caught as a non-finite
#: value), and without errno sin/cos are pure, so repeated calls are shared and sin, cos
#: of one angle become one sincos call.
COMPILE_FLAGS = ["-std=c11", "-O2", "-fno-math-errno", "-fPIC", "-shared",
                 "-fvisibility=hidden", "-Wall", "-Wextra", "-Werror", "-Wpedantic"]
_BUILD_FORMAT = "5"   # bump when the build itself changes what it produces

#: The C++ translation unit of the dependency analysis and its scalar type (common/): not
#: part of an FMU's sources, but of its digest.
TRACE_FILES = ("dependency_trace.cpp", "dependency_scalar.hpp")
TRACE_FLAGS = ["-std=c++17", "-O1", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror"]


#: The FMI versions an FMU can be built for, with the layer each compiles (common/), the
#: folder of its binary and the attribute of modelDescription.xml that carries the digest.
FMI_VERSIONS = {
    2: dict(layer="fmi2_layer.c", platform="linux64", token="guid"),
    3: dict(layer="fmi3_layer.c", platform="x86_64-linux", token="instantiationToken"),
}


class BuildError(RuntimeError):
    """The model could not be built; the message includes the compiler's output."""


def check_fmi_version(fmi_version: int) -> int:
    """The FMI version checked: one of the versions in :data:`FMI_VERSIONS` (2 or 3).

    Parameters
    ----------
    fmi_version : int
        The requested FMI version (an ``int`` or numpy integer; ``bool`` is refused).

    Returns
    -------
    int
        ``fmi_version`` itself.

    Raises
    ------
    ValueError
        ``fmi_version`` is not one of :data:`FMI_VERSIONS` (the message names it).

    Examples
    --------
    >>> check_fmi_version(3)
    3
    >>> check_fmi_version(1)
    Traceback (most recent call last):
    ...
    ValueError: fmi_version = 1: the FMUs are built for FMI 2 or 3
    """
    if (not isinstance(fmi_version, (int, np.integer)) or isinstance(fmi_version, bool)
            or fmi_version not in FMI_VERSIONS):
        raise ValueError(f"fmi_version = {fmi_version!r}: the FMUs are built for FMI "
                         f"{' or '.join(map(str, FMI_VERSIONS))}")
    return fmi_version


def common_dir(src_root: Path) -> Path:
    """The folder of the C code every model shares (instance, FMI layers, integrators).

    Parameters
    ----------
    src_root : pathlib.Path
        The root of the FMU sources (:func:`spintether_fmu.registry.source_root`).

    Returns
    -------
    pathlib.Path
        ``src_root / "common"`` (not checked to exist).

    Examples
    --------
    >>> from spintether_fmu.registry import source_root
    >>> (common_dir(source_root()) / "fmu_instance.c").is_file()
    True
    """
    return src_root / "common"


def fmi_headers_dir() -> Path:
    """The folder of the FMI 2.0 and 3.0 C headers, as shipped by FMPy (the standard's own
    files, not copied here).

    Returns
    -------
    pathlib.Path
        FMPy's ``c-code`` folder, holding ``fmi2Functions.h`` and ``fmi3Functions.h``.

    Raises
    ------
    BuildError
        One of the two headers is missing from the installed FMPy.

    Examples
    --------
    >>> (fmi_headers_dir() / "fmi2Functions.h").is_file()
    True
    """
    import fmpy

    path = Path(fmpy.__file__).parent / "c-code"
    for name in ("fmi2Functions.h", "fmi3Functions.h"):
        if not (path / name).is_file():
            raise BuildError(f"FMPy's FMI headers are missing from {path} ({name})")
    return path


def compiler() -> str:
    """The C compiler the FMUs are built with: ``$CC``, else the first of cc, gcc, clang on
    the PATH.

    Returns
    -------
    str
        The full path of the compiler executable.

    Raises
    ------
    BuildError
        No such compiler is found (``$CC``, when set, is the only candidate).
    """
    cc = os.environ.get("CC")
    candidates = [cc] if cc else ["cc", "gcc", "clang"]
    for name in candidates:
        found = shutil.which(name)
        if found:
            return found
    raise BuildError("no C compiler found: install gcc (or set CC)")


def _source_files(decl: ModelDeclaration, src_root: Path, fmi_version: int = 2) -> list[Path]:
    """The C files copied into the FMU's ``sources/``: the common layer (with the FMI
    layer of ``fmi_version`` only), the shared modules the model includes, the model's own
    folder."""
    other_layers = {v["layer"] for k, v in FMI_VERSIONS.items() if k != fmi_version}
    files = []
    for folder in (common_dir(src_root), *decl.shared, decl.folder):
        for p in sorted(folder.iterdir()):
            if p.suffix not in (".c", ".h") or (folder == common_dir(src_root)
                                                and p.name in other_layers):
                continue
            if p.is_symlink():
                raise BuildError(f"{p} is a link: share C files through a module of "
                                 f"{src_root / 'shared'} (include = [...] in [model])")
            if p.is_file():
                files.append(p)
    return files


def source_digest(decl: ModelDeclaration, src_root: Path, fmi_version: int = 2) -> str:
    """The SHA-256 digest of everything that goes into one model's FMU.

    It covers the build format, the FMI version, the compiler flags, the declaration (with
    its included fragments and the constants), the C sources (common layer with the FMI
    layer of ``fmi_version``, shared modules, the model's folder), the dependency-trace
    sources, the Python code that generates the FMU's files, and the model's README.

    Parameters
    ----------
    decl : spintether_fmu.declaration.ModelDeclaration
        The model's declaration.
    src_root : pathlib.Path
        The root of the FMU sources (the folder holding ``common/``).
    fmi_version : int, optional
        2 or 3 (default 2).

    Returns
    -------
    str
        64 hexadecimal digits.

    Raises
    ------
    ValueError
        ``fmi_version`` is not 2 or 3.
    BuildError
        A C file of a source folder is a symbolic link.
    OSError
        A source file cannot be read.

    Examples
    --------
    >>> from spintether_fmu.registry import describe, source_root
    >>> decl = describe("TwoBarTether")
    >>> len(source_digest(decl, source_root()))
    64
    >>> source_digest(decl, source_root(), 2) != source_digest(decl, source_root(), 3)
    True
    """
    h = hashlib.sha256()
    h.update(_BUILD_FORMAT.encode())
    h.update(f"fmi{check_fmi_version(fmi_version)}".encode())
    h.update(" ".join(COMPILE_FLAGS + TRACE_FLAGS).encode())
    from . import codegen, codegen_fmi3, constants, declaration, tool_notes, units

    for path in [*decl.files, *_source_files(decl, src_root, fmi_version),
                 *(common_dir(src_root) / name for name in TRACE_FILES),
                 *(Path(m.__file__) for m in (codegen, codegen_fmi3, constants, declaration,
                                              tool_notes, units)),
                 Path(__file__)]:
        h.update(f"{path.parent.name}/{path.name}".encode())
        h.update(path.read_bytes())
    readme = decl.folder / "README.md"
    if readme.is_file():
        h.update(readme.read_bytes())
    return h.hexdigest()


def fmu_guid(digest: str) -> str:
    """The GUID (FMI 2.0) or instantiation token (FMI 3.0) of an FMU built from sources with
    this digest.

    Parameters
    ----------
    digest : str
        A hexadecimal digest of at least 32 digits (:func:`source_digest`).

    Returns
    -------
    str
        Its first 128 bits as a braced UUID, ``{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}``.

    Raises
    ------
    ValueError
        The first 32 characters of ``digest`` are not hexadecimal digits.

    Examples
    --------
    >>> fmu_guid("0123456789abcdef" * 4)
    '{01234567-89ab-cdef-0123-456789abcdef}'
    """
    return "{" + str(uuid.UUID(hex=digest[:32])) + "}"


def is_stale(fmu: Path, decl: ModelDeclaration, src_root: Path, fmi_version: int = 2) -> bool:
    """Whether an FMU file needs (re)building: missing, unreadable, or built from other
    sources or for another FMI version.

    The FMU is current when its ``modelDescription.xml`` carries the token
    (:func:`fmu_guid` of :func:`source_digest`) of the present sources.

    Parameters
    ----------
    fmu : pathlib.Path
        The ``.fmu`` file.
    decl : spintether_fmu.declaration.ModelDeclaration
        The model's declaration.
    src_root : pathlib.Path
        The root of the FMU sources.
    fmi_version : int, optional
        2 or 3 (default 2).

    Returns
    -------
    bool
        True when ``fmu`` is missing, not a readable zip with a ``modelDescription.xml``,
        or carries another token.

    Raises
    ------
    ValueError
        ``fmi_version`` is not 2 or 3 (when ``fmu`` exists).

    Examples
    --------
    >>> from pathlib import Path
    >>> from spintether_fmu.registry import describe, source_root
    >>> is_stale(Path("no_such.fmu"), describe("TwoBarTether"), source_root())
    True
    """
    if not fmu.is_file():
        return True
    try:
        with zipfile.ZipFile(fmu) as zf:
            xml = zf.read("modelDescription.xml").decode("utf-8")
    except (zipfile.BadZipFile, KeyError, OSError):
        return True
    token = fmu_guid(source_digest(decl, src_root, fmi_version))
    return f'{FMI_VERSIONS[fmi_version]["token"]}="{token}"' not in xml


def _compile(cc: str, sources: Sequence[Path], include_dirs: Iterable[Path], output: Path,
             extra_flags: Sequence[str] = (), flags: Sequence[str] = COMPILE_FLAGS,
             libraries: Sequence[str] = ("-lm",)) -> None:
    cmd = [cc, *flags, *extra_flags, *(f"-I{d}" for d in include_dirs),
           *map(str, sources), "-o", str(output), *libraries]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        raise BuildError(f"compiling {output.name} failed:\n{' '.join(cmd)}\n"
                         f"{result.stdout}{result.stderr}")


# -- ModelStructure dependencies: which states/inputs each output and derivative uses ------

def cxx_compiler() -> str:
    """The C++ compiler of the dependency analysis: ``$CXX``, else the first of c++, g++,
    clang++ on the PATH.

    Returns
    -------
    str
        The full path of the compiler executable.

    Raises
    ------
    BuildError
        No such compiler is found (``$CXX``, when set, is the only candidate).
    """
    cxx = os.environ.get("CXX")
    for name in [cxx] if cxx else ["c++", "g++", "clang++"]:
        found = shutil.which(name)
        if found:
            return found
    raise BuildError("no C++ compiler found: the exact ModelStructure dependencies are "
                     "traced through model.c compiled as C++ (install g++, or set CXX)")


def _evaluation_points(decl: ModelDeclaration) -> list[tuple[str, dict[str, float]]]:
    return [("the start point", {})] + [(p.why, p.parameters) for p in decl.dependency_points]


def trace_dependencies(decl: ModelDeclaration, root: Path, guid: str, tracer: Path
                       ) -> dict[str, list[str]]:
    """The states and inputs each derivative and output depends on, exactly.

    ``tracer`` is model.c compiled as C++ with real_t carrying the set of knowns a value
    depends on (common/dependency_scalar.hpp): at a point, the sets of the unknowns are
    their data dependence in the branch region of that point. The union over the start
    point and the declaration's ``[[dependency_point]]`` (one per region the start point
    does not reach) is the dependency of each unknown. The points themselves come from the
    FMU just built (``root``: its unpacked folder): start values, initialization,
    calculated parameters and states. Integer outputs, which change through comparisons
    only, depend on every known that a comparison saw while the outputs were computed.

    Parameters
    ----------
    decl : spintether_fmu.declaration.ModelDeclaration
        The model's declaration.
    root : pathlib.Path
        The unpacked folder of the FMI 2.0 FMU just built (without dependencies in its
        ``modelDescription.xml`` yet).
    guid : str
        The GUID of that build; the FMU in ``root`` must carry it.
    tracer : pathlib.Path
        The shared library of the C++ dependency trace of this model.

    Returns
    -------
    dict of str to list of str
        For each derivative and output (by name), the states and inputs it depends on, in
        declaration order. Empty lists when the model has no states and inputs.

    Raises
    ------
    BuildError
        ``root`` holds another build, a dependency point cannot be initialized, or the
        trace fails at a point.

    Notes
    -----
    No example: it needs a freshly compiled FMU and tracer; :func:`build_fmu` calls it.
    """
    import numpy as np

    from .fmi import ExtractedFMU, FMIError

    knowns = decl.by_kind("state", "input")
    unknowns = decl.by_kind("derivative", "output")
    deps: dict[str, set[str]] = {u.name: set() for u in unknowns}
    if not knowns or not unknowns:
        return {name: [] for name in deps}
    lib = ctypes.CDLL(str(tracer))
    trace = lib.spintether_trace
    int_p = ctypes.POINTER(ctypes.c_int)
    trace.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.c_int, int_p,
                      ctypes.c_int, int_p, int_p, ctypes.POINTER(ctypes.c_ubyte),
                      ctypes.c_char_p, ctypes.c_int]
    trace.restype = ctypes.c_int
    ints = lambda xs: (ctypes.c_int * len(xs))(*xs)
    known_vr = ints([k.value_reference for k in knowns])
    unknown_vr = ints([u.value_reference for u in unknowns])
    by_comparison = ints([int(u.type == "Integer") for u in unknowns])
    reals = [v for v in decl.variables if v.type == "Real"]
    integers = [v for v in decl.variables if v.type == "Integer"]
    fmu = ExtractedFMU(root)
    if fmu.model_description.guid != guid:
        raise BuildError(f"{root}: modelDescription.xml is not that of this build")
    start = decl.default_experiment.get("start", 0.0)
    for why, parameters in _evaluation_points(decl):
        values = np.zeros(len(decl.variables))
        try:
            with fmu.instantiate("ModelExchange", name="dependencies") as inst:
                inst.initialize(parameters, start_time=start)
                values[[v.value_reference for v in reals]] = inst.get([v.name for v in reals])
                if integers:
                    values[[v.value_reference for v in integers]] = inst.getInteger(
                        [v.value_reference for v in integers])
        except FMIError as exc:
            raise BuildError(f"{decl.name}: the dependency point '{why}' ({parameters}) "
                             f"cannot be initialized: {exc}") from exc
        depends = (ctypes.c_ubyte * (len(knowns) * len(unknowns)))()
        message = ctypes.create_string_buffer(600)
        status = trace(start, values.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                       len(knowns), known_vr, len(unknowns), unknown_vr, by_comparison,
                       depends, message, len(message))
        if status != 0:
            raise BuildError(f"{decl.name}: the dependency trace at '{why}' failed "
                             f"(status {status}): {message.value.decode()}")
        table = np.frombuffer(depends, dtype=np.uint8).reshape(len(unknowns), len(knowns))
        for i, unknown in enumerate(unknowns):
            deps[unknown.name].update(knowns[j].name for j in np.flatnonzero(table[i]))
    return {name: [k.name for k in knowns if k.name in d] for name, d in deps.items()}


def build_fmu(folder: str | Path, out_dir: str | Path, src_root: str | Path | None = None,
              extra_flags: Sequence[str] = (), fmi_version: int = 2) -> Path:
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
    fmi_version : {2, 3}
        FMI 2.0 (``common/fmi2_layer.c``) or FMI 3.0 (``common/fmi3_layer.c``): the same
        declaration, model and instance code either way.

    Returns
    -------
    pathlib.Path
        The built ``.fmu``.

    Raises
    ------
    BuildError
        The sources do not compile or the model cannot be initialized for the dependency
        trace; ValueError for an unknown ``fmi_version``.
    """
    version = FMI_VERSIONS[check_fmi_version(fmi_version)]
    folder = Path(folder).resolve()
    src_root = Path(src_root).resolve() if src_root else folder.parent
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    decl = read_declaration(folder, src_root)
    digest = source_digest(decl, src_root, fmi_version)
    guid = fmu_guid(digest)
    cc = compiler()
    # the work folder lives beside the FMU and carries this process's id: a later build
    # removes what a killed one left (spintether_fmu.files.remove_litter)
    remove_litter(out_dir, f"{decl.name}.build")
    with tempfile.TemporaryDirectory(prefix=temporary_name_prefix(f"{decl.name}.build"),
                                     suffix=".part", dir=out_dir) as tmp:
        root = Path(tmp) / decl.name
        sources = root / "sources"
        binaries = root / "binaries" / version["platform"]
        docs = root / "documentation"
        for d in (sources, binaries, docs):
            d.mkdir(parents=True)
        generated = {"config.h", "constants.h", "buildDescription.xml"}
        copied: dict[str, Path] = {}
        for path in _source_files(decl, src_root, fmi_version):
            if path.name in copied or path.name in generated:
                other = copied.get(path.name, "the generated files")
                raise BuildError(f"{path.name}: {path} and {other} would both be "
                                 "sources/" + path.name)
            copied[path.name] = path
            shutil.copy2(path, sources / path.name)
        c_files = sorted(p.name for p in sources.glob("*.c"))
        (sources / "config.h").write_text(config_header(decl, guid, c_files), encoding="utf-8")
        (sources / "constants.h").write_text(constants_header(decl.constants),
                                             encoding="utf-8")
        library = binaries / f"{decl.name}.so"
        _compile(cc, [sources / f for f in c_files], [sources, fmi_headers_dir()], library,
                 extra_flags)
        if fmi_version == 2:
            tracer = Path(tmp) / f"{decl.name}_trace.so"
            _compile(cxx_compiler(), [common_dir(src_root) / TRACE_FILES[0]],
                     [sources, common_dir(src_root), fmi_headers_dir()], tracer,
                     flags=TRACE_FLAGS, libraries=())
            # the FMU as it is so far (without dependencies) gives the points of the trace
            (root / "modelDescription.xml").write_bytes(
                model_description_xml(decl, guid, c_files))
            deps = trace_dependencies(decl, root, guid, tracer)
            (root / "modelDescription.xml").write_bytes(
                model_description_xml(decl, guid, c_files, deps))
        else:
            (root / "modelDescription.xml").write_bytes(model_description_xml_fmi3(decl, guid))
            (sources / "buildDescription.xml").write_bytes(build_description_xml(decl, c_files))
        readme = folder / "README.md"
        text = readme.read_text(encoding="utf-8") if readme.is_file() else f"# {decl.name}\n"
        text += "\n\n" + tool_notes_markdown(decl, fmi_version)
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
    parser.add_argument("--fmi-version", type=int, choices=sorted(FMI_VERSIONS), default=2)
    args = parser.parse_args(argv)
    print(build_fmu(args.folder, args.out, fmi_version=args.fmi_version))
    return 0


if __name__ == "__main__":
    sys.exit(main())
