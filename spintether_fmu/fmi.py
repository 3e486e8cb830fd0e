"""A thin handle on an FMI 2.0 FMU through FMPy's low-level API: variables by name, the
FMU's log messages kept, and errors that say what the FMU said.

This is what the master, the analyses and the tests use to talk to an FMU; it works for any
FMI 2.0 FMU, ours or not.
"""

from __future__ import annotations

import ctypes
import itertools
import os
import shutil
import tempfile
import threading
import weakref
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from fmpy import platform as _PLATFORM
from fmpy import read_model_description
from fmpy import sharedLibraryExtension as _SHARED_LIB
from fmpy.fmi1 import FMICallException, printLogMessage
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)

from .checks import choice

__all__ = ["FMIError", "LogMessage", "ExtractedFMU", "FMUInstance", "FMUArchiveError",
           "FMUCache", "check_archive", "open_fmu", "resolve_fmu"]

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
#: FMPy's constructors chdir into the binaries folder and back: one thread at a time
_LOAD_LOCK = threading.Lock()


class FMIError(RuntimeError):
    """An FMI call returned fmi2Error/fmi2Fatal (or fmi2Discard where that is a failure).

    Attributes
    ----------
    function : str
    status : int
    messages : list of LogMessage
        What the FMU logged during the call.
    """

    def __init__(self, function: str, status: int, messages: Sequence["LogMessage"]):
        self.function, self.status, self.messages = function, status, list(messages)
        reasons = "; ".join(m.text for m in self.messages if m.status >= 1) or \
            "the FMU logged no reason"
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        super().__init__(f"{function} returned fmi2{label}: {reasons}")


@dataclass(frozen=True)
class LogMessage:
    instance: str
    status: int
    category: str
    text: str


class FMUArchiveError(ValueError):
    """An ``.fmu`` that is not a ZIP archive, or whose entries are unsafe to extract."""


#: the largest total size of the entries extracted from one FMU (modelDescription.xml,
#: this platform's binary, resources/): a guard against ZIP bombs. Override with the
#: environment variable ``SPINTETHER_MAX_FMU_BYTES`` or the ``max_bytes`` argument.
MAX_UNPACKED_BYTES = 256 * 2**20


def _size_limit(max_bytes: int | None) -> int:
    if max_bytes is not None:
        return int(max_bytes)
    env = os.environ.get("SPINTETHER_MAX_FMU_BYTES")
    if env:
        try:
            value = int(env)
        except ValueError:
            raise FMUArchiveError(f"SPINTETHER_MAX_FMU_BYTES = {env!r} is not a whole number "
                                  "of bytes") from None
        if value <= 0:
            raise FMUArchiveError(f"SPINTETHER_MAX_FMU_BYTES = {env!r} must be > 0")
        return value
    return MAX_UNPACKED_BYTES


def _needed(name: str) -> bool:
    """The entries an importer needs: the description, this platform's binary folder and
    the resources (FMPy passes their location to fmi2Instantiate). Sources, documentation
    and other platforms' binaries stay in the archive."""
    return (name == "modelDescription.xml" or name.startswith(f"binaries/{_PLATFORM}/")
            or name.startswith("resources/"))


