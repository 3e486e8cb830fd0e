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
from fmpy.model_description import ScalarVariable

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
    cause : str
        What the importer saw besides the FMU's messages (e.g. FMPy's exception when
        ``fmi2Instantiate`` returned NULL), or "".
    """

    def __init__(self, function: str, status: int, messages: Sequence["LogMessage"],
                 cause: str = ""):
        self.function, self.status, self.messages = function, status, list(messages)
        self.cause = cause
        reasons = "; ".join(m.text for m in self.messages if m.status >= 1) or \
            "the FMU logged no reason" + (f" ({cause})" if cause else "")
        label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
        super().__init__(f"{function} returned fmi2{label}: {reasons}")


@dataclass(frozen=True)
class LogMessage:
    """One message an FMU logged through the logger callback.

    Examples
    --------
    >>> LogMessage("OneBarTether", 3, "logStatusError", "theta is not finite").status
    3
    """

    #: the instance name the FMU gave
    instance: str
    #: the FMI status of the message: 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal
    status: int
    #: the log category (``logStatusError``, ``logEvents``, ... of the FMU's description)
    category: str
    #: the message, formatted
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
    >>> import spintether_fmu
    >>> fmu = ExtractedFMU(spintether_fmu.fmu_path("OneBarTether"))
    >>> with fmu.instantiate("CoSimulation") as inst:
    ...     inst.initialize({"inclination": 0.5})
    ...     inst.do_step(0.0, 0.1)
    ...     float(inst.get("theta"))
    0.0
    >>> fmu.close()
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
        """Whether the extracted folder still holds the description and, for every interface the
        FMU declares, its binary for this platform.

        Returns
        -------
        bool
            False when ``modelDescription.xml`` or a declared binary is missing (e.g. a
            temporary folder cleaned from outside).

        Examples
        --------
        >>> open_fmu("OneBarTether").intact()
        True
        """
        if not (self.unzipdir / "modelDescription.xml").is_file():
            return False
        md = self.model_description
        for impl in (md.modelExchange, md.coSimulation):
            if impl is not None and not (self.unzipdir / "binaries" / _PLATFORM /
                                         f"{impl.modelIdentifier}{_SHARED_LIB}").is_file():
                return False
        return True

    def variable(self, name: str) -> ScalarVariable:
        """The variable of the FMU's ``modelDescription.xml`` named ``name``.

        Parameters
        ----------
        name : str
            A variable name, e.g. ``"theta"`` or ``"der(theta)"``.

        Returns
        -------
        fmpy.model_description.ScalarVariable
            FMPy's description of the variable (value reference, causality, unit, ...).

        Raises
        ------
        KeyError
            The FMU has no variable of that name (the message names the model).

        Examples
        --------
        >>> open_fmu("OneBarTether").variable("theta").unit
        'rad'
        """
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
        """A new instance of this FMU, instantiated (``fmi2Instantiate``) and ready to initialize.

        Parameters
        ----------
        kind : {"ModelExchange", "CoSimulation"}
            The FMI interface.
        name : str, optional
            The instance name (default: the model identifier).
        logging_on : bool
            The ``loggingOn`` argument of ``fmi2Instantiate`` (debug logging of the categories
            that are not always reported).

        Returns
        -------
        FMUInstance
            Free it with :meth:`FMUInstance.free` or use it as a context manager.

        Raises
        ------
        ValueError
            ``kind`` is not one of the two, or the FMU does not support that interface.
        FMIError
            ``fmi2Instantiate`` failed.

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate("CoSimulation") as inst:
        ...     inst.kind
        'CoSimulation'
        """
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
    >>> fmu = cache.get("OneBarTether")
    >>> cache.get("OneBarTether") is fmu
    True
    """

    def __init__(self) -> None:
        self._entries: dict[str, ExtractedFMU] = {}
        self._lock = threading.Lock()

    def get(self, fmu: "str | Path | ExtractedFMU") -> ExtractedFMU:
        """The extracted FMU for a model identifier (built first when missing or stale), an
        ``.fmu`` path or folder, or an :class:`ExtractedFMU` (returned as it is).

        Parameters
        ----------
        fmu : str, pathlib.Path or ExtractedFMU
            What to open (see :func:`resolve_fmu`).

        Returns
        -------
        ExtractedFMU
            The held one while its archive is unchanged and its folder intact, else a fresh
            extraction (which replaces it in the cache).

        Raises
        ------
        FileNotFoundError
            Neither a file nor one of our models.
        FMUArchiveError
            The archive is unsafe or not an FMU.

        Examples
        --------
        >>> FMUCache().get("OneBarTether").model_description.modelName
        'OneBarTether'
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
    (:func:`spintether_fmu.registry.fmu_path`).

    Parameters
    ----------
    fmu : str or pathlib.Path
        A path of an ``.fmu`` file or extracted folder, or a model identifier of
        :func:`spintether_fmu.registry.models`.

    Returns
    -------
    pathlib.Path
        The existing path, or the built FMU of the model.

    Raises
    ------
    FileNotFoundError
        Neither an existing file or folder nor one of our models.

    Examples
    --------
    >>> resolve_fmu("OneBarTether").name
    'OneBarTether.fmu'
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
    demand), an ``.fmu`` path or folder, or an :class:`ExtractedFMU`, through ``cache``.

    Parameters
    ----------
    fmu : str, pathlib.Path or ExtractedFMU
        What to open (see :func:`resolve_fmu`).
    cache : FMUCache, optional
        Where extracted FMUs are kept (default: this process's :class:`FMUCache`).

    Returns
    -------
    ExtractedFMU
        Extracted once per archive version and shared by the callers of the same cache.

    Raises
    ------
    FileNotFoundError
        Neither a file nor one of our models.
    FMUArchiveError
        The archive is unsafe or not an FMU.

    Examples
    --------
    >>> open_fmu("OneBarTether") is open_fmu("OneBarTether")
    True
    """
    global _DEFAULT_CACHE
    if cache is None:
        if _DEFAULT_CACHE is None:
            _DEFAULT_CACHE = FMUCache()
        cache = _DEFAULT_CACHE
    return cache.get(fmu)


