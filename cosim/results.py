"""Results of a co-simulation run: named time series, events, controller logs, metadata;
CSV (the FMPy/fmusim convention) and a self-describing binary format (``.npz``)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spintether_fmu.files import atomic_write

__all__ = ["Event", "ControllerLog", "Result", "atomic_write"]


@dataclass(frozen=True)
class Event:
    """Something that happened at ``time``: a state event, a time event, a failure.

    Parameters
    ----------
    time : float
        When it happened (FMU time units, seconds for our tether models).
    source : str
        What reported it: an FMU instance or controller name, or ``"master"``.
    kind : str
        What it was, e.g. ``"state"``, ``"time"`` or ``"failure"``.
    detail : str
        A human-readable description (default empty).

    Examples
    --------
    >>> from spintether_fmu.cosim.results import Event
    >>> Event(12.5, "tether", "failure", "fmi2Error in doStep")
    Event(time=12.5, source='tether', kind='failure', detail='fmi2Error in doStep')
    """

    time: float
    source: str
    kind: str
    detail: str = ""


@dataclass
class ControllerLog:
    """Every sample of one controller: times, what it measured, what it commanded.

    The master appends one entry to each list at every controller sample.

    Parameters
    ----------
    name : str
        The controller's name in the run.
    period : float
        Its sample period (FMU time units).
    times : list of float
        Sample times (FMU time units).
    measurements : dict of str to list of float
        Measured values by key (the FMU output it reads), one per sample, in the
        variable's unit.
    commands : dict of str to list of float
        Commanded values by key (the FMU input it drives), one per sample.
    step_seconds : list of float
        Wall-clock time each ``step`` call took (s).

    Examples
    --------
    >>> from spintether_fmu.cosim.results import ControllerLog
    >>> log = ControllerLog("lqr", 0.5, times=[0.0, 0.5], commands={"current": [0.1, 0.2]})
    >>> sorted(log.as_arrays())
    ['commanded.current', 'step_seconds', 'time']
    """

    name: str
    period: float
    times: list[float] = field(default_factory=list)
    measurements: dict[str, list[float]] = field(default_factory=dict)
    commands: dict[str, list[float]] = field(default_factory=dict)
    step_seconds: list[float] = field(default_factory=list)

    def as_arrays(self) -> dict[str, np.ndarray]:
        """The log as arrays, as :meth:`Result.save` stores it.

        Returns
        -------
        dict of str to ndarray
            ``"time"``, ``"measured.<key>"`` and ``"commanded.<key>"`` per key, and
            ``"step_seconds"``.
        """
        out = {"time": np.asarray(self.times)}
        out.update({f"measured.{k}": np.asarray(v) for k, v in self.measurements.items()})
        out.update({f"commanded.{k}": np.asarray(v) for k, v in self.commands.items()})
        out["step_seconds"] = np.asarray(self.step_seconds)
        return out


class Result:
    """A run's results: recorded time series, events, controller logs, metadata.

    The master creates it and fills it row by row (:meth:`record`); read the series by
    name (``result["fmu.variable"]``, or a unique bare ``result["variable"]``).

    Parameters
    ----------
    names : sequence of str
        The recorded series, ``"<fmu>.<variable>"``, in row order.
    units : dict of str to str, optional
        Unit of each series (e.g. ``"rad"``), by name.
    descriptions : dict of str to str, optional
        Description of each series, by name.

    Attributes
    ----------
    names : list of str
        The recorded series, in row order.
    time : ndarray
        Output times.
    series : dict of str to ndarray
        One array per recorded variable, named ``"<fmu>.<variable>"``.
    units, descriptions : dict of str to str
    events : list of Event
    controllers : dict of str to ControllerLog
    metadata : dict
        Solver settings, wall time, counts of FMI calls and samples.
    status : str
        ``"completed"`` or ``"failed"``; a failed run keeps everything up to ``failure``.
    failure : dict or None
        ``{"time", "source", "reason"}`` of a failed run.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.results import Result
    >>> res = Result(["tether.theta"], units={"tether.theta": "rad"})
    >>> for t in (0.0, 1.0, 2.0):
    ...     res.record(t, np.array([t ** 2]))
    >>> res.final("theta"), res.at("theta", 1.5), res.max("theta", before=1.0)
    (4.0, 2.5, 1.0)
    """

    def __init__(self, names: Sequence[str], units: dict[str, str] | None = None,
                 descriptions: dict[str, str] | None = None):
        self.names = list(names)
        self._blocks: list[np.ndarray] = []      # rows [t, values...], filled in order
        self._filled = 0                          # rows used in the last block
        self._frozen: dict[str, np.ndarray] | None = None
        self.units = dict(units or {})
        self.descriptions = dict(descriptions or {})
        self.events: list[Event] = []
        self.controllers: dict[str, ControllerLog] = {}
        self.metadata: dict[str, Any] = {}
        self.status = "running"
        self.failure: dict[str, Any] | None = None

    # -- recording (used by the master) ---------------------------------------------------

    def record(self, t: float, row: np.ndarray) -> None:
        """Append one output point (the master calls it at every output time).

        Parameters
        ----------
        t : float
            The output time (FMU time units); times are recorded in call order.
        row : ndarray
            One value per series of ``names``, in that order and in each one's unit.
        """
        # blocks of rows (memory: 8 bytes a value, not a Python object per row)
        if not self._blocks or self._filled == len(self._blocks[-1]):
            size = min(max(64, 2 * sum(len(b) for b in self._blocks)), 1 << 16)
            self._blocks.append(np.empty((size, len(self.names) + 1)))
            self._filled = 0
        block = self._blocks[-1]
        block[self._filled, 0] = t
        block[self._filled, 1:] = row
        self._filled += 1
        self._frozen = None

    def _arrays(self) -> dict[str, np.ndarray]:
        if self._frozen is None:
            parts = self._blocks[:-1] + [self._blocks[-1][:self._filled]] if self._blocks \
                else [np.zeros((0, len(self.names) + 1))]
            data = np.concatenate(parts) if len(parts) > 1 else parts[0].copy()
            self._frozen = {n: data[:, k + 1] for k, n in enumerate(self.names)}
            self._frozen["time"] = data[:, 0]
        return self._frozen

    # -- access ---------------------------------------------------------------------------

    @property
    def time(self) -> np.ndarray:
        """The output times (FMU time units), one per recorded point."""
        return self._arrays()["time"]

    @property
    def series(self) -> dict[str, np.ndarray]:
        """Every recorded series by full name ``"<fmu>.<variable>"`` (a new dict of
        arrays aligned with :attr:`time`)."""
        return {n: self._arrays()[n] for n in self.names}

    def resolve(self, name: str) -> str:
        """The full series name for ``name`` (``"fmu.var"``, or a unique bare ``"var"``).

        Parameters
        ----------
        name : str
            ``"fmu.variable"``, a bare ``"variable"`` recorded by one FMU only, or
            ``"time"``.

        Returns
        -------
        str
            The recorded name (``"time"`` for ``"time"``).

        Raises
        ------
        KeyError
            ``name`` is not recorded, or a bare name is recorded by several FMUs.
        """
        if name in self.names or name == "time":
            return name
        matches = [n for n in self.names if n.split(".", 1)[-1] == name]
        if len(matches) == 1:
            return matches[0]
        if not matches:
            raise KeyError(f"no recorded variable {name!r}; recorded: {', '.join(self.names)}")
        raise KeyError(f"{name!r} is ambiguous: {', '.join(matches)}")

    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays()[self.resolve(name)]

    def __contains__(self, name: str) -> bool:
        try:
            self.resolve(name)
            return True
        except KeyError:
            return False

    def _window(self, name: str, after: float | None, before: float | None) -> np.ndarray:
        t, y = self.time, self[name]
        mask = np.ones(len(t), dtype=bool)
        if after is not None:
            mask &= t >= after
        if before is not None:
            mask &= t <= before
        if not mask.any():
            raise ValueError(f"no samples of {name!r} in the window after={after}, "
                             f"before={before} (recorded {t[0] if len(t) else None}"
                             f"..{t[-1] if len(t) else None})")
        return y[mask]

    def max(self, name: str, after: float | None = None, before: float | None = None,
            absolute: bool = False) -> float:
        """Largest value of ``name`` (of ``|name|`` if ``absolute``) in a time window.

        Parameters
        ----------
        name : str
            ``"fmu.variable"`` (or a unique bare ``"variable"``).
        after, before : float, optional
            The window ``after <= t <= before`` (FMU time units); default: the whole run.
        absolute : bool
            Take the largest ``|value|`` instead.

        Returns
        -------
        float
            In the variable's unit.

        Raises
        ------
        KeyError
            ``name`` is not recorded (or ambiguous).
        ValueError
            No output point lies in the window.
        """
        y = self._window(name, after, before)
        return float(np.max(np.abs(y) if absolute else y))

    def min(self, name: str, after: float | None = None, before: float | None = None) -> float:
        """Smallest value of ``name`` in a time window.

        Parameters
        ----------
        name, after, before
            As for :meth:`max`.

        Returns
        -------
        float
            In the variable's unit.

        Raises
        ------
        KeyError, ValueError
            As for :meth:`max`.
        """
        return float(np.min(self._window(name, after, before)))

    def final(self, name: str) -> float:
        """Value of ``name`` at the last recorded time (the stop time, or the failure
        time of a failed run).

        Parameters
        ----------
        name : str
            ``"fmu.variable"`` (or a unique bare ``"variable"``).

        Returns
        -------
        float
            In the variable's unit.

        Raises
        ------
        KeyError
            ``name`` is not recorded (or ambiguous).
        """
        return float(self[name][-1])

    def at(self, name: str, t: float) -> float:
        """Value of ``name`` at time ``t`` (linear interpolation between output points;
        the first or last value outside the recorded times).

        Parameters
        ----------
        name : str
            As for :meth:`final`.
        t : float
            The time (FMU time units).

        Returns
        -------
        float
            In the variable's unit.

        Raises
        ------
        KeyError
            As for :meth:`final`.
        """
        return float(np.interp(t, self.time, self[name]))

    # -- export ---------------------------------------------------------------------------

    def to_structured(self) -> np.ndarray:
        """A structured array as ``fmpy.simulate_fmu`` returns (``time`` first).

        Returns
        -------
        numpy.ndarray
            One record per output point; fields ``time`` and every series name, floats.
        """
        arrays = self._arrays()
        dtype = [("time", float)] + [(n, float) for n in self.names]
        out = np.zeros(len(self.time), dtype=dtype)
        for name, _ in dtype:
            out[name] = arrays[name]
        return out

    def to_pandas(self, names: Sequence[str] | None = None):
        """A ``pandas.DataFrame`` indexed by ``time``, one column per series (optional
        dependency: ``pip install 'spintether-fmu[pandas]'``).

        The units and descriptions are in ``frame.attrs["units"]`` and
        ``frame.attrs["descriptions"]``, the run's metadata in ``frame.attrs["metadata"]``.

        Parameters
        ----------
        names : list of str, optional
            Series to include (default: all).

        Returns
        -------
        pandas.DataFrame
            One float column per series, the index named ``time``.

        Raises
        ------
        ImportError
            pandas is not installed.
        KeyError
            A name of ``names`` is not recorded (or ambiguous).
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_pandas needs pandas: pip install "
                              "'spintether-fmu[pandas]'") from None
        cols = [self.resolve(n) for n in (names or self.names)]
        frame = pd.DataFrame({c: self[c] for c in cols},
                             index=pd.Index(self.time, name="time"))
        frame.attrs.update(units={c: self.units.get(c, "") for c in cols},
                           descriptions={c: self.descriptions.get(c, "") for c in cols},
                           metadata=self.metadata, status=self.status)
        return frame

    def to_csv(self, path: str | Path, names: Sequence[str] | None = None) -> Path:
        """Write CSV in the FMPy/fmusim convention: a quoted header, ``time`` first.

        The file is written atomically (a temporary file renamed into place); values are
        written at full precision (``repr`` of each float).

        Parameters
        ----------
        path : str or Path
            The CSV file to write (replaced if it exists).
        names : sequence of str, optional
            Series to write after ``time`` (default: all, in row order).

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        KeyError
            A name of ``names`` is not recorded (or ambiguous).
        """
        cols = ["time"] + [self.resolve(n) for n in (names or self.names)]
        arrays = self._arrays()

        def write(handle):
            handle.write((",".join(f'"{c}"' for c in cols) + "\n").encode())
            data = np.column_stack([arrays[c] for c in cols]) if len(self.time) else \
                np.zeros((0, len(cols)))
            for row in data:
                handle.write((",".join(repr(float(v)) for v in row) + "\n").encode())

        atomic_write(Path(path), write)
        return Path(path)

    def _meta(self) -> dict[str, Any]:
        return {"format": "spintether-result", "version": 2, "names": self.names,
                "units": self.units, "descriptions": self.descriptions,
                "events": [asdict(e) for e in self.events], "metadata": self.metadata,
                "status": self.status, "failure": self.failure,
                "controllers": {k: {"period": c.period,
                                    "measurements": list(c.measurements),
                                    "commands": list(c.commands)}
                                for k, c in self.controllers.items()}}

    def save(self, path: str | Path) -> Path:
        """Write a self-describing ``.npz`` (numpy's zip of arrays; read it back with
        :meth:`load`, or with ``numpy.load`` alone).

        Its arrays:

        * ``time``: the output times;
        * ``series/<fmu>.<variable>``: one array per recorded series;
        * ``controller/<name>/time``, ``.../measured.<key>``, ``.../commanded.<key>``,
          ``.../step_seconds``: each controller's samples;
        * ``meta.json``: a string (a 0-d unicode array: ``str(data["meta.json"])``) of
          JSON with ``format`` (``"spintether-result"``), ``version`` (2), ``names``,
          ``units``, ``descriptions``, ``events``, ``metadata`` (solver settings, FMUs,
          wall time, FMI call counts), ``status``, ``failure`` and ``controllers`` (each
          one's period and measurement and command keys).

        Version 1 files (``meta.json`` as UTF-8 bytes in a ``uint8`` array) still load.

        Parameters
        ----------
        path : str or Path
            The file to write, its name used as given (no ``.npz`` is appended);
            replaced atomically if it exists.

        Returns
        -------
        Path
            ``path``.
        """
        arrays = {"time": self.time}
        arrays.update({f"series/{n}": self[n] for n in self.names})
        for cname, log in self.controllers.items():
            for key, arr in log.as_arrays().items():
                arrays[f"controller/{cname}/{key}"] = arr
        arrays["meta.json"] = np.array(json.dumps(self._meta(), default=float, indent=1))
        atomic_write(Path(path), lambda handle: np.savez_compressed(handle, **arrays))
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> "Result":
        """Read a result written by :meth:`save`.

        Parameters
        ----------
        path : str or Path
            A ``.npz`` file written by :meth:`save` (format version 1 or 2).

        Returns
        -------
        Result
            The series, events, controller logs, metadata, status and failure as saved.

        Raises
        ------
        ValueError
            The file is not a spintether result file.
        KeyError
            The file has no ``meta.json`` (or lacks an array its metadata names).
        """
        with np.load(path) as data:
            raw = data["meta.json"]
            text = str(raw) if raw.dtype.kind == "U" else bytes(raw).decode()   # v2, v1
            meta = json.loads(text)
            if meta.get("format") != "spintether-result":
                raise ValueError(f"{path} is not a spintether result file")
            res = cls(meta["names"], meta["units"], meta["descriptions"])
            table = np.column_stack([data[f"series/{n}"] for n in meta["names"]]) \
                if meta["names"] else np.zeros((len(data["time"]), 0))
            for t, row in zip(data["time"], table):
                res.record(float(t), row)
            res.events = [Event(**e) for e in meta["events"]]
            res.metadata, res.status, res.failure = meta["metadata"], meta["status"], meta["failure"]
            for cname, info in meta["controllers"].items():
                log = ControllerLog(cname, info["period"])
                prefix = f"controller/{cname}/"
                log.times = list(data[prefix + "time"])
                log.measurements = {k: list(data[f"{prefix}measured.{k}"])
                                    for k in info["measurements"]}
                log.commands = {k: list(data[f"{prefix}commanded.{k}"]) for k in info["commands"]}
                log.step_seconds = list(data[prefix + "step_seconds"])
                res.controllers[cname] = log
        return res

    # -- plots ----------------------------------------------------------------------------

    def plot(self, names: Sequence[str | Sequence[str]] | None = None,
             path: str | Path | None = None, time_scale: float | None = None,
             time_label: str | None = None, title: str | None = None,
             derived: Mapping[str, tuple[np.ndarray, str]] | None = None,
             log: Sequence[str] = (), figsize: tuple[float, float] | None = None,
             bounds: Mapping[str, float | Sequence[float]] | None = None):
        """Plot recorded (and derived) series against time.

        The instances of one variable (``constant.bend_angle``, ``lqr.bend_angle``) are
        overlaid in one panel with a legend; angles are shown in degrees; runs of our
        tether models are plotted in orbits (see :mod:`spintether_fmu.cosim.plots`).

        Parameters
        ----------
        names : list, optional
            Series names (``"fmu.variable"``, or a unique bare ``"variable"``); a nested
            list is one panel with exactly those curves. Default: every recorded series.
        path : path, optional
            Also write the figure here (PNG unless the suffix says otherwise).
        time_scale, time_label : optional
            The time axis shows ``time / time_scale``, labelled ``time_label``. Default:
            orbits for our tether models, else the FMU time.
        title : str, optional
        derived : mapping, optional
            Further curves by name: ``{name: (values at self.time, unit)}``, e.g. a
            pointing error computed from the recorded series.
        log : list of str
            Names (or bare variable names) whose panels get a log y axis of ``|value|``.
        figsize : (width, height) in inches, optional
            Default: 2.1 in per panel, at most six panels stacked per column.
        bounds : mapping, optional
            ``{name or bare variable name: value or list of values}`` in the variable's
            unit, drawn as dashed lines in its panels (e.g. ``{"current_peak": 1.0}``).

        Returns
        -------
        matplotlib.figure.Figure
        """
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        from .plots import Curve, panels_for, plot_panels, save_figure, time_axis

        derived = dict(derived or {})

        def lookup(name: str) -> Curve:
            if name in derived:
                values, unit = derived[name]
                values = np.asarray(values, dtype=float)
                if values.shape != self.time.shape:
                    raise ValueError(f"derived series {name!r} has shape {values.shape}; "
                                     f"the run has {len(self.time)} output points")
                return Curve(name, values, unit)
            full = self.resolve(name)
            return Curve(full, self[full], self.units.get(full, ""))

        spec = names if names is not None else self.names + list(derived)
        panels = panels_for(spec, lookup, log, bounds)
        auto_scale, auto_label = time_axis(self.metadata)
        fig = plot_panels(
            self.time, panels,
            time_scale=auto_scale if time_scale is None else float(time_scale),
            time_label=(time_label if time_label is not None else auto_label
                        if time_scale is None else f"time / {float(time_scale):g}"),
            title=title,
            failures=[ev.time for ev in self.events if ev.kind == "failure"],
            figsize=figsize)
        if path is not None:
            save_figure(fig, path)
        return fig

    def __repr__(self) -> str:
        return (f"Result({self.status}, {len(self.time)} points, "
                f"t = {self.time[0] if len(self.time) else None}.."
                f"{self.time[-1] if len(self.time) else None}, {len(self.names)} series, "
                f"{len(self.events)} events)")