def check_archive(path: str | Path, max_bytes: int | None = None) -> list[str]:
    """The entries of an FMU archive to extract, after refusing (before anything is
    extracted) an archive with an entry that could land outside the extraction folder or
    is not a plain file: an absolute path, a drive or device name, a backslash, a ``..``
    component, a NUL character, a symbolic link; or entries to extract whose total size
    is above the limit (:data:`MAX_UNPACKED_BYTES`). (FMPy's ``extract`` refuses absolute
    paths and drive letters; ``zipfile`` silently rewrites ``..`` entries.)

    Parameters
    ----------
    path : path
        The ``.fmu`` file.
    max_bytes : int, optional
        The size limit (default: :data:`MAX_UNPACKED_BYTES` or ``$SPINTETHER_MAX_FMU_BYTES``).

    Returns
    -------
    list of str
        Names of the entries that :class:`ExtractedFMU` extracts.

    Raises
    ------
    FMUArchiveError
    """
    import stat
    import zipfile

    limit = _size_limit(max_bytes)
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as exc:
        raise FMUArchiveError(f"{path} is not an FMU (a ZIP archive): {exc}") from None
    with zf:
        total, names = 0, []
        for info in zf.infolist():
            name = info.filename
            why = None
            if name.startswith("/") or "\\" in name or ":" in name:
                why = "an absolute path, a drive or device name, or a backslash"
            elif ".." in name.split("/"):
                why = "a '..' component"
            elif "\0" in name:
                why = "a NUL character"
            elif stat.S_ISLNK(info.external_attr >> 16):
                why = "a symbolic link"
            if why:
                raise FMUArchiveError(f"{path}: the entry {name!r} has {why}; the FMU is "
                                      "refused (nothing was extracted)")
            if _needed(name):
                total += info.file_size
                names.append(name)
        if "modelDescription.xml" not in names:
            raise FMUArchiveError(f"{path} has no modelDescription.xml: not an FMU")
        if total > limit:
            raise FMUArchiveError(f"{path} would unpack to {total} bytes (more than the "
                                  f"limit of {limit}; raise SPINTETHER_MAX_FMU_BYTES to "
                                  "accept it); the FMU is refused")
    return names


def _remove_folder(folder: str, owner_pid: int) -> None:
    # a forked child inherits the parent's objects: only the extracting process deletes
    if os.getpid() == owner_pid:
        shutil.rmtree(folder, ignore_errors=True)


class ExtractedFMU:
    """An FMU unpacked once, whose instances can be created many times.

    Lifetime: an ``ExtractedFMU`` made from an ``.fmu`` archive owns its temporary folder
    and deletes it when it is closed or garbage-collected (``weakref.finalize``), never
    while an instance of it is alive (instances hold a reference). Copies never own:
    a pickled copy (sent to a worker process) refers to the same folder, and re-extracts
    the archive into a folder of its own only where that folder does not exist (another
    machine); a folder given as ``path`` is never deleted.

    Parameters
    ----------
    path : path
        The ``.fmu`` file (or an already extracted folder).
    max_bytes : int, optional
        Size limit of what is extracted (see :func:`check_archive`).

    Raises
    ------
    FileNotFoundError
        No file or folder at ``path``.
    FMUArchiveError
        The archive is unsafe, too large or not an FMU.

    Examples
    --------
    >>> fmu = ExtractedFMU(spintether_fmu.fmu_path("OneBarTether"))   # doctest: +SKIP
    >>> with fmu.instantiate("CoSimulation") as inst:                  # doctest: +SKIP
    ...     inst.initialize({"inclination": 0.5})
    """

    def __init__(self, path: str | Path, max_bytes: int | None = None, *,
                 _folder: str | Path | None = None):
        self.path = Path(path)
        self._finalizer = None
        if _folder is not None:                 # a copy: the owner's folder, not owned
            self.unzipdir = Path(_folder)
        elif self.path.is_dir():
            self.unzipdir = self.path.resolve()     # FMPy's resource URI needs it absolute
        elif not self.path.exists():
            raise FileNotFoundError(f"no FMU at {self.path}")
        else:
            names = check_archive(self.path, max_bytes)
            folder = tempfile.mkdtemp(prefix="spintether-fmu-")
            self._finalizer = weakref.finalize(self, _remove_folder, folder, os.getpid())
            try:
                import zipfile
                with zipfile.ZipFile(self.path) as zf:
                    zf.extractall(folder, members=names)
            except BaseException:
                self._finalizer()
                raise
            self.unzipdir = Path(folder)
            self._stamp = _stamp(self.path)
        self.model_description = read_model_description(str(self.unzipdir))
        self.variables = {v.name: v for v in self.model_description.modelVariables}

    @property
    def owner(self) -> bool:
        """Whether this object deletes its folder when closed."""
        return self._finalizer is not None and self._finalizer.alive

    def intact(self) -> bool:
        """Whether the extracted folder still holds the description and, for every
        interface the FMU declares, its binary for this platform."""
        if not (self.unzipdir / "modelDescription.xml").is_file():
            return False
        md = self.model_description
        for impl in (md.modelExchange, md.coSimulation):
            if impl is not None and not (self.unzipdir / "binaries" / _PLATFORM /
                                         f"{impl.modelIdentifier}{_SHARED_LIB}").is_file():
                return False
        return True

    def variable(self, name: str):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.model_description.modelName} has no variable {name!r}") \
                from None

    def close(self) -> None:
        """Delete the extracted folder if this object owns it (instances must be freed
        first)."""
        if self._finalizer is not None:
            self._finalizer()

    def __reduce__(self):
        return (_copy_of, (str(self.path), str(self.unzipdir)))

    def __repr__(self) -> str:
        return (f"ExtractedFMU({str(self.path)!r}, folder={str(self.unzipdir)!r}"
                f"{', owner' if self.owner else ''})")

    def instantiate(self, kind: str = "ModelExchange", name: str | None = None,
                    logging_on: bool = False) -> "FMUInstance":
        """A new :class:`FMUInstance` of this FMU (``kind``: ``"ModelExchange"`` or
        ``"CoSimulation"``)."""
        return FMUInstance(self, kind=kind, name=name, logging_on=logging_on)


