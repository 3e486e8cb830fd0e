"""Controller-in-the-loop tests with pytest: fixtures and assertions that speak control.

Installed with the package and registered through the ``pytest11`` entry point, so that
``pip install spintether-fmu`` is all a test suite needs::

    from spintether_fmu.cosim.testing import assert_settles, assert_commands_within

    def test_hold(master):                       # a Master, closed after the test
        master.add_fmu("tether", "TwoBarTether", parameters={"inclination": 0.35})
        master.add_controller(modulation, {"phi": "tether.phi1"}, {"eps": "tether.eps1"},
                              period=0.05, name="mod")
        result = master.run(stop_time=62.83, output_interval=0.05)
        assert_settles(result, "tether.phi1", target=0.0, tolerance=0.02, by=31.4)
        assert_commands_within(result, "mod.eps", low=-0.5, high=0.5, max_rate=5.0)

The assertions take a :class:`~spintether_fmu.cosim.results.Result` and a signal: a
recorded series (``"fmu.variable"``), or an array over ``result.time`` (a derived
quantity, e.g. a pointing error) with a ``label``. A failure raises
:class:`ControlAssertionError`, whose message says when and by how much the signal left
its bound; under pytest the plugin then saves the plot of the offending signal, with its
bounds and the violation marked, as ``<test id>.png`` in the report folder (option
``--spintether-plots``, default: the folder of ``--junitxml`` if given, else
``test-results/`` of the folder pytest was started in) and names the file in the report.

Times are FMU time units (the tether models: 2π per orbit); messages add orbits.

A worked example without an FMU run, on a hand-built result: a decaying angle, a damped
step response and the samples of one controller command.

>>> import numpy as np
>>> from spintether_fmu.cosim import testing
>>> from spintether_fmu.cosim.results import ControllerLog, Result
>>> res = Result(["tether.phi1", "tether.phi2"], units={"tether.phi1": "rad"})
>>> for t in np.linspace(0.0, 10.0, 101):     # phi1 is below 0.01 from t = ln 20 on
...     res.record(t, np.array([0.2 * np.exp(-t), 1 - np.exp(-t) * np.cos(2 * t)]))
>>> res.controllers["mod"] = ControllerLog("mod", 1.0, times=[0.0, 1.0, 2.0],
...                                        commands={"eps": [0.0, 0.3, 0.1]})
>>> testing.signal(res, "phi1").unit, testing.command(res, "mod.eps").values
('rad', array([0. , 0.3, 0.1]))
>>> testing.settling_time(res, "phi1", target=0.0, tolerance=0.01)
3.0
>>> testing.assert_settles(res, "phi1", target=0.0, tolerance=0.01, by=5.0)
3.0
>>> testing.assert_within(res, "phi1", low=0.0, high=0.2)
>>> round(testing.assert_overshoot_below(res, "phi2", target=1.0, limit=0.3,
...                                      relative=True), 3)   # 23 % of the step
0.234
>>> testing.assert_commands_within(res, "mod.eps", low=-0.5, high=0.5, max_rate=0.5)
>>> testing.assert_within(res, "phi1", high=0.1, after=0.5)
Traceback (most recent call last):
...
spintether_fmu.cosim.testing.ControlAssertionError: tether.phi1 leaves after t = 0.5 [-inf, 0.1 rad (5.73 deg)]: it first leaves at t = 0.5 with 0.1213 rad (6.95 deg), ...; 2 of 96 samples outside, the last at t = 0.6
>>> testing.assert_commands_within(res, "mod.eps", max_rate=0.2)
Traceback (most recent call last):
...
spintether_fmu.cosim.testing.ControlAssertionError: mod.eps slews faster than 0.2 per time unit: 0.3 first at t = 1; ...
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .plots import display, save_figure, time_axis
from .results import Result

__all__ = ["ControlAssertionError", "Signal", "signal", "command", "settling_time",
           "assert_settles",
           "assert_within", "assert_overshoot_below", "assert_commands_within"]


@dataclass
class Signal:
    """A time series to judge: times, values, a name and its unit.

    Parameters
    ----------
    time : numpy.ndarray
        Sample times (FMU time units), increasing.
    values : numpy.ndarray
        One value per time, in ``unit``.
    name : str
        How messages and plots name it (``"fmu.variable"``, ``"controller.command"`` or
        a label).
    unit : str
        Its stored unit (``"rad"`` is reported in degrees too); default none.
    """

    time: np.ndarray
    values: np.ndarray
    name: str
    unit: str = ""


def signal(result: Result, which: str | Sequence[float] | np.ndarray,
           label: str | None = None, unit: str | None = None) -> Signal:
    """The :class:`Signal` of a recorded series name, or of an array over ``result.time``.

    Parameters
    ----------
    result : Result
        The run (:class:`~spintether_fmu.cosim.results.Result`).
    which : str or array_like
        A recorded series, ``"fmu.variable"`` or a unique bare ``"variable"``; or values
        at ``result.time`` (a derived quantity).
    label : str, optional
        The signal's name; default the series' full name, ``"signal"`` for an array.
    unit : str, optional
        The signal's unit; default the series' recorded unit, none for an array.

    Returns
    -------
    Signal
        Over ``result.time``.

    Raises
    ------
    KeyError
        No recorded series of that name.
    ValueError
        An array whose length is not the number of output points.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    if isinstance(which, str):
        name = result.resolve(which)
        return Signal(result.time, result[name], label or name,
                      result.units.get(name, "") if unit is None else unit)
    values = np.asarray(which, dtype=float)
    if values.shape != result.time.shape:
        raise ValueError(f"signal {label or 'array'} has shape {values.shape}; the run has "
                         f"{len(result.time)} output points")
    return Signal(result.time, values, label or "signal", unit or "")