class FMUInstance:
    """One instance of an FMI 2.0 FMU (Model Exchange or Co-Simulation).

    Every failing call raises :class:`FMIError` carrying the FMU's own log messages;
    ``messages`` keeps everything the FMU logged. FMPy's other methods of ``FMU2Model`` /
    ``FMU2Slave`` (e.g. ``getInteger``, ``terminate``) are reachable as attributes, with the
    same error handling.

    Parameters
    ----------
    fmu : ExtractedFMU
        The extracted FMU (kept alive by the instance).
    kind : {"ModelExchange", "CoSimulation"}
        The FMI interface.
    name : str, optional
        The instance name (default: the model identifier).
    logging_on : bool
        The ``loggingOn`` argument of ``fmi2Instantiate``.

    Attributes
    ----------
    fmu : ExtractedFMU
        The FMU of the instance.
    kind : str
        ``"ModelExchange"`` or ``"CoSimulation"``.
    messages : list of LogMessage
        Everything the FMU logged, in order.
    n_states, n_event_indicators : int
        The numbers of continuous states and event indicators of the description.

    Raises
    ------
    ValueError
        ``kind`` is not one of the two, or the FMU does not support that interface.
    FMIError
        ``fmi2Instantiate`` failed.

    Examples
    --------
    >>> with open_fmu("OneBarTether").instantiate() as inst:
    ...     inst.initialize({"inclination": 0.5})
    ...     inst.n_states
    4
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
                raise FMIError("fmi2Instantiate", 3, self.messages[start:],
                               f"{type(exc).__name__}: {exc}") from exc
            raise

    def __getattr__(self, name):
        # any other method of FMPy's FMU2Model/FMU2Slave, with our error handling
        attr = getattr(self._fmu, name)
        if callable(attr):
            return lambda *a, **k: self._call(name, attr, *a, **k)
        return attr

    def vr(self, names: str | Iterable[str]) -> list[int]:
        """The value references of variables, by name.

        Parameters
        ----------
        names : str or iterable of str
            One name or several.

        Returns
        -------
        list of int
            One value reference per name (a list also for one name).

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate() as inst:
        ...     inst.vr(["theta", "phi"])
        [9, 10]
        """
        if isinstance(names, str):
            names = [names]
        return [self.fmu.variable(n).valueReference for n in names]

    # -- values ---------------------------------------------------------------------------

    def get(self, names: str | Sequence[str]) -> np.ndarray | float:
        """The values of Real variables, by name (``fmi2GetReal``), in their declared units.

        Parameters
        ----------
        names : str or sequence of str
            One name or several.

        Returns
        -------
        float or numpy.ndarray
            A float for one name, else an array in the order of ``names``.

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.
        FMIError
            ``fmi2GetReal`` failed.

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate() as inst:
        ...     inst.initialize({"inclination": 0.5})
        ...     inst.get("inclination"), inst.get(["theta", "phi"])
        (0.5, array([0., 0.]))
        """
        single = isinstance(names, str)
        values = self._call("fmi2GetReal", self._fmu.getReal, self.vr(names))
        return float(values[0]) if single else np.array(values)

    def set(self, values: dict[str, float]) -> None:
        """Set Real variables by name (``fmi2SetReal``), in their declared units.

        Parameters
        ----------
        values : dict of str to float
            Values by variable name (an empty dict makes no call).

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.
        FMIError
            The FMU refused a value (out of range, not settable now, ...); its message says
            why.

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate() as inst:
        ...     inst.initialize()
        ...     inst.set({"eps": 0.2})
        ...     inst.get("eps")
        0.2
        """
        if values:
            self._call("fmi2SetReal", self._fmu.setReal, self.vr(list(values)),
                       [float(v) for v in values.values()])

    def initialize(self, parameters: dict[str, float] | None = None, start_time: float = 0.0,
                   stop_time: float | None = None, tolerance: float | None = None) -> None:
        """Initialize the instance: ``fmi2SetupExperiment``, enter initialization mode, set the
        parameters, exit initialization mode; for Model Exchange, then the initial event
        iteration and continuous-time mode.

        Parameters
        ----------
        parameters : dict of str to float, optional
            Values set in initialization mode (parameters, inputs, exact start states), by
            name, in their declared units.
        start_time : float
            Start time, in FMU time.
        stop_time : float, optional
            Stop time, in FMU time (None: not defined).
        tolerance : float, optional
            The ``tolerance`` of ``fmi2SetupExperiment`` (None: not defined).

        Raises
        ------
        KeyError
            A name of ``parameters`` is not a variable of the FMU.
        FMIError
            An FMI call of the initialization failed (e.g. a parameter out of its range).

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate() as inst:
        ...     inst.initialize({"inclination": 0.5}, start_time=0.0, stop_time=1.0)
        """
        self._call("fmi2SetupExperiment", self._fmu.setupExperiment, tolerance=tolerance,
                   startTime=start_time, stopTime=stop_time)
        self._call("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)
        self.set(parameters or {})
        self._call("fmi2ExitInitializationMode", self._fmu.exitInitializationMode)
        if self.kind == "ModelExchange":
            self.event_update()
            self._call("fmi2EnterContinuousTimeMode", self._fmu.enterContinuousTimeMode)

    def event_update(self) -> bool:
        """The event iteration of Model Exchange, in event mode: ``fmi2NewDiscreteStates`` until
        no new iteration is needed.

        Returns
        -------
        bool
            The FMU's ``terminateSimulation`` flag.

        Raises
        ------
        FMIError
            ``fmi2NewDiscreteStates`` failed.

        Notes
        -----
        No example: it needs an instance in event mode; :meth:`initialize` calls it after
        initialization.
        """
        while True:
            info = self._call("fmi2NewDiscreteStates", self._fmu.newDiscreteStates)
            if info[1]:
                return True
            if not info[0]:
                return False

    # ME
    def states(self) -> np.ndarray:
        """The continuous states (``fmi2GetContinuousStates``, Model Exchange).

        Returns
        -------
        numpy.ndarray
            A copy, in the order of the FMU's derivatives (its ``ModelStructure``).

        Raises
        ------
        FMIError
            The call failed.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.states()
        array([0., 0., 0., 0.])
        >>> inst.free()
        """
        self._call("fmi2GetContinuousStates", self._fmu.getContinuousStates, self._x,
                   self.n_states)
        return np.ctypeslib.as_array(self._x)[: self.n_states].copy()

    def set_states(self, x: Sequence[float]) -> None:
        """Set the continuous states (``fmi2SetContinuousStates``, Model Exchange).

        Parameters
        ----------
        x : sequence of float
            One value per state, in the order of :meth:`states`.

        Raises
        ------
        ValueError
            ``x`` has not ``n_states`` entries.
        FMIError
            The FMU refused the states (e.g. a non-finite value).

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> inst.states()
        array([0.1, 0. , 0. , 0. ])
        >>> inst.free()
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (self.n_states,):
            raise ValueError(f"x has shape {x.shape}; the model has {self.n_states} states")
        self._x[: self.n_states] = x
        self._call("fmi2SetContinuousStates", self._fmu.setContinuousStates, self._x,
                   self.n_states)

    def derivatives(self) -> np.ndarray:
        """The state derivatives at the current time, states and inputs (``fmi2GetDerivatives``,
        Model Exchange).

        Returns
        -------
        numpy.ndarray
            A copy, in the order of :meth:`states`, in state units per unit of FMU time.

        Raises
        ------
        FMIError
            The FMU could not evaluate them (it logs why).

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> inst.derivatives().round(6)
        array([ 0.      ,  0.      , -0.298004,  0.      ])
        >>> inst.free()
        """
        self._call("fmi2GetDerivatives", self._fmu.getDerivatives, self._dx, self.n_states)
        return np.ctypeslib.as_array(self._dx)[: self.n_states].copy()

    def event_indicators(self) -> np.ndarray:
        """The event indicators (``fmi2GetEventIndicators``, Model Exchange): an event occurs
        where one changes sign.

        Returns
        -------
        numpy.ndarray
            A copy, ``n_event_indicators`` long (empty, without a call, when there are none).

        Raises
        ------
        FMIError
            The call failed.

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate() as inst:
        ...     inst.initialize()
        ...     inst.event_indicators()
        array([], dtype=float64)
        """
        if self.n_event_indicators == 0:
            return np.zeros(0)
        self._call("fmi2GetEventIndicators", self._fmu.getEventIndicators, self._z,
                   self.n_event_indicators)
        return np.ctypeslib.as_array(self._z)[: self.n_event_indicators].copy()

    def directional_derivative(self, unknowns: Sequence[str], knowns: Sequence[str],
                               seed: Sequence[float]) -> np.ndarray:
        """One directional derivative ``(d unknowns / d knowns) seed``
        (``fmi2GetDirectionalDerivative``), exact from the FMU.

        Parameters
        ----------
        unknowns : sequence of str
            Names of derivatives or outputs.
        knowns : sequence of str
            Names of states or inputs.
        seed : sequence of float
            The direction, one entry per known (in the knowns' units).

        Returns
        -------
        numpy.ndarray
            One entry per unknown.

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.
        FMIError
            The call failed.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> inst.directional_derivative(["der(theta_rate)"], ["theta"], [1.0]).round(6)
        array([-2.9402])
        >>> inst.free()
        """
        return np.array(self._call("fmi2GetDirectionalDerivative",
                                   self._fmu.getDirectionalDerivative, self.vr(unknowns),
                                   self.vr(knowns), [float(s) for s in seed]))

    def jacobian(self, unknowns: Sequence[str], knowns: Sequence[str]) -> np.ndarray:
        """The Jacobian ``d unknowns / d knowns``, column by column from directional
        derivatives.

        Parameters
        ----------
        unknowns : sequence of str
            Names of derivatives or outputs (the rows).
        knowns : sequence of str
            Names of states or inputs (the columns).

        Returns
        -------
        numpy.ndarray, shape (len(unknowns), len(knowns))
            The exact partial derivatives at the current point.

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.
        FMIError
            A directional derivative failed.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> inst.jacobian(["der(theta)", "der(theta_rate)"], ["theta", "theta_rate"]).round(4)
        array([[ 0.    ,  1.    ],
               [-2.9402,  0.    ]])
        >>> inst.free()
        """
        cols = []
        for j in range(len(knowns)):
            seed = np.zeros(len(knowns))
            seed[j] = 1.0
            cols.append(self.directional_derivative(unknowns, knowns, seed))
        return np.array(cols).T

    # -- fast access for inner loops: fixed variables, preallocated buffers -----------------

    @property
    def component(self) -> int:
        """The FMI ``fmi2Component`` of the instance, as an integer address (for :meth:`raw`
        calls).
        """
        return self._fmu.component

    def raw(self, function: str, *argtypes: type) -> Callable[..., int]:
        """An FMI function of the binary as a fresh ctypes function returning the status, for
        fast inner loops (first argument: the component, then ``argtypes``); FMPy's own
        bindings stay untouched.

        Parameters
        ----------
        function : str
            The exported C name, e.g. ``"fmi2GetReal"``.
        *argtypes : type
            The ctypes types of the arguments after the component.

        Returns
        -------
        callable
            A ``ctypes.CFUNCTYPE`` function; call it with :attr:`component` first. It returns
            the FMI status as an int and raises nothing (check the status).

        Raises
        ------
        AttributeError
            The binary does not export ``function``.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> terminate = inst.raw("fmi2Terminate")
        >>> terminate(inst.component)
        0
        >>> inst.free()
        """
        proto = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, *argtypes)
        return proto((function, self._fmu.dll))

    def real_reader(self, names: Sequence[str]) -> Callable[[], np.ndarray]:
        """A function returning the current values of ``names`` without per-call allocation
        (fixed value references, a preallocated buffer).

        Parameters
        ----------
        names : sequence of str
            Names of Real variables.

        Returns
        -------
        callable
            ``read() -> numpy.ndarray``: the values in the order of ``names``, a reused view
            of the buffer (copy it to keep it); raises :class:`FMIError` when ``fmi2GetReal``
            returns fmi2Discard or worse.

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> read = inst.real_reader(["theta", "jacobi"])
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> read().round(6)
        array([ 0.1    , -1.48505])
        >>> inst.free()
        """
        n = len(names)
        vrs = (ctypes.c_uint * max(n, 1))(*self.vr(names))
        buf = (ctypes.c_double * max(n, 1))()
        view = np.ctypeslib.as_array(buf)[:n]
        get_real = self.raw("fmi2GetReal", ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
        comp = self._fmu.component

        def read() -> np.ndarray:
            mark = len(self.messages)
            status = get_real(comp, vrs, n, buf)
            if status > 1:
                raise FMIError("fmi2GetReal", status, self.messages[mark:])
            return view

        return read

    def real_writer(self, names: Sequence[str]) -> Callable[[Sequence[float]], None]:
        """A function setting ``names`` to the values it is given, without per-call allocation
        (fixed value references, a preallocated buffer).

        Parameters
        ----------
        names : sequence of str
            Names of Real variables.

        Returns
        -------
        callable
            ``write(values) -> None``, ``values`` one per name in their order; raises
            :class:`FMIError` when ``fmi2SetReal`` returns fmi2Discard or worse.

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> write = inst.real_writer(["eps"])
        >>> write([0.2])
        >>> inst.get("eps")
        0.2
        >>> inst.free()
        """
        n = len(names)
        vrs = (ctypes.c_uint * max(n, 1))(*self.vr(names))
        buf = (ctypes.c_double * max(n, 1))()
        set_real = self.raw("fmi2SetReal", ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p)
        comp = self._fmu.component

        if n == 1:
            def write(values) -> None:
                buf[0] = values[0]
                mark = len(self.messages)
                status = set_real(comp, vrs, 1, buf)
                if status > 1:
                    raise FMIError("fmi2SetReal", status, self.messages[mark:])
        else:
            def write(values) -> None:
                buf[:n] = list(values)
                mark = len(self.messages)
                status = set_real(comp, vrs, n, buf)
                if status > 1:
                    raise FMIError("fmi2SetReal", status, self.messages[mark:])

        return write

    def jacobian_reader(self, unknowns: Sequence[str], knowns: Sequence[str]
                        ) -> Callable[[], np.ndarray]:
        """A function returning the Jacobian ``d unknowns / d knowns`` at the current point,
        as :meth:`jacobian` (one ``fmi2GetDirectionalDerivative`` per known, exact) without
        its per-call conversions (fixed value references and seeds, a preallocated buffer).

        Parameters
        ----------
        unknowns, knowns : sequence of str
            The rows and the columns, as for :meth:`jacobian`.

        Returns
        -------
        callable
            ``read() -> numpy.ndarray (len(unknowns), len(knowns))``, a reused view of the
            buffer (copy it to keep it); raises :class:`FMIError` when a directional
            derivative returns fmi2Discard or worse.

        Raises
        ------
        KeyError
            A name is not a variable of the FMU.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> read = inst.jacobian_reader(["der(theta)", "der(theta_rate)"],
        ...                             ["theta", "theta_rate"])
        >>> np.array_equal(read(), inst.jacobian(["der(theta)", "der(theta_rate)"],
        ...                                      ["theta", "theta_rate"]))
        True
        """
        n, k = len(unknowns), len(knowns)
        rows = (ctypes.c_uint * max(n, 1))(*self.vr(unknowns))
        cols = [(ctypes.c_uint * 1)(vr) for vr in self.vr(knowns)]
        seed = (ctypes.c_double * 1)(1.0)
        buf = (ctypes.c_double * max(n * k, 1))()
        view = np.ctypeslib.as_array(buf)[: n * k].reshape(k, n).T
        size = ctypes.c_size_t
        derivative = self.raw("fmi2GetDirectionalDerivative", ctypes.c_void_p, size,
                              ctypes.c_void_p, size, ctypes.c_void_p, ctypes.c_void_p)
        comp = self._fmu.component
        # column j of the Jacobian lands in row j of the buffer
        outs = [ctypes.byref(buf, j * n * ctypes.sizeof(ctypes.c_double)) for j in range(k)]

        def read() -> np.ndarray:
            mark = len(self.messages)
            for col, out in zip(cols, outs):
                status = derivative(comp, rows, n, col, 1, seed, out)
                if status > 1:
                    raise FMIError("fmi2GetDirectionalDerivative", status,
                                   self.messages[mark:])
            return view

        return read

    # FMU state
    def get_state(self) -> ctypes.c_void_p:
        """A copy of the instance's whole state (``fmi2GetFMUstate``), to return to later.

        Returns
        -------
        ctypes.c_void_p
            The FMU state; free it with :meth:`free_state`.

        Raises
        ------
        FMIError
            The call failed.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> inst.set_states([0.1, 0.0, 0.0, 0.0])
        >>> saved = inst.get_state()
        >>> inst.set_states([0.0, 0.0, 0.0, 0.0])
        >>> inst.set_state(saved)
        >>> inst.states()
        array([0.1, 0. , 0. , 0. ])
        >>> inst.free_state(saved)
        >>> inst.free()
        """
        return self._call("fmi2GetFMUstate", self._fmu.getFMUstate)

    def set_state(self, state: ctypes.c_void_p) -> None:
        """Return the instance to a state of :meth:`get_state` or :meth:`deserialize_state`
        (``fmi2SetFMUstate``).

        Parameters
        ----------
        state : ctypes.c_void_p
            An FMU state of this FMU, not freed.

        Raises
        ------
        FMIError
            The call failed.

        Notes
        -----
        Example: see :meth:`get_state`.
        """
        self._call("fmi2SetFMUstate", self._fmu.setFMUstate, state)

    def free_state(self, state: ctypes.c_void_p) -> None:
        """Free an FMU state of :meth:`get_state` or :meth:`deserialize_state`
        (``fmi2FreeFMUstate``).

        Parameters
        ----------
        state : ctypes.c_void_p
            The FMU state; it must not be used afterwards.

        Raises
        ------
        FMIError
            The call failed.

        Notes
        -----
        Example: see :meth:`get_state`.
        """
        self._call("fmi2FreeFMUstate", self._fmu.freeFMUstate, state)

    def serialize_state(self, state: ctypes.c_void_p) -> bytes:
        """An FMU state as bytes (``fmi2SerializeFMUstate``), to store or send to another
        process.

        Parameters
        ----------
        state : ctypes.c_void_p
            An FMU state of :meth:`get_state`.

        Returns
        -------
        bytes
            The serialized state; :meth:`deserialize_state` turns it back into an FMU state.

        Raises
        ------
        FMIError
            The call failed.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.initialize()
        >>> saved = inst.get_state()
        >>> data = inst.serialize_state(saved)
        >>> copy = inst.deserialize_state(data)
        >>> inst.set_state(copy)
        >>> inst.free_state(saved); inst.free_state(copy)
        >>> inst.free()
        """
        return bytes(self._call("fmi2SerializeFMUstate", self._fmu.serializeFMUstate, state))

    def deserialize_state(self, data: bytes) -> ctypes.c_void_p:
        """An FMU state from bytes of :meth:`serialize_state` (``fmi2DeSerializeFMUstate``).

        Parameters
        ----------
        data : bytes
            A serialized state of the same FMU.

        Returns
        -------
        ctypes.c_void_p
            A new FMU state; free it with :meth:`free_state`.

        Raises
        ------
        FMIError
            The FMU refused the bytes (e.g. of another model or build).

        Notes
        -----
        Example: see :meth:`serialize_state`.
        """
        return self._call("fmi2DeSerializeFMUstate", self._fmu.deSerializeFMUstate,
                          bytes(data))

    def do_step(self, t: float, h: float) -> None:
        """One Co-Simulation communication step (``fmi2DoStep``) from ``t`` to ``t + h``.

        Parameters
        ----------
        t : float
            The current communication point, in FMU time.
        h : float
            The communication step size, in FMU time (> 0).

        Raises
        ------
        FMIError
            The step failed or was discarded (the FMU logs why).

        Examples
        --------
        >>> with open_fmu("OneBarTether").instantiate("CoSimulation") as inst:
        ...     inst.initialize()
        ...     inst.do_step(0.0, 0.5)
        ...     inst.do_step(0.5, 0.5)
        """
        self._call("fmi2DoStep", self._fmu.doStep, currentCommunicationPoint=t,
                   communicationStepSize=h)

    def free(self) -> None:
        """Free the instance (``fmi2FreeInstance``); a second call does nothing. Leaving a
        ``with`` block calls it.

        Examples
        --------
        >>> inst = open_fmu("OneBarTether").instantiate()
        >>> inst.free()
        >>> inst.free()
        """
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