def _stamp(path: Path) -> tuple[int, int, int]:
    st = path.stat()
    return (st.st_mtime_ns, st.st_size, st.st_ino)


def _copy_of(path: str, folder: str) -> ExtractedFMU:
    # unpickling: the same folder if it is there (same machine), else a new extraction
    if (Path(folder) / "modelDescription.xml").is_file():
        return ExtractedFMU(path, _folder=folder)
    return ExtractedFMU(path)


class FMUCache:
    """Extracted FMUs by model identifier or path, each extracted once and handed out
    again only while it is still valid: its archive unchanged (modification time, size,
    inode: a rebuilt FMU is extracted afresh) and its folder intact.

    Examples
    --------
    >>> cache = FMUCache()
    >>> fmu = cache.get("OneBarTether")          # doctest: +SKIP
    >>> cache.get("OneBarTether") is fmu         # doctest: +SKIP
    True
    """

    def __init__(self) -> None:
        self._entries: dict[str, ExtractedFMU] = {}
        self._lock = threading.Lock()

    def get(self, fmu: "str | Path | ExtractedFMU") -> ExtractedFMU:
        """The extracted FMU for a model identifier (built first when missing or stale),
        an ``.fmu`` path or folder, or an :class:`ExtractedFMU` (returned as it is).

        Raises
        ------
        FileNotFoundError
            Neither a file nor one of our models.
        FMUArchiveError
            The archive is unsafe or not an FMU.
        """
        if isinstance(fmu, ExtractedFMU):
            return fmu
        path = resolve_fmu(fmu)
        key = str(path.resolve())
        with self._lock:
            held = self._entries.get(key)
            if held is not None and held.intact() and (
                    path.is_dir() or getattr(held, "_stamp", None) == _stamp(path)):
                return held
            fresh = ExtractedFMU(path)
            self._entries[key] = fresh        # the stale one is deleted once unused
            return fresh

    def clear(self) -> None:
        """Forget every entry (each folder is deleted once nothing uses it)."""
        with self._lock:
            self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)


def resolve_fmu(fmu: "str | Path") -> Path:
    """The ``.fmu`` path (or folder) of a model identifier or path: a path that exists is
    taken as it is; one of our model identifiers is built on demand
    (:func:`spintether_fmu.fmu_path`).

    Raises
    ------
    FileNotFoundError
        Neither an existing file or folder nor one of our models.
    """
    path = Path(fmu)
    if path.exists():
        return path
    if path.suffix == ".fmu" or len(path.parts) > 1:
        raise FileNotFoundError(f"no FMU at {path}")
    from .registry import fmu_path, models

    known = models()
    if str(fmu) in known:
        return fmu_path(str(fmu))
    raise FileNotFoundError(f"{str(fmu)!r} is neither an FMU file nor one of our models "
                            f"({', '.join(known)})")