def command(result: Result, name: str) -> Signal:
    """The samples of a controller command, ``"<controller>.<command>"``.

    Parameters
    ----------
    result : Result
        The run (:class:`~spintether_fmu.cosim.results.Result`).
    name : str
        ``"<controller>.<command>"``: the controller's name in the run and its own name
        of the command.

    Returns
    -------
    Signal
        Over the controller's sample times (not the output grid); no unit.

    Raises
    ------
    KeyError
        Naming the controllers and commands there are.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    controller, _, key = name.partition(".")
    log = result.controllers.get(controller)
    if log is None or key not in log.commands:
        have = [f"{c}.{k}" for c, lg in result.controllers.items() for k in lg.commands]
        raise KeyError(f"no controller command {name!r}; the run has "
                       f"{', '.join(have) or 'no controllers'}")
    return Signal(np.asarray(log.times, float), np.asarray(log.commands[key], float), name)


class ControlAssertionError(AssertionError):
    """A control assertion failed: ``signal`` left ``bounds`` (``(low, high)`` over the
    window ``after``..``before``) at ``when``; the pytest plugin saves its ``plot()``.

    Parameters
    ----------
    message : str
        What failed: when, by how much, how many samples.
    sig : Signal
        The offending signal (stored as ``signal``).
    result : Result or None
        The run, for the time axis of the plot (orbits for our tether models).
    bounds : (float or None, float or None)
        ``(low, high)`` in the signal's unit; None: not bounded on that side.
    when : float
        The first time the signal is outside (FMU time units).
    after, before : float, optional
        The checked window (FMU time units); None: from the start, to the end.

    Attributes
    ----------
    signal : Signal
        ``sig``.
    result, bounds, when, after, before
        As given.
    """

    def __init__(self, message: str, sig: Signal, result: Result | None,
                 bounds: tuple[float | None, float | None], when: float,
                 after: float | None = None, before: float | None = None):
        super().__init__(message)
        self.signal, self.result, self.bounds, self.when = sig, result, bounds, when
        self.after, self.before = after, before

    def plot(self, path: str | Path | None = None):
        """A figure of the signal, its bounds (the allowed band shaded), the window and
        the first violation; saved to ``path`` if given.

        Selects matplotlib's ``Agg`` backend unless pyplot is in use already.

        Parameters
        ----------
        path : str or Path, optional
            Write the figure here (format from the suffix, PNG without one) and close it
            in ``matplotlib.pyplot``.

        Returns
        -------
        matplotlib.figure.Figure
            The figure (already closed if it was written).

        Raises
        ------
        ValueError
            matplotlib does not know the format of the suffix of ``path``.
        """
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        scale, label = time_axis(self.result.metadata) if self.result else (1.0, "time")
        sig = self.signal
        values, unit = display(sig.values, sig.unit)
        factor = display(np.ones(1), sig.unit)[0][0]
        fig, ax = plt.subplots(figsize=(9, 3.8))
        t = sig.time / scale
        ax.plot(t, values, lw=1.0, label=sig.name, zorder=3)
        low, high = (None if b is None else b * factor for b in self.bounds)
        if low is not None and high is not None:
            ax.axhspan(low, high, color="g", alpha=0.15, label="allowed")
        for bound, side in ((low, "low"), (high, "high")):
            if bound is not None:
                ax.axhline(bound, color="g", ls="--", lw=0.8,
                           label=None if low is not None and high is not None
                           else f"{side} bound")
        if self.after is not None or self.before is not None:
            start = t[0] if self.after is None else self.after / scale
            end = t[-1] if self.before is None else self.before / scale
            ax.axvspan(start, end, color="0.5", alpha=0.08, label="checked window")
        k = int(np.argmin(np.abs(sig.time - self.when)))
        ax.plot([t[k]], [values[k]], "o", color="r", zorder=4,
                label=f"first outside: {label.split()[0]} {t[k]:.4g}")
        ax.set_xlabel(label)
        ax.set_ylabel(f"{sig.name} [{unit}]" if unit else sig.name)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_title(textwrap.fill(str(self), 110), fontsize="small", loc="left")
        fig.tight_layout()
        if path is not None:
            save_figure(fig, path)
            plt.close(fig)
        return fig


# ---- message helpers --------------------------------------------------------------------

def _when(result: Result | None, t: float) -> str:
    """``t = 40.2 (orbit 6.40)`` for orbit-time models, ``t = 40.2`` otherwise."""
    scale, label = time_axis(result.metadata) if result is not None else (1.0, "time")
    if scale != 1.0 and label.startswith("orbits"):
        return f"t = {t:.6g} ({t / scale:.3g} orbits)"
    return f"t = {t:.6g}"


def _amount(x: float, unit: str) -> str:
    """``0.0035 rad (0.2 deg)``: stored unit, and the display unit where they differ."""
    shown, shown_unit = display(np.array([x]), unit)
    text = f"{x:.4g}" + (f" {unit}" if unit and unit != "1" else "")
    if shown_unit and shown_unit != unit:
        text += f" ({shown[0]:.4g} {shown_unit})"
    return text


def _window(sig: Signal, after: float | None, before: float | None) -> np.ndarray:
    mask = np.ones(len(sig.time), dtype=bool)
    if after is not None:
        mask &= sig.time >= after
    if before is not None:
        mask &= sig.time <= before
    if not mask.any():
        raise ValueError(f"{sig.name}: no samples in the window after={after}, "
                         f"before={before} (recorded {sig.time[0]:.6g}..{sig.time[-1]:.6g})"
                         if len(sig.time) else f"{sig.name}: no samples")
    return mask


def _check_bounds(sig: Signal, result: Result | None, low: float | None, high: float | None,
                  after: float | None, before: float | None, what: str) -> None:
    mask = _window(sig, after, before)
    y = sig.values
    below = mask & (y < low) if low is not None else np.zeros(len(y), bool)
    above = mask & (y > high) if high is not None else np.zeros(len(y), bool)
    nan = mask & np.isnan(y)
    bad = below | above | nan
    if not bad.any():
        return
    k = int(np.argmax(bad))
    excess = np.where(above, y - (high if high is not None else 0.0), 0.0)
    excess = np.where(below, (low if low is not None else 0.0) - y, excess)
    worst = int(np.nanargmax(np.where(bad, excess, -np.inf))) if not nan[k] else k
    band = (f"[{'-inf' if low is None else _amount(low, sig.unit)}, "
            f"{'inf' if high is None else _amount(high, sig.unit)}]")
    if nan[k]:
        detail = f"it is NaN at {_when(result, sig.time[k])}"
    else:
        detail = (f"it first leaves at {_when(result, sig.time[k])} with "
                  f"{_amount(y[k], sig.unit)}, {_amount(excess[k], sig.unit)} outside; worst "
                  f"{_amount(excess[worst], sig.unit)} outside at "
                  f"{_when(result, sig.time[worst])}")
    last = int(np.nonzero(bad)[0][-1])
    raise ControlAssertionError(
        f"{sig.name} {what} {band}: {detail}; {int(bad.sum())} of {int(mask.sum())} samples "
        f"outside, the last at {_when(result, sig.time[last])}",
        sig, result, (low, high), float(sig.time[k]), after, before)


# ---- the assertions ---------------------------------------------------------------------

def settling_time(result: Result, which: str | np.ndarray, target: float,
                  tolerance: float, label: str | None = None) -> float:
    """The time after which ``|signal - target| <= tolerance`` holds to the end of the run
    (the start time if it always holds, ``inf`` if it does not hold at the end).

    Parameters
    ----------
    result : Result
        The run (:class:`~spintether_fmu.cosim.results.Result`).
    which : str or array_like
        A recorded series name, or values at ``result.time``.
    target, tolerance : float
        The band ``target ± tolerance``, in the signal's unit (NaN is outside).
    label : str, optional
        Name of an array signal.

    Returns
    -------
    float
        The first output time from which the signal stays in the band (FMU time units).

    Raises
    ------
    KeyError, ValueError
        As for :func:`signal`.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    sig = signal(result, which, label)
    outside = np.nonzero(~(np.abs(sig.values - target) <= tolerance))[0]
    if len(outside) == 0:
        return float(sig.time[0])
    return float(sig.time[outside[-1] + 1]) if outside[-1] + 1 < len(sig.time) else math.inf


