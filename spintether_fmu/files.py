"""Writing files safely: atomically, with the permissions any other file would get.

Every file the project writes for users (built FMUs, results, reports) goes through
:func:`atomic_write`: a reader, another process or a crash sees the old file or the complete
new one, never a partial one. The file gets the mode a plain ``open()`` would give it
(0644 under umask 022), not the 0600 of a temporary file, so shared caches and other users'
tools can read it. Temporary names carry the writer's process id, so a later writer removes
what a killed one left behind (:func:`remove_litter`).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["atomic_write", "file_mode", "remove_litter", "temporary_name_prefix"]


def file_mode() -> int:
    """The permission bits a new file gets under this process's umask (``0o666 & ~umask``).

    On Linux the umask is read from ``/proc/self/status`` without changing it; elsewhere it
    is queried with :func:`os.umask` and set back at once.

    Returns
    -------
    int
        The mode, e.g. ``0o644`` under umask 022.

    Examples
    --------
    >>> file_mode() & 0o600      # the owner reads and writes under any usual umask
    384
    """
    try:
        with open("/proc/self/status") as handle:      # Linux: read without changing it
            for line in handle:
                if line.startswith("Umask:"):
                    return 0o666 & ~int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)       # elsewhere: the classic query (sets it back at once)
    os.umask(mask)
    return 0o666 & ~mask


def temporary_name_prefix(name: str) -> str:
    """The prefix of this process's temporary files for the file ``name``:
    ``.<name>.<pid>.`` (hidden, and carrying the writer's process id for
    :func:`remove_litter`).

    Parameters
    ----------
    name : str
        The name of the file (or folder) being written.

    Returns
    -------
    str
        The prefix.

    Examples
    --------
    >>> import os
    >>> temporary_name_prefix("TwoBarTether.fmu") == f".TwoBarTether.fmu.{os.getpid()}."
    True
    """
    return f".{name}.{os.getpid()}."


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_litter(folder: str | Path, name: str) -> list[Path]:
    """Remove the temporary files and folders for ``name`` in ``folder`` whose writer process
    is gone (killed mid-write).

    They are the entries ``.<name>.<pid>.*.part``; those of a live process are kept, and an
    entry that cannot be removed is left silently.

    Parameters
    ----------
    folder : str or pathlib.Path
        The folder of the file being written (a missing folder has no litter).
    name : str
        The name of the file (or folder) being written.

    Returns
    -------
    list of pathlib.Path
        What was removed.

    Examples
    --------
    >>> from pathlib import Path
    >>> _ = Path(".result.csv.999999999.x.part").write_text("partial")  # no such process
    >>> [p.name for p in remove_litter(".", "result.csv")]
    ['.result.csv.999999999.x.part']
    """
    import shutil

    removed = []
    folder = Path(folder)
    if not folder.is_dir():
        return removed
    for path in folder.glob(f".{name}.*.part"):
        pid = path.name[len(name) + 2:].split(".", 1)[0]
        if pid.isdigit() and not _alive(int(pid)):
            try:
                shutil.rmtree(path) if path.is_dir() else path.unlink()
                removed.append(path)
            except OSError:
                pass
    return removed


def atomic_write(path: str | Path, write: Callable[[BinaryIO], None]) -> Path:
    """Write ``path`` through ``write(handle)`` on a temporary file in the same folder, then
    rename it into place (with the mode of :func:`file_mode`).

    Parameters
    ----------
    path : path
        The file; its folder is created if missing.
    write : callable
        Writes the content to the binary handle it is given.

    Returns
    -------
    pathlib.Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    remove_litter(path.parent, path.name)
    fd, tmp = tempfile.mkstemp(prefix=temporary_name_prefix(path.name), suffix=".part",
                               dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
