"""Results of a co-simulation run: named time series, events, controller logs, metadata;
CSV (the FMPy/fmusim convention) and a self-describing binary format (``.npz``)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spintether_fmu.files import atomic_write

__all__ = ["Event", "ControllerLog", "Result", "atomic_write"]


@dataclass(frozen=True)
class Event:
    """Something that happened at ``time``: a state event, a time event, a failure."""

    time: float
    source: str
    kind: str
    detail: str = ""


@dataclass
class ControllerLog:
    """Every sample of one controller: times, what it measured, what it commanded."""

    name: str
    period: float
    times: list[float] = field(default_factory=list)
    measurements: dict[str, list[float]] = field(default_factory=dict)
    commands: dict[str, list[float]] = field(default_factory=dict)
    step_seconds: list[float] = field(default_factory=list)

    def as_arrays(self) -> dict[str, np.ndarray]:
        out = {"time": np.asarray(self.times)}
        out.update({f"measured.{k}": np.asarray(v) for k, v in self.measurements.items()})
        out.update({f"commanded.{k}": np.asarray(v) for k, v in self.commands.items()})
        out["step_seconds"] = np.asarray(self.step_seconds)
        return out


class Result:
    """A run's results.

    Attributes
    ----------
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
        return self._arrays()["time"]

    @property
    def series(self) -> dict[str, np.ndarray]:
        return {n: self._arrays()[n] for n in self.names}

    def resolve(self, name: str) -> str:
        """The full series name for ``name`` (``"fmu.var"``, or a unique bare ``"var"``)."""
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
        """Largest value of ``name`` (of ``|name|`` if ``absolute``) in a time window."""
        y = self._window(name, after, before)
        return float(np.max(np.abs(y) if absolute else y))

    def min(self, name: str, after: float | None = None, before: float | None = None) -> float:
        return float(np.min(self._window(name, after, before)))

    def final(self, name: str) -> float:
        return float(self[name][-1])

    def at(self, name: str, t: float) -> float:
        """Value at time ``t`` (linear interpolation between output points)."""
        return float(np.interp(t, self.time, self[name]))

    # -- export ---------------------------------------------------------------------------

    def to_structured(self) -> np.ndarray:
        """A structured array as ``fmpy.simulate_fmu`` returns (``time`` first)."""
        arrays = self._arrays()
        dtype = [("time", float)] + [(n, float) for n in self.names]
        out = np.zeros(len(self.time), dtype=dtype)
        for name, _ in dtype:
            out[name] = arrays[name]
        return out

    def to_csv(self, path: str | Path, names: Sequence[str] | None = None) -> Path:
        """CSV in the FMPy/fmusim convention: a quoted header, ``time`` first."""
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
        return {"format": "spintether-result", "version": 1, "names": self.names,
                "units": self.units, "descriptions": self.descriptions,
                "events": [asdict(e) for e in self.events], "metadata": self.metadata,
                "status": self.status, "failure": self.failure,
                "controllers": {k: {"period": c.period,
                                    "measurements": list(c.measurements),
                                    "commands": list(c.commands)}
                                for k, c in self.controllers.items()}}

    def save(self, path: str | Path) -> Path:
        """Self-describing binary (``.npz``): arrays plus JSON metadata (names, units,
        descriptions, events, controller logs, run metadata, status)."""
        arrays = {"time": self.time}
        arrays.update({f"series/{n}": self[n] for n in self.names})
        for cname, log in self.controllers.items():
            for key, arr in log.as_arrays().items():
                arrays[f"controller/{cname}/{key}"] = arr
        arrays["meta.json"] = np.frombuffer(json.dumps(self._meta(), default=float).encode(),
                                            dtype=np.uint8)
        atomic_write(Path(path), lambda handle: np.savez_compressed(handle, **arrays))
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> "Result":
        with np.load(path) as data:
            meta = json.loads(bytes(data["meta.json"]).decode())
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

    def plot(self, names: Sequence[str] | None = None, path: str | Path | None = None,
             time_scale: float = 1.0, time_label: str = "time", title: str | None = None):
        """One subplot per variable; returns the figure (and saves it if ``path``)."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        names = [self.resolve(n) for n in (names or self.names)]
        fig, axes = plt.subplots(len(names), 1, sharex=True,
                                 figsize=(8, 1.8 * len(names) + 1), squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            ax.plot(self.time / time_scale, self[name])
            unit = self.units.get(name, "")
            ax.set_ylabel(f"{name.split('.', 1)[-1]}" + (f" [{unit}]" if unit else ""))
            ax.grid(True, alpha=0.3)
            for ev in self.events:
                if ev.kind == "failure":
                    ax.axvline(ev.time / time_scale, color="r", ls="--")
        axes[-1, 0].set_xlabel(time_label)
        if title:
            fig.suptitle(title)
        fig.tight_layout()
        if path is not None:
            atomic_write(Path(path), lambda handle: fig.savefig(handle, format=Path(path).suffix[1:] or "png", dpi=110))
        return fig

    def __repr__(self) -> str:
        return (f"Result({self.status}, {len(self.time)} points, "
                f"t = {self.time[0] if len(self.time) else None}.."
                f"{self.time[-1] if len(self.time) else None}, {len(self.names)} series, "
                f"{len(self.events)} events)")