def assert_settles(result: Result, which: str | np.ndarray, target: float, tolerance: float,
                   by: float, label: str | None = None, unit: str | None = None) -> float:
    """Assert that the signal is within ``tolerance`` of ``target`` from time ``by`` to the
    end of the run (settles within X by time T). Returns the settling time.

    Parameters
    ----------
    result : Result
    which : str or array
        A recorded series name, or values at ``result.time`` (then give ``label``).
    target, tolerance : float
        The band ``target ± tolerance``, in the signal's unit.
    by : float
        The time (FMU time units) from which the signal must stay in the band.
    label, unit : str, optional
        Name and unit of an array signal.

    Returns
    -------
    float
        The settling time (:func:`settling_time`): no later than the first output
        time at or after ``by``.

    Raises
    ------
    ControlAssertionError
        With the first time after ``by`` the signal is outside the band, how far, and the
        time it last is.
    KeyError
        No recorded series of that name.
    ValueError
        An array of the wrong length, or no output point at or after ``by``.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    sig = signal(result, which, label, unit)
    _check_bounds(sig, result, target - tolerance, target + tolerance, by, None,
                  f"does not settle by {_when(result, by)} within")
    return settling_time(result, sig.values, target, tolerance)


def assert_within(result: Result, which: str | np.ndarray, low: float | None = None,
                  high: float | None = None, after: float | None = None,
                  before: float | None = None, label: str | None = None,
                  unit: str | None = None) -> None:
    """Assert ``low <= signal <= high`` in the window ``after <= t <= before`` (stays within
    bounds after T). A bound of None is not checked; NaN is always outside.

    Parameters
    ----------
    result, which
        The run and the signal, as for :func:`assert_settles`.
    low, high : float, optional
        The bounds, in the signal's unit.
    after, before : float, optional
        The window (FMU time units); default the whole run.
    label, unit : str, optional
        As for :func:`assert_settles`.

    Raises
    ------
    ControlAssertionError
        With the first time and value outside, the worst excess and where it is.
    KeyError
        No recorded series of that name.
    ValueError
        An array of the wrong length, or no output point in the window.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    sig = signal(result, which, label, unit)
    window = "" if after is None else f" after {_when(result, after)}"
    _check_bounds(sig, result, low, high, after, before, f"leaves{window}")


