"""Figures of co-simulation results: panels of time series, readable as they come.

* Every curve is named by its FMU instance: ``lqr.bend_angle``, never a bare
  ``bend_angle`` that three instances share.
* Several instances of one variable are overlaid in one panel, with a legend.
* Angles are shown in degrees (a series in ``rad`` is converted, ``rad/s`` too).
* The time axis says what time is: our tether models run on a dimensionless orbit angle
  (2π per orbit), so they are plotted in orbits; other FMUs in their time unit.
* Many panels are laid out in columns, so that no figure grows taller than a screen.
* A bound (e.g. a peak-current limit) is a dashed black line in the panels of its variable.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Curve", "Panel", "DerivedSeries", "panels_for", "time_axis", "display", "plot_panels",
           "save_figure"]

#: most panels stacked in one column before a new column is started
ROWS_PER_COLUMN = 6
#: Greek letters for the symbols the model declarations spell out
_GREEK = {"nu": "ν", "tau": "τ", "omega": "ω"}


def display(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    """``values`` in the unit people read and that unit: degrees for angles (the display
    unit our modelDescriptions declare, :func:`spintether_fmu.units.display_unit`), no
    unit for a dimensionless ``"1"``.

    Parameters
    ----------
    values : array_like
        Values in the stored unit ``unit``.
    unit : str
        The stored unit (``"rad"``, ``"rad/s"``, ``"1"``, ``""``, or any other string:
        a unit without a display unit, e.g. another tool's, is kept as it is).

    Returns
    -------
    values : numpy.ndarray
        The values (floats) in the display unit.
    unit : str
        The display unit (``""`` for a dimensionless value).

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.plots import display
    >>> display(np.array([np.pi / 2]), "rad")
    (array([90.]), 'deg')
    >>> display([0.3], "1")
    (array([0.3]), '')
    """
    from spintether_fmu.units import UnitError, display_unit

    if unit in ("", "1"):
        return np.asarray(values, dtype=float), ""
    try:
        shown = display_unit(unit)
    except UnitError:              # another tool's unit string: shown as it is
        shown = None
    name, factor = shown if shown is not None else (unit, 1.0)
    return np.asarray(values, dtype=float) * factor, name


@dataclass
class Curve:
    """One plotted line: its full name (``"fmu.variable"``), values and stored unit.

    Parameters
    ----------
    name : str
        ``"<fmu>.<variable>"`` for a recorded series; a derived series may have any name
        (without a dot it has no instance).
    values : numpy.ndarray
        One value per output time, in the stored unit.
    unit : str
        The stored unit (shown converted by :func:`display`); default none.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.plots import Curve
    >>> curve = Curve("lqr.bend_angle", np.zeros(3), "rad")
    >>> curve.instance, curve.variable
    ('lqr', 'bend_angle')
    """

    name: str
    values: np.ndarray
    unit: str = ""

    @property
    def instance(self) -> str:
        """The FMU instance of the name (before the first dot; ``""`` without a dot)."""
        return self.name.split(".", 1)[0] if "." in self.name else ""

    @property
    def variable(self) -> str:
        """The variable of the name (after the first dot; the whole name without one)."""
        return self.name.split(".", 1)[-1]


def _shared_words(variables: Sequence[str]) -> str:
    """The words (``_``-separated) that the names share at their start or, failing that,
    at their end: ``current`` of ``current`` and ``orbit_mean_current``; "" if none."""
    words = [v.split("_") for v in variables]
    for order in (1, -1):
        shared = []
        for group in zip(*(w[::order] for w in words)):
            if len(set(group)) > 1:
                break
            shared.append(group[0])
        if shared:
            return "_".join(shared[::order])
    return ""


@dataclass
class Panel:
    """Curves drawn in one axes.

    Parameters
    ----------
    curves : list of Curve
    log : bool
        A logarithmic y axis (of the absolute values).
    bounds : list of float
        Values in the curves' stored unit, drawn as dashed lines (e.g. a current limit).
    """

    curves: list[Curve]
    log: bool = False
    bounds: list[float] = field(default_factory=list)

    def ylabel(self) -> str:
        """The y label: what is drawn and its display unit (``lqr.bend_angle [deg]``; the
        shared variable of several instances; the words several variables share).

        Returns
        -------
        str
        """
        units = {display(np.zeros(0), c.unit)[1] for c in self.curves}
        unit = units.pop() if len(units) == 1 else ""
        variables = list(dict.fromkeys(c.variable for c in self.curves))
        if len(self.curves) == 1:
            text = self.curves[0].name
        elif len(variables) == 1:     # one variable of several instances: the legend names them
            text = variables[0]
        else:                         # the legend names each curve; the label what they share
            text = _shared_words(variables)
        negative = any(np.nanmin(c.values, initial=0.0) < 0 for c in self.curves)
        text = ("|" + text + "|") if self.log and text and negative else text
        return f"{text} [{unit}]".strip() if unit else text

    def legend_labels(self) -> list[str] | None:
        """One label per curve, or None for a single curve (its y label names it).

        Returns
        -------
        list of str or None
            The instance names where the curves are instances of one variable, else the
            full names.
        """
        if len(self.curves) == 1:
            return None
        if len({c.variable for c in self.curves}) == 1 and all(c.instance for c in self.curves):
            return [c.instance for c in self.curves]
        return [c.name for c in self.curves]


def panels_for(spec: Sequence[str | Sequence[str]], lookup, log: Sequence[str] = (),
               bounds: Mapping[str, float | Sequence[float]] | None = None) -> list[Panel]:
    """Panels from a list of names: a nested list is one panel as given; in a flat list the
    instances of one variable (same unit) share a panel, in the order first named.

    Parameters
    ----------
    spec : list of str or list of lists of str
    lookup : callable
        ``name -> Curve``.
    log : list of str
        Names or bare variable names whose panels get a log y axis.
    bounds : mapping, optional
        ``{name or bare variable name: value or list of values}`` (in the variable's stored
        unit), drawn as dashed lines in the panels of that variable, e.g. a current limit.

    Returns
    -------
    list of Panel
    """
    panels: list[Panel] = []
    by_variable: dict[tuple[str, str], Panel] = {}
    for entry in spec:
        if isinstance(entry, str):
            curve = lookup(entry)
            key = (curve.variable, curve.unit)
            if key in by_variable:
                by_variable[key].curves.append(curve)
                continue
            panel = by_variable[key] = Panel([curve])
        else:
            panel = Panel([lookup(name) for name in entry])
        panels.append(panel)
    wanted = set(log)
    limits = {key: [float(v) for v in (value if isinstance(value, Sequence) else [value])]
              for key, value in (bounds or {}).items()}
    for panel in panels:
        panel.log = any(c.name in wanted or c.variable in wanted for c in panel.curves)
        panel.bounds = sorted({v for c in panel.curves for key in (c.name, c.variable)
                               for v in limits.get(key, [])})
    return panels


def time_axis(metadata: Mapping[str, Any]) -> tuple[float, str]:
    """(divisor, label) of the time axis for a run with these metadata.

    Runs of our tether models, whose FMU time is an orbit angle (dimensionless, 2π per
    orbit), are shown in orbits; runs of models with a time unit in that unit; others in
    plain FMU time.

    Parameters
    ----------
    metadata : mapping
        A result's ``metadata`` (:class:`~spintether_fmu.cosim.results.Result`); its
        ``"fmus"`` entry maps each instance to a dict with the ``"model"``
        identifier. Models that are not ours, or models with different time axes, give
        plain FMU time.

    Returns
    -------
    divisor : float
        The axis shows ``time / divisor``: 2π for an orbit-angle time, else 1.
    label : str
        The axis label, e.g. ``"orbits (argument of latitude ν / 2π)"``.

    Examples
    --------
    >>> from spintether_fmu.cosim.plots import time_axis
    >>> time_axis({"fmus": {"tether": {"model": "TwoBarTether"}}})
    (6.283185307179586, 'orbits (argument of latitude ν / 2π)')
    >>> time_axis({})
    (1.0, 'time')
    """
    from spintether_fmu.registry import describe

    times = set()
    for info in (metadata.get("fmus") or {}).values():
        try:
            decl = describe(info.get("model", ""))
        except (KeyError, FileNotFoundError):
            return 1.0, "time"
        what = decl.time_description.split(" (")[0].split(" = ")[0].split(",")[0]
        what = " ".join(_GREEK.get(word, word) for word in what.split())
        times.add((decl.time_unit, what))
    if len(times) != 1:
        return 1.0, "time"
    unit, what = times.pop()
    if unit == "1":
        return 2 * math.pi, f"orbits ({what} / 2π)"
    return 1.0, f"{what} [{unit}]"


def plot_panels(time: np.ndarray, panels: Sequence[Panel], *, time_scale: float,
                time_label: str, title: str | None = None,
                failures: Sequence[float] = (), figsize: tuple[float, float] | None = None):
    """A figure with one axes per panel, ``ROWS_PER_COLUMN`` rows per column at most.

    Curves are drawn in their display unit (:func:`display`), one color per FMU
    instance; bounds are dashed black lines, failures dashed red vertical lines.

    Parameters
    ----------
    time : numpy.ndarray
        The output times (FMU time units).
    panels : sequence of Panel
        One axes each, filled column by column (see :func:`panels_for`).
    time_scale : float
        The x axis shows ``time / time_scale`` (see :func:`time_axis`).
    time_label : str
        The x axis label.
    title : str, optional
        The figure's title.
    failures : sequence of float
        Failure times (FMU time units), marked in every axes.
    figsize : (float, float), optional
        Width and height in inches; default 8 in wide (4.6 in per column for several
        columns) and about 2 in per row.

    Returns
    -------
    matplotlib.figure.Figure
        Created with ``matplotlib.pyplot`` (close it with ``pyplot.close`` when done).

    Examples
    --------
    >>> import numpy as np, matplotlib.pyplot as plt
    >>> from spintether_fmu.cosim.plots import Curve, Panel, plot_panels
    >>> t = np.linspace(0.0, 4 * np.pi, 50)
    >>> fig = plot_panels(t, [Panel([Curve("tether.phi1", 0.1 * np.sin(t), "rad")])],
    ...                   time_scale=2 * np.pi, time_label="orbits")
    >>> fig.axes[0].get_ylabel()
    'tether.phi1 [deg]'
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    n = max(len(panels), 1)
    cols = math.ceil(n / ROWS_PER_COLUMN)
    rows = math.ceil(n / cols)
    if figsize is None:
        width = 8.0 if cols == 1 else 4.6 * cols
        figsize = (width, (2.1 if cols == 1 else 1.9) * rows + (1.1 if title else 0.6))
    fig, axes = plt.subplots(rows, cols, sharex=True, figsize=figsize, squeeze=False)
    t = np.asarray(time, dtype=float) / time_scale
    instances = list(dict.fromkeys(c.instance or c.name for p in panels for c in p.curves))
    color = {key: f"C{k % 10}" for k, key in enumerate(instances)}  # one per instance
    for k, ax in enumerate(axes.T.flat):          # fill column by column
        if k >= len(panels):
            ax.set_visible(False)
            continue
        panel = panels[k]
        labels = panel.legend_labels()
        by_instance = len({c.instance or c.name for c in panel.curves}) == len(panel.curves)
        for j, curve in enumerate(panel.curves):
            values, _ = display(curve.values, curve.unit)
            if panel.log:
                values = np.abs(values)
            ax.plot(t, values, lw=1.0, label=labels[j] if labels else None,
                    color=color[curve.instance or curve.name] if by_instance else None)
        if panel.log:
            ax.set_yscale("log")
            # a run that starts exactly on its target would spend decades on t = 0
            late = t >= t[0] + 0.02 * (t[-1] - t[0]) if len(t) else t
            shown = np.abs(np.concatenate([display(c.values, c.unit)[0][late]
                                           for c in panel.curves]))
            shown = shown[np.isfinite(shown) & (shown > 0)]
            if len(shown):
                ax.set_ylim(bottom=shown.min() / 2)
        shown, unit = display(np.array(panel.bounds), panel.curves[0].unit)
        for j, bound in enumerate(np.abs(shown) if panel.log else shown):
            # dashed on top: a curve that runs on its bound shows in the gaps
            ax.axhline(bound, color="k", ls=(0, (4, 3)), lw=1.0, gid="bound", zorder=3,
                       label=None if j else
                       "bound " + ", ".join(f"{b:g}" for b in shown) + (f" {unit}" if unit
                                                                         else ""))
        if panel.bounds and not panel.log:      # the use of a bound reads from zero
            every = np.concatenate([display(c.values, c.unit)[0] for c in panel.curves]
                                   + [shown])
            every = every[np.isfinite(every)]
            low, high = min(every.min(), 0.0), max(every.max(), 0.0)
            pad = 0.08 * (high - low) or 1.0
            ax.set_ylim(low - (pad if low < 0 else 0.0), high + (pad if high > 0 else 0.0))
        if panel.bounds and labels is None:     # a single curve and its bound: say which
            labels = [panel.curves[0].name]
            ax.lines[0].set_label(labels[0])
        ax.set_ylabel(panel.ylabel())
        ax.grid(True, which="both" if panel.log else "major", alpha=0.3)
        for tf in failures:
            ax.axvline(tf / time_scale, color="r", ls="--", lw=1.0,
                       label="failure" if labels is not None else None)
        if labels:
            ax.legend(fontsize="small", loc="best")
    for c in range(cols):                 # the x label under the lowest visible axes
        column = [axes[r, c] for r in range(rows) if r * 1 + c * rows < len(panels)]
        if column:
            column[-1].set_xlabel(time_label)
            column[-1].xaxis.set_tick_params(labelbottom=True)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def save_figure(fig, path: str | Path, dpi: int = 110) -> Path:
    """Write ``fig`` atomically (format from the suffix, PNG without one).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to write.
    path : str or Path
        The file (replaced if it exists; its folder is created if missing).
    dpi : int
        Resolution of a raster format, dots per inch.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        matplotlib does not know the format of the suffix.

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> from spintether_fmu.cosim.plots import save_figure
    >>> save_figure(Figure(figsize=(2, 1)), "figures/empty.png").stat().st_size > 0
    True
    """
    from .results import atomic_write

    path = Path(path)
    atomic_write(path, lambda handle: fig.savefig(handle, format=path.suffix[1:] or "png",
                                                  dpi=dpi))
    return path


# ---- derived series: arithmetic on recorded series, for plots ---------------------------

#: what an expression may call or name besides ``<fmu>.<variable>`` and ``time``
FUNCTIONS = {name: getattr(np, name) for name in (
    "sin", "cos", "tan", "arcsin", "arccos", "arctan", "arctan2", "sinh", "cosh", "tanh",
    "sqrt", "exp", "log", "log10", "abs", "hypot", "degrees", "radians", "clip",
    "minimum", "maximum", "where", "sign")}
CONSTANTS = {"pi": math.pi, "deg": math.pi / 180}
#: functions of a series (and a time span), evaluated on the run's output grid
WINDOW_FUNCTIONS = ("delay", "peak", "average", "initial")


def delay(time: np.ndarray, x: np.ndarray, lag: float) -> np.ndarray:
    """``x(t - lag)`` (linear interpolation; NaN before ``t0 + lag``)."""
    x = np.broadcast_to(np.asarray(x, dtype=float), time.shape)
    return np.interp(time - lag, time, x, left=np.nan)


def peak(time: np.ndarray, x: np.ndarray, window: float) -> np.ndarray:
    """The largest ``|x|`` over the last ``window`` time units at each output time (the
    envelope of an oscillation, e.g. per orbit with ``window = 2 pi``); NaNs are skipped."""
    from scipy.ndimage import maximum_filter1d

    y = np.abs(np.broadcast_to(np.asarray(x, dtype=float), time.shape))
    if len(time) < 2:
        return y.copy()
    n = max(1, int(round(window / float(np.median(np.diff(time))))) + 1)
    filled = maximum_filter1d(np.where(np.isnan(y), -np.inf, y), n, origin=(n - 1) // 2,
                              mode="nearest")
    return np.where(np.isinf(filled), np.nan, filled)


def average(time: np.ndarray, x: np.ndarray, window: float) -> np.ndarray:
    """The mean of ``x`` over the last ``window`` time units (trapezoidal, on the output
    grid; NaN until a whole window has passed), e.g. an orbit-mean current."""
    x = np.broadcast_to(np.asarray(x, dtype=float), time.shape)
    area = np.concatenate([[0.0], np.cumsum(np.diff(time) * (x[1:] + x[:-1]) / 2)])
    before = np.interp(time - window, time, area, left=np.nan)
    return (area - before) / window


def initial(time: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``x`` at the first output time, at every output time: ``x - initial(x)`` is the
    change since the start (e.g. of a semi-major axis)."""
    x = np.broadcast_to(np.asarray(x, dtype=float), time.shape)
    return np.full(time.shape, x[0] if len(x) else np.nan)


_ALLOWED = (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Call, ast.Name, ast.Attribute,
            ast.Constant, ast.Load, ast.Compare, ast.operator, ast.unaryop, ast.cmpop)


class DerivedSeries:
    """A series computed from recorded ones, e.g. a pointing error::

        arccos(clip(-closed.kB_y * sin(70 * deg) + closed.kB_z * cos(70 * deg), -1, 1))

    An expression holds numbers, ``+ - * / **``, comparisons, ``time``, ``pi``, ``deg``
    (π/180), the numpy functions of :data:`FUNCTIONS`, ``delay(x, lag)`` (:func:`delay`),
    ``peak(x, window)`` (:func:`peak`), ``average(x, window)`` (:func:`average`),
    ``initial(x)`` (:func:`initial`) and recorded series written ``<fmu>.<variable>``;
    nothing else (no other names, attributes, subscripts).

    Parameters
    ----------
    name : str
        The series' name (its curve's name in a plot).
    expression : str
        The expression, checked when the series is made.
    unit : str
        The unit of the values the expression gives (e.g. ``"rad"``: shown in degrees).

    Attributes
    ----------
    series : list of str
        The recorded series the expression reads, sorted.
    instances : set of str
        The FMU instances of those series.

    Raises
    ------
    ValueError
        Naming the expression and what is not allowed in it.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.plots import DerivedSeries
    >>> from spintether_fmu.cosim.results import Result
    >>> res = Result(["tether.phi1", "tether.phi2"])
    >>> for t in (0.0, 1.0):
    ...     res.record(t, np.array([0.1 * t, 0.3 * t]))
    >>> bend = DerivedSeries("bend", "abs(tether.phi2 - tether.phi1)", "rad")
    >>> bend.series, bend.evaluate(res)
    (['tether.phi1', 'tether.phi2'], array([0. , 0.2]))
    >>> DerivedSeries("bad", "tether.phi1[0]")
    Traceback (most recent call last):
    ...
    ValueError: derived series 'bad': Subscript is not allowed in 'tether.phi1[0]'
    """

    def __init__(self, name: str, expression: str, unit: str = ""):
        self.name, self.expression, self.unit = name, expression, unit
        try:
            tree = ast.parse(expression, mode="eval")
        except SyntaxError as exc:
            raise ValueError(f"derived series {name!r}: {expression!r} is not an expression "
                             f"({exc.msg})") from None
        self.series: list[str] = []
        callable_names = set(FUNCTIONS) | set(WINDOW_FUNCTIONS)
        for node in ast.walk(tree):
            if not isinstance(node, _ALLOWED):
                raise ValueError(f"derived series {name!r}: {type(node).__name__} is not "
                                 f"allowed in {expression!r}")
            if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                                   and node.func.id in callable_names):
                raise ValueError(f"derived series {name!r}: only the functions "
                                 f"{', '.join(sorted(callable_names))} may be called")
            if isinstance(node, ast.Attribute):
                if not isinstance(node.value, ast.Name) or node.attr.startswith("_"):
                    raise ValueError(f"derived series {name!r}: write recorded series as "
                                     f"<fmu>.<variable> in {expression!r}")
                self.series.append(f"{node.value.id}.{node.attr}")
            if isinstance(node, ast.Constant) and not isinstance(node.value, (int, float)):
                raise ValueError(f"derived series {name!r}: {node.value!r} is not a number")
        self.series = sorted(set(self.series))
        self.instances = {s.split(".")[0] for s in self.series}
        for node in ast.walk(tree):
            if isinstance(node, ast.Name) and node.id not in callable_names \
                    and node.id not in CONSTANTS and node.id != "time" \
                    and node.id not in self.instances:
                raise ValueError(f"derived series {name!r}: unknown name {node.id!r} in "
                                 f"{expression!r} (series are written <fmu>.<variable>)")
        self._code = compile(tree, f"<derived {name}>", "eval")

    def evaluate(self, result) -> np.ndarray:
        """The series' values at ``result.time``.

        Parameters
        ----------
        result : Result
            A run's result (:class:`~spintether_fmu.cosim.results.Result`) that records
            every series of ``series``.

        Returns
        -------
        numpy.ndarray
            One float per output time (NaN where the expression is undefined, e.g. a
            :func:`delay` before its lag has passed; floating-point warnings are
            silenced).

        Raises
        ------
        KeyError
            A series the expression reads is not recorded in ``result``.
        """
        from functools import partial
        from types import SimpleNamespace

        time = result.time
        scope: dict[str, Any] = {"__builtins__": {}, "time": time, **FUNCTIONS, **CONSTANTS,
                                 **{f.__name__: partial(f, time) for f in (delay, peak, average, initial)}}
        for instance in self.instances:
            scope[instance] = SimpleNamespace(**{
                s.split(".", 1)[1]: result[s] for s in self.series
                if s.split(".")[0] == instance})
        with np.errstate(all="ignore"):
            values = np.broadcast_to(np.asarray(eval(self._code, scope), dtype=float),
                                     result.time.shape)
        return np.array(values)
