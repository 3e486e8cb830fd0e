"""Find the models and their built FMUs.

The model sources are ``fmu_src/`` of a source checkout, or the copy packaged inside
``spintether_fmu`` when installed from a wheel. FMUs are built on first use into a cache
folder (``$SPINTETHER_FMU_DIR``, else ``build/fmus`` of a checkout, else the user cache) and
rebuilt whenever their sources change.
"""

from __future__ import annotations

import fcntl
import os
from contextlib import contextmanager
from pathlib import Path

from .declaration import ModelDeclaration, read_declaration

__all__ = ["source_root", "models", "model_folder", "fmu_path", "describe", "fmu_dir",
           "FMUDirError"]


class FMUDirError(OSError):
    """The folder for built FMUs (``$SPINTETHER_FMU_DIR`` or ``out_dir``) is unusable."""

_PACKAGE = Path(__file__).resolve().parent


def source_root() -> Path:
    """The root of the FMU C sources: the folder holding ``common/`` and one folder per model.

    Returns
    -------
    pathlib.Path
        ``fmu_src/`` of a source checkout if present, else the copy packaged as
        ``spintether_fmu/_fmu_src``.

    Raises
    ------
    FileNotFoundError
        Neither folder holds ``common/`` (the sources were not installed).

    Examples
    --------
    >>> (source_root() / "common").is_dir()
    True
    """
    checkout = _PACKAGE.parent / "fmu_src"
    if (checkout / "common").is_dir():
        return checkout
    packaged = _PACKAGE / "_fmu_src"
    if (packaged / "common").is_dir():
        return packaged
    raise FileNotFoundError("the FMU sources (fmu_src/) are not installed with spintether_fmu")


_CACHE: dict[Path, tuple[tuple[int, ...], ModelDeclaration]] = {}


def _stamps(files) -> tuple[int, ...]:
    return tuple(f.stat().st_mtime_ns if f.exists() else -1 for f in files)


def _declarations() -> dict[str, ModelDeclaration]:
    found = {}
    for folder in sorted(source_root().iterdir()):
        toml = folder / "variables.toml"
        if toml.is_file() and (folder / "model.c").is_file():
            cached = _CACHE.get(toml)
            # re-read only what changed: the declaration, an included fragment, constants
            if cached is None or cached[0] != _stamps(cached[1].files):
                decl = read_declaration(folder)
                cached = _CACHE[toml] = (_stamps(decl.files), decl)
            found[cached[1].name] = cached[1]
    return found


def models() -> list[str]:
    """The identifiers of the tether models whose sources are installed, sorted.

    A model is a folder of :func:`source_root` with a ``variables.toml`` and a ``model.c``.

    Returns
    -------
    list of str
        The ``modelIdentifier`` of each model (e.g. ``'TwoBarTether'``).

    Examples
    --------
    >>> "TwoBarTether" in models()
    True
    """
    return sorted(_declarations())


def model_folder(name: str) -> Path:
    """The source folder of one model (its ``variables.toml``, ``model.c``, ``README.md``).

    Parameters
    ----------
    name : str
        A model identifier from :func:`models`.

    Returns
    -------
    pathlib.Path
        The model's folder under :func:`source_root`.

    Raises
    ------
    KeyError
        No model is named ``name`` (the message lists the models).

    Examples
    --------
    >>> model_folder("TwoBarTether").name
    'two_bar'
    """
    decls = _declarations()
    if name not in decls:
        raise KeyError(f"no model named {name!r}; the models are {', '.join(sorted(decls))}")
    return decls[name].folder


def describe(name: str) -> ModelDeclaration:
    """The declaration of one model: its variables with units, ranges and descriptions.

    Parameters
    ----------
    name : str
        A model identifier from :func:`models`.

    Returns
    -------
    spintether_fmu.declaration.ModelDeclaration
        Read afresh from the model's ``variables.toml``.

    Raises
    ------
    KeyError
        No model is named ``name``.
    spintether_fmu.declaration.DeclarationError
        The declaration is malformed.

    Examples
    --------
    >>> describe("TwoBarTether").name
    'TwoBarTether'
    """
    return read_declaration(model_folder(name))


def fmu_dir() -> Path:
    """The folder where built FMUs are kept (FMI 3.0 FMUs in its ``fmi3/``).

    Returns
    -------
    pathlib.Path
        ``$SPINTETHER_FMU_DIR`` if set, else ``build/fmus`` of a source checkout, else
        ``spintether-fmu/<version>`` of the user cache (``$XDG_CACHE_HOME``, else
        ``~/.cache``). The folder need not exist yet.
    """
    env = os.environ.get("SPINTETHER_FMU_DIR")
    if env:
        return Path(env)
    if (_PACKAGE.parent / "pyproject.toml").is_file():
        return _PACKAGE.parent / "build" / "fmus"
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    from . import __version__

    return Path(cache) / "spintether-fmu" / __version__


def _folder_name(out: Path, default: bool) -> str:
    if default and os.environ.get("SPINTETHER_FMU_DIR"):
        return f"SPINTETHER_FMU_DIR = {str(out)!r}"
    return f"the FMU folder {str(out)!r}"


def _writable_folder(out: Path, from_env: bool) -> bool:
    """Whether ``out`` is (made) a writable folder; FMUDirError (one line naming
    SPINTETHER_FMU_DIR when it came from there) if it is a file or cannot be made."""
    what = _folder_name(out, from_env)
    if out.exists() and not out.is_dir():
        raise FMUDirError(f"{what} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FMUDirError(f"{what} cannot be created: {exc.strerror or exc}") from None
    return os.access(out, os.W_OK | os.X_OK)


@contextmanager
def _lock(path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def fmu_path(name: str, out_dir: str | Path | None = None, rebuild: bool = False,
             fmi_version: int = 2) -> Path:
    """The built FMU of model ``name``, building it first when missing or stale.

    Parameters
    ----------
    name : str
        A model identifier from :func:`models`.
    out_dir : path, optional
        Folder for the FMU (default :func:`fmu_dir`; FMI 3.0 FMUs: its ``fmi3/``).
    rebuild : bool
        Build even if an up-to-date FMU exists.
    fmi_version : {2, 3}
        FMI 2.0 or FMI 3.0 (from the same declaration and model).

    Returns
    -------
    pathlib.Path
        Path of ``<name>.fmu``.

    Raises
    ------
    KeyError
        No model is named ``name``; ValueError for an unknown ``fmi_version``;
        FMUDirError if the folder is unusable (a file, not creatable, or read-only with the
        FMU missing or stale).
    """
    from .build import build_fmu, check_fmi_version, is_stale

    check_fmi_version(fmi_version)
    folder = model_folder(name)
    out = Path(out_dir) if out_dir is not None else (
        fmu_dir() if fmi_version == 2 else fmu_dir() / f"fmi{fmi_version}")
    target = out / f"{name}.fmu"
    decl = read_declaration(folder)
    if not _writable_folder(out, out_dir is None and bool(os.environ.get("SPINTETHER_FMU_DIR"))):
        if not rebuild and not is_stale(target, decl, source_root(), fmi_version):
            return target          # a read-only shared cache that is up to date
        raise FMUDirError(f"{_folder_name(out, out_dir is None)} is not writable, and "
                          f"{target.name} there is missing or out of date")
    with _lock(out / f".{name}.lock"):     # concurrent workers build once
        if rebuild or is_stale(target, decl, source_root(), fmi_version):
            build_fmu(folder, out, source_root(), fmi_version=fmi_version)
    return target