def assert_overshoot_below(result: Result, which: str | np.ndarray, target: float,
                           limit: float, relative: bool = False, after: float | None = None,
                           label: str | None = None, unit: str | None = None) -> float:
    """Assert that the signal, moving from its value at ``after`` (default: the start)
    towards ``target``, passes ``target`` by at most ``limit`` (in the signal's unit, or
    as a fraction of the step ``|target - start|`` with ``relative``). Returns the
    overshoot (same measure).

    Parameters
    ----------
    result, which
        The run and the signal, as for :func:`assert_settles`.
    target : float
        The value the signal moves to, in its unit.
    limit : float
        The largest overshoot allowed: in the signal's unit, or a fraction of the step
        (``0.1`` = 10 %) with ``relative``.
    relative : bool
        Measure the overshoot as a fraction of the step ``|target - start|``.
    after : float, optional
        The step starts at the first output point at or after ``after`` (FMU time
        units); default the start of the run.
    label, unit : str, optional
        As for :func:`assert_settles`.

    Returns
    -------
    float
        The overshoot beyond ``target`` (>= 0), in the measure of ``limit``.

    Raises
    ------
    ControlAssertionError
        With the overshoot, when it peaks, and the limit.
    KeyError
        No recorded series of that name.
    ValueError
        ``relative`` with a zero step; an array of the wrong length; no output point
        at or after ``after``.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    sig = signal(result, which, label, unit)
    mask = _window(sig, after, None)
    start = float(sig.values[mask][0])
    step = target - start
    direction = 1.0 if step >= 0 else -1.0
    beyond = direction * (sig.values - target)
    beyond = np.where(mask, beyond, -np.inf)
    k = int(np.argmax(beyond))
    overshoot = max(float(beyond[k]), 0.0)
    if relative:
        if step == 0:
            raise ValueError(f"{sig.name}: relative overshoot of a zero step")
        measure, allowed = overshoot / abs(step), limit
        text = f"{100 * measure:.3g} % of the {_amount(abs(step), sig.unit)} step"
        bound_value = target + direction * limit * abs(step)
    else:
        measure, allowed = overshoot, limit
        text = _amount(overshoot, sig.unit)
        bound_value = target + direction * limit
    if measure > allowed:
        limit_text = (f"{100 * limit:.3g} %" if relative else _amount(limit, sig.unit))
        bounds = (None, bound_value) if direction > 0 else (bound_value, None)
        raise ControlAssertionError(
            f"{sig.name} overshoots {_amount(target, sig.unit)} by {text} at "
            f"{_when(result, sig.time[k])}, above the limit {limit_text}",
            sig, result, bounds, float(sig.time[k]), after)
    return measure


def assert_commands_within(result: Result, name: str, low: float | None = None,
                           high: float | None = None, max_rate: float | None = None,
                           after: float | None = None) -> None:
    """Assert that a controller's commands (``"<controller>.<command>"``, every sample of
    the run) stay within ``[low, high]`` and change by at most ``max_rate`` per FMU time
    unit between samples (a slew-rate limit).

    Parameters
    ----------
    result : Result
        The run (:class:`~spintether_fmu.cosim.results.Result`).
    name : str
        ``"<controller>.<command>"`` (:func:`command`).
    low, high : float, optional
        Command limits, in the command's unit; None: not checked.
    max_rate : float, optional
        The largest ``|Δcommand / Δt|`` between consecutive samples, command unit per FMU
        time unit; None: not checked.
    after : float, optional
        Check only the samples (and the steps ending) at or after this time (FMU time
        units); default every sample.

    Raises
    ------
    ControlAssertionError
        With the sample, value or rate, and how far beyond the limit.
    KeyError
        No such controller command.
    ValueError
        No sample at or after ``after``.

    Examples
    --------
    See the worked example of the module (:mod:`spintether_fmu.cosim.testing`).
    """
    sig = command(result, name)
    if low is not None or high is not None:
        _check_bounds(sig, result, low, high, after, None, "leaves the command limits")
    if max_rate is not None and len(sig.time) > 1:
        dt = np.diff(sig.time)
        rate = Signal(sig.time[1:], np.diff(sig.values) / dt, f"rate of {name}",
                      f"{sig.unit}/time" if sig.unit else "")
        mask = _window(rate, after, None)
        fast = mask & (np.abs(rate.values) > max_rate)
        if fast.any():
            k = int(np.argmax(np.where(fast, np.abs(rate.values), -np.inf)))
            first = int(np.argmax(fast))
            raise ControlAssertionError(
                f"{name} slews faster than {max_rate:.4g} per time unit: "
                f"{abs(rate.values[first]):.4g} first at {_when(result, rate.time[first])}"
                f"; fastest {abs(rate.values[k]):.4g} ({abs(rate.values[k]) / max_rate:.3g}x "
                f"the limit) at {_when(result, rate.time[k])}; {int(fast.sum())} of "
                f"{int(mask.sum())} steps too fast",
                rate, result, (-max_rate, max_rate), float(rate.time[first]), after)


# ---- the pytest plugin ------------------------------------------------------------------

def pytest_addoption(parser) -> None:
    group = parser.getgroup("spintether", "spintether-fmu controller-in-the-loop tests")
    group.addoption("--spintether-plots", default=None, metavar="DIR",
                    help="folder for the plots of failed control assertions (default: the "
                         "folder of --junitxml, else test-results/)")


def _plot_folder(config) -> Path:
    chosen = config.getoption("spintether_plots", None)
    if chosen:
        return Path(chosen)
    xml = config.getoption("xmlpath", None)
    if xml:
        return Path(xml).resolve().parent
    return Path(config.invocation_params.dir) / "test-results"


def _file_name(nodeid: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", nodeid).strip("_")[-150:]


try:
    import pytest
except ImportError:      # the assertions work without pytest; the plugin needs it
    pytest = None

if pytest is not None:
    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_makereport(item, call):
        saved = None
        if call.when == "call" and call.excinfo is not None \
                and isinstance(call.excinfo.value, ControlAssertionError):
            path = _plot_folder(item.config) / f"{_file_name(item.nodeid)}.png"
            try:
                call.excinfo.value.plot(path)
                saved = path
                item.user_properties.append(("spintether_plot", str(path)))
            except Exception as exc:        # a plot must never hide the failure itself
                saved = f"(could not save the plot: {exc})"
        outcome = yield
        if saved is not None:
            outcome.get_result().sections.append(
                ("spintether plot", f"plot of the offending signal: {saved}"))

    @pytest.fixture
    def master() -> Iterator[Any]:
        """A :class:`~spintether_fmu.cosim.master.Master`, closed (every FMU instance
        freed) after the test, also when it fails."""
        from .master import Master

        m = Master()
        try:
            yield m
        finally:
            m.close()

    @pytest.fixture
    def make_master() -> Iterator[Any]:
        """A factory of Masters (``make_master()``), every one closed after the test."""
        from .master import Master

        made: list[Master] = []

        def make() -> Master:
            made.append(Master())
            return made[-1]

        try:
            yield make
        finally:
            for m in made:
                m.close()