_DEFAULT_CACHE: FMUCache | None = None


def open_fmu(fmu: "str | Path | ExtractedFMU", cache: FMUCache | None = None
             ) -> ExtractedFMU:
    """The one loader of FMUs: an :class:`ExtractedFMU` from a model identifier (built on
    demand), an ``.fmu`` path or folder, or an :class:`ExtractedFMU`, through ``cache``
    (default: this process's :class:`FMUCache`).

    Raises
    ------
    FileNotFoundError, FMUArchiveError
    """
    global _DEFAULT_CACHE
    if cache is None:
        if _DEFAULT_CACHE is None:
            _DEFAULT_CACHE = FMUCache()
        cache = _DEFAULT_CACHE
    return cache.get(fmu)


class FMUInstance:
    """One instance of an FMU (Model Exchange or Co-Simulation).

    Every failing call raises :class:`FMIError` carrying the FMU's own log messages;
    ``messages`` keeps everything the FMU logged.
    """

    def __init__(self, fmu: ExtractedFMU, kind: str = "ModelExchange",
                 name: str | None = None, logging_on: bool = False):
        md = fmu.model_description
        choice("kind", kind, ("ModelExchange", "CoSimulation"))
        impl = md.modelExchange if kind == "ModelExchange" else md.coSimulation
        if impl is None:
            raise ValueError(f"{md.modelName} does not support {kind}")
        self.fmu, self.kind = fmu, kind
        self.messages: list[LogMessage] = []
        self._mark = 0
        cls = FMU2Model if kind == "ModelExchange" else FMU2Slave
        with _LOAD_LOCK:     # FMPy changes the process's working directory while loading
            self._fmu = cls(guid=md.guid, unzipDirectory=str(fmu.unzipdir),
                            modelIdentifier=impl.modelIdentifier,
                            instanceName=name or impl.modelIdentifier)
        self._callbacks = fmi2CallbackFunctions()
        # one process-wide logger that routes by componentEnvironment (see _dispatch_log)
        self._env_id = next(_ENV_IDS)
        _INSTANCES[self._env_id] = weakref.ref(self)
        self._callbacks.logger = _DISPATCH
        self._callbacks.componentEnvironment = self._env_id
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(_calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(_free)
        try:
            from fmpy.logging import addLoggerProxy
            addLoggerProxy(ctypes.byref(self._callbacks))
        except Exception:      # pragma: no cover - messages then keep their format codes
            pass
        self.n_states = md.numberOfContinuousStates
        self.n_event_indicators = md.numberOfEventIndicators
        self._call("instantiate", self._fmu.instantiate, callbacks=self._callbacks,
                   loggingOn=logging_on)
        self._x = (ctypes.c_double * max(self.n_states, 1))()
        self._dx = (ctypes.c_double * max(self.n_states, 1))()
        self._z = (ctypes.c_double * max(self.n_event_indicators, 1))()
        self._freed = False

    # -- plumbing -------------------------------------------------------------------------

    def _log(self, env, instance, status, category, message):
        decode = lambda b: b.decode("utf-8", "replace") if b else ""
        self.messages.append(LogMessage(decode(instance), int(status), decode(category),
                                        decode(message)))

    def _call(self, function: str, f, *args, **kwargs):
        start = len(self.messages)
        try:
            return f(*args, **kwargs)
        except FMICallException as exc:
            status = 3 if "status 3" in str(exc) else 4 if "status 4" in str(exc) else 2
            raise FMIError(function, status, self.messages[start:]) from None
        except Exception as exc:
            if function == "instantiate":
                raise FMIError("fmi2Instantiate", 3, self.messages[start:]) from exc
            raise

    def __getattr__(self, name):
        # any other method of FMPy's FMU2Model/FMU2Slave, with our error handling
        attr = getattr(self._fmu, name)
        if callable(attr):
            return lambda *a, **k: self._call(name, attr, *a, **k)
        return attr

    def vr(self, names: str | Iterable[str]) -> list[int]:
        """Value references of variables by name."""
        if isinstance(names, str):
            names = [names]
        return [self.fmu.variable(n).valueReference for n in names]

    # -- values ---------------------------------------------------------------------------

    def get(self, names: str | Sequence[str]) -> np.ndarray | float:
        """Values of Real variables by name (a float for one name)."""
        single = isinstance(names, str)
        values = self._call("fmi2GetReal", self._fmu.getReal, self.vr(names))
        return float(values[0]) if single else np.array(values)

    def set(self, values: dict[str, float]) -> None:
        """Set Real variables by name."""
        if values:
            self._call("fmi2SetReal", self._fmu.setReal, self.vr(list(values)),
                       [float(v) for v in values.values()])

    def initialize(self, parameters: dict[str, float] | None = None, start_time: float = 0.0,
                   stop_time: float | None = None, tolerance: float | None = None) -> None:
        """setupExperiment, parameters, enter/exit initialization mode (ME: then
        continuous-time mode after the initial event iteration)."""
        self._call("fmi2SetupExperiment", self._fmu.setupExperiment, tolerance=tolerance,
                   startTime=start_time, stopTime=stop_time)
        self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)
        self.set(parameters or {})
        self._call("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)
        if self.kind == "ModelExchange":
            self.event_update()
            self._call("fmi2EnterContinuousTimeMode", self._fmu.enterContinuousTimeMode)

    def event_update(self) -> bool:
        """Event iteration (ME, in event mode); returns terminateSimulation."""
        while True:
            info = self._call("fmi2NewDiscreteStates", self._fmu.newDiscreteStates)
            if info[1]:
                return True
            if not info[0]:
                return False

    # ME
    def states(self) -> np.ndarray:
        self._call("fmi2GetContinuousStates", self._fmu.getContinuousStates, self._x,
                   self.n_states)
        return np.ctypeslib.as_array(self._x)[: self.n_states].copy()

    def set_states(self, x: Sequence[float]) -> None:
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_states,):
            raise ValueError(f"x has shape {x.shape}; the model has {self.n_states} states")
        self._x[: self.n_states] = x
        self._call("fmi2SetContinuousStates", self._fmu.setContinuousStates, self._x,
                   self.n_states)

    def derivatives(self) -> np.ndarray:
        self._call("fmi2GetDerivatives", self._fmu.getDerivatives, self._dx, self.n_states)
        return np.ctypeslib.as_array(self._dx)[: self.n_states].copy()

    def event_indicators(self) -> np.ndarray:
        if self.n_event_indicators == 0:
            return np.zeros(0)
        self._call("fmi2GetEventIndicators", self._fmu.getEventIndicators, self._z,
                   self.n_event_indicators)
        return np.ctypeslib.as_array(self._z)[: self.n_event_indicators].copy()

    def directional_derivative(self, unknowns: Sequence[str], knowns: Sequence[str],
                               seed: Sequence[float]) -> np.ndarray:
        return np.array(self._call("fmi2GetDirectionalDerivative",
                                   self._fmu.getDirectionalDerivative, self.vr(unknowns),
                                   self.vr(knowns), [float(s) for s in seed]))

    def jacobian(self, unknowns: Sequence[str], knowns: Sequence[str]) -> np.ndarray:
        """d unknowns / d knowns, column by column from directional derivatives."""
        cols = []
        for j in range(len(knowns)):
            seed = np.zeros(len(knowns))
            seed[j] = 1.0
            cols.append(self.directional_derivative(unknowns, knowns, seed))
        return np.array(cols).T

    # -- fast access for inner loops: fixed variables, preallocated buffers -----------------

    @property
    def component(self) -> int:
        return self._fmu.component

    def raw(self, function: str, *argtypes):
        """An FMI function of the binary as a fresh ctypes function returning the status
        (first argument: the component, then ``argtypes``); FMPy's own bindings stay
        untouched."""
        proto = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, *argtypes)
        return proto((function, self._fmu.dll))

    def real_reader(self, names: Sequence[str]) -> Callable[[], np.ndarray]:
        """A function returning the current values of ``names`` (a reused numpy view:
        copy it to keep it)."""
        n = len(names)
        vrs = (ctypes.c_uint * max(n, 1))(*self.vr(names))
        buf = (ctypes.c_double * max(n, 1))()
        view = np.ctypeslib.as_array(buf)[:n]
        get_real = self.raw("fmi2GetReal", ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
        comp = self._fmu.component

        def read() -> np.ndarray:
            mark = len(self.messages)
            if get_real(comp, vrs, n, buf) > 1:
                raise FMIError("fmi2GetReal", 3, self.messages[mark:])
            return view

        return read

    def real_writer(self, names: Sequence[str]) -> Callable[[Sequence[float]], None]:
        """A function setting ``names`` to the given values."""
        n = len(names)
        vrs = (ctypes.c_uint * max(n, 1))(*self.vr(names))
        buf = (ctypes.c_double * max(n, 1))()
        set_real = self.raw("fmi2SetReal", ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
        comp = self._fmu.component

        if n == 1:
            def write(values) -> None:
                buf[0] = values[0]
                mark = len(self.messages)
                if set_real(comp, vrs, 1, buf) > 1:
                    raise FMIError("fmi2SetReal", 3, self.messages[mark:])
        else:
            def write(values) -> None:
                buf[:n] = list(values)
                mark = len(self.messages)
                if set_real(comp, vrs, n, buf) > 1:
                    raise FMIError("fmi2SetReal", 3, self.messages[mark:])

        return write

    # FMU state
    def get_state(self):
        return self._call("fmi2GetFMUstate", self._fmu.getFMUstate)

    def set_state(self, state) -> None:
        self._call("fmi2SetFMUstate", self._fmu.setFMUstate, state)

    def free_state(self, state) -> None:
        self._call("fmi2FreeFMUstate", self._fmu.freeFMUstate, state)

    def serialize_state(self, state) -> bytes:
        return bytes(self._call("fmi2SerializeFMUstate", self._fmu.serializeFMUstate, state))

    def deserialize_state(self, data: bytes):
        return self._call("fmi2DeSerializeFMUstate", self._fmu.deSerializeFMUstate,
                          bytes(data))

    def do_step(self, t: float, h: float) -> None:
        self._call("fmi2DoStep", self._fmu.doStep, currentCommunicationPoint=t,
                   communicationStepSize=h)

    def free(self) -> None:
        if not self._freed:
            self._freed = True
            self._fmu.freeInstance()
            _INSTANCES.pop(self._env_id, None)

    def __enter__(self) -> "FMUInstance":
        return self

    def __exit__(self, *exc) -> None:
        self.free()


# FMPy's logger proxy (it formats the variadic message) keeps ONE target logger for the
# whole process: the last one registered, FMPy's own default included. A logger per
# instance would then receive every instance's messages, and crash the process once its
# instance is gone. So every instance registers the same permanent dispatcher, which
# routes each message by componentEnvironment to its instance (else FMPy's printing).
_INSTANCES: dict[int, "weakref.ref[FMUInstance]"] = {}
_ENV_IDS = itertools.count(1)


def _dispatch_log(env, instance, status, category, message):
    ref = _INSTANCES.get(env or 0)
    target = ref() if ref is not None else None
    if target is not None:
        target._log(env, instance, status, category, message)
    else:
        printLogMessage(env, instance, status, category, message)


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch_log)

_libc = ctypes.CDLL(None)
_libc.calloc.restype = ctypes.c_void_p
_libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
_libc.free.argtypes = [ctypes.c_void_p]


def _calloc(n, size):
    return _libc.calloc(n, size)


def _free(ptr):
    _libc.free(ptr)
