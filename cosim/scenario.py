"""Scenario files (TOML): FMUs and parameters, connections, controllers, run settings.

A scenario is code, like a script: a controller's ``class`` names any importable callable,
which is imported and called. Run only scenario files you trust.

A ``[plot.derived]`` expression may use numbers, arithmetic, comparisons, ``time``, ``pi``,
``deg``, numpy's elementary functions, ``delay(x, lag)``, ``peak(x, window)`` (largest
``|x|`` over the last ``window``), ``average(x, window)`` and ``initial(x)`` (``x`` at the
start: ``x - initial(x)`` is the change), and recorded series written
``<fmu>.<variable>`` (see :class:`spintether_fmu.cosim.plots.DerivedSeries`).

A shipped scenario can be given by name (``spintether run spin_hold``):
:func:`shipped_scenarios`.

Example (``tests/test_controllers_scenarios.py`` runs it)::

    [simulation]
    stop_time = 62.83185307179586     # FMU time units (here: 10 orbits of nu)
    output_interval = 0.05
    rtol = 1e-8
    outputs = ["tether.phi1", "tether.theta1"]

    [fmu.tether]
    model = "TwoBarTether"           # one of ours, or: path = "other.fmu" (relative to this file)
    kind = "ModelExchange"           # or "CoSimulation"
    parameters = { inclination = "20 deg" }   # numbers in the variable's unit, or with a unit

    # [[connection]] tables wire an output of one FMU to an input of another:
    #   [[connection]]
    #   from = "a.y"
    #   to = "b.u"

    [controller.modulation]
    class = "spintether_fmu.controllers.baselines:ConstantCommand"   # import path "module:Class"
    period = 0.05
    delay = false
    measurements = { phi = "tether.phi1" }
    commands = { eps = "tether.eps1" }
    options = { values = { eps = 0.2 } }   # keyword arguments of the class ("50 deg": in rad)

    [plot]                           # what `spintether run --plot` draws
    title = "two-bar tether at eps1 = 0.2"
    variables = [["tether.phi1", "tether.theta1"], "tether.phi1_peak"]  # [a, b]: one panel
    log = ["phi1_peak"]              # log y axis for these (names or bare variable names)
    # bounds = { eps1 = 0.4 }: dashed lines at these values in the variable's panels
    # time_scale = 6.283185307179586, time_label = "orbits": the default for our tether
    # models; angles are drawn in degrees

    [plot.derived]                   # curves computed from the recorded series
    "tether.phi1_peak" = { expression = "peak(tether.phi1, 2 * pi)", unit = "rad" }
"""

from __future__ import annotations

import difflib
import importlib
import math
import os
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

from spintether_fmu.checks import describe_value, number
from spintether_fmu.units import UnitError, parse_quantity

from .master import ConfigurationError, Master, SimulationError
from .plots import DerivedSeries
from .results import Result

__all__ = ["ScenarioError", "Scenario", "load_scenario", "run_scenario", "prepare_output",
           "plot_scenario", "shipped_scenarios"]

_TOP = {"simulation", "fmu", "connection", "controller", "plot"}
_SIMULATION = {"stop_time", "start_time", "output_interval", "rtol", "communication_step",
               "outputs", "controller_timeout"}
_FMU = {"model", "path", "kind", "parameters", "solver", "jacobian", "max_step"}
_CONNECTION = {"from", "to"}
_CONTROLLER = {"class", "period", "delay", "measurements", "commands", "options"}
_PLOT = {"variables", "time_scale", "time_label", "title", "log", "bounds", "derived"}
_DERIVED = {"expression", "unit"}


class ScenarioError(ValueError):
    """A scenario file that cannot be run; the message names the file and the entry."""


def _check_keys(where: str, table: Any, allowed: set[str], required: set[str] = frozenset()):
    if not isinstance(table, dict):
        raise ScenarioError(f"{where} must be a table, not {describe_value(table)}")
    for key in table:
        if key not in allowed:
            hint = difflib.get_close_matches(key, sorted(allowed), n=1)
            raise ScenarioError(f"{where}: unknown key {key!r}"
                                + (f" (did you mean {hint[0]!r}?)" if hint else
                                   f"; allowed: {', '.join(sorted(allowed))}"))
    missing = required - set(table)
    if missing:
        raise ScenarioError(f"{where}: missing {', '.join(sorted(missing))}")


def _number(where: str, value: Any, positive: bool = False) -> float:
    return number(where, value, positive=positive, error=ScenarioError)


def _boolean(where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ScenarioError(f"{where} = {describe_value(value)} must be true or false")
    return value


def _string(where: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise ScenarioError(f"{where} = {describe_value(value)} must be a non-empty string")
    return value


def _with_units(where: str, options: dict) -> dict:
    """Controller options: a string that is a number with a unit ("50 deg") becomes the
    number in SI units (rad); every other value is passed as it is."""
    out = {}
    for key, value in options.items():
        if isinstance(value, str) and value[:1] in "+-.0123456789":
            try:
                value = parse_quantity(value, None, f"{where}.{key}")
            except UnitError as exc:
                raise ScenarioError(str(exc)) from None
        out[key] = value
    return out


def _import(where: str, spec: Any):
    if not isinstance(spec, str) or ":" not in spec:
        raise ScenarioError(f"{where} = {spec!r}: write 'package.module:ClassName'")
    module_name, _, attr = spec.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ScenarioError(f"{where}: cannot import module {module_name!r} ({exc})") from None
    except Exception as exc:       # the module itself fails at import
        raise ScenarioError(f"{where}: importing {module_name!r} failed: "
                            f"{type(exc).__name__}: {exc}") from None
    try:
        found = getattr(module, attr)
    except AttributeError:
        names = [n for n in dir(module) if not n.startswith("_")]
        hint = difflib.get_close_matches(attr, names, n=1)
        raise ScenarioError(f"{where}: module {module_name!r} has no {attr!r}"
                            + (f" (did you mean {hint[0]!r}?)" if hint else "")) from None
    if not callable(found):
        raise ScenarioError(f"{where}: {spec} is a {type(found).__name__}, not a class or "
                            "function")
    return found


class Scenario:
    """A checked scenario, ready to run: every entry is checked here, before the run.

    Parameters
    ----------
    data : dict
        The parsed TOML.
    path : path, optional
        The file (named in every error; relative FMU paths are relative to it).
    progress : bool
        Say on stderr which controller is being set up (a design can take seconds).

    Raises
    ------
    ScenarioError
        Naming the file and the entry.
    """

    def __init__(self, data: dict[str, Any], path: Path | None = None,
                 progress: bool = False):
        self.path = path
        self.name = path.stem if path else "scenario"
        where = str(path) if path else "scenario"
        self.master = Master()
        try:
            self._load(data, where, progress)
        except ConfigurationError as exc:
            self.master.close()
            raise ScenarioError(f"{where}: {exc}") from None
        except BaseException:
            self.master.close()
            raise

    def _load(self, data: dict[str, Any], where: str, progress: bool) -> None:
        _check_keys(where, data, _TOP, {"simulation", "fmu"})
        sim = data["simulation"]
        here = f"{where}: [simulation]"
        _check_keys(here, sim, _SIMULATION, {"stop_time"})
        opts: dict[str, Any] = {"stop_time": _number(f"{here} stop_time", sim["stop_time"])}
        if "start_time" in sim:
            opts["start_time"] = _number(f"{here} start_time", sim["start_time"])
        if not opts["stop_time"] > opts.get("start_time", 0.0):
            raise ScenarioError(f"{here} stop_time = {opts['stop_time']} must be > start_time "
                                f"= {opts.get('start_time', 0.0)}")
        for key in ("output_interval", "rtol", "communication_step", "controller_timeout"):
            if key in sim:
                opts[key] = _number(f"{here} {key}", sim[key], positive=True)
        if not opts.get("rtol", 0.5) < 1:
            raise ScenarioError(f"{here} rtol = {opts['rtol']} must be < 1")
        if "outputs" in sim:
            if not isinstance(sim["outputs"], list) or not all(isinstance(o, str)
                                                               for o in sim["outputs"]):
                raise ScenarioError(f"{here} outputs must be a list of strings")
            opts["outputs"] = sim["outputs"]
        self.run_options = opts
        fmus = data["fmu"]
        if not isinstance(fmus, dict) or not fmus:
            raise ScenarioError(f"{where}: add at least one [fmu.<name>] table")
        for name, spec in fmus.items():
            here = f"{where}: [fmu.{name}]"
            _check_keys(here, spec, _FMU)
            if ("model" in spec) == ("path" in spec):
                raise ScenarioError(f"{here}: give exactly one of 'model' or 'path'")
            for key in ("model", "path", "kind", "solver"):
                if key in spec:
                    _string(f"{here} {key}", spec[key])
            source = spec.get("model")
            if "path" in spec:
                source = Path(spec["path"])
                if not source.is_absolute() and self.path is not None:
                    source = self.path.parent / source
            params = spec.get("parameters", {})
            if not isinstance(params, dict):
                raise ScenarioError(f"{here}: parameters must be a table")
            try:
                self.master.add_fmu(
                    name, source, kind=spec.get("kind", "ModelExchange"), parameters=params,
                    solver=spec.get("solver", "bdf"),
                    jacobian=_boolean(f"{here} jacobian", spec.get("jacobian", True)),
                    max_step=number(f"{here} max_step", spec.get("max_step", math.inf),
                                    positive=True, finite=False, error=ScenarioError))
            except ConfigurationError as exc:
                raise ScenarioError(f"{here}: {exc}") from None
        connections = data.get("connection", [])
        if not isinstance(connections, list):
            raise ScenarioError(f"{where}: 'connection' must be an array of tables "
                                "([[connection]] entries)")
        for k, conn in enumerate(connections):
            here = f"{where}: [[connection]] #{k + 1}"
            _check_keys(here, conn, _CONNECTION, _CONNECTION)
            try:
                self.master.connect(conn["from"], conn["to"])
            except ConfigurationError as exc:
                raise ScenarioError(f"{here}: {exc}") from None
        controllers = data.get("controller", {})
        if not isinstance(controllers, dict):
            raise ScenarioError(f"{where}: 'controller' must be a table of "
                                "[controller.<name>] tables")
        for name, spec in controllers.items():
            self._add_controller(f"{where}: [controller.{name}]", name, spec, progress)
        for ref in opts.get("outputs", []):
            try:
                self.master._ref(ref)
            except ConfigurationError as exc:
                raise ScenarioError(f"{where}: [simulation] outputs: {exc}") from None
        self.plot_options = data.get("plot", {})
        self.derived = _check_plot(f"{where}: [plot]", self.plot_options, self.master,
                                   self.run_options.get("outputs"))

    def _add_controller(self, here: str, name: str, spec: Any, progress: bool) -> None:
        _check_keys(here, spec, _CONTROLLER, {"class", "measurements", "commands"})
        cls = _import(f"{here} class", spec["class"])
        options = spec.get("options", {})
        if not isinstance(options, dict):
            raise ScenarioError(f"{here}: options must be a table")
        options = _with_units(f"{here} options", options)
        period = spec.get("period")
        period = None if period is None else _number(f"{here} period", period, True)
        delay = _boolean(f"{here} delay", spec.get("delay", False))
        t0 = time.perf_counter()
        if progress:
            print(f"setting up controller {name!r} ({spec['class']}) ...", end="",
                  file=sys.stderr, flush=True)
        try:
            controller = cls(**options)
        except Exception as exc:
            if progress:
                print(" failed", file=sys.stderr)
            raise ScenarioError(f"{here}: {spec['class']}(**options) failed: "
                                f"{type(exc).__name__}: {exc}") from None
        if progress:
            print(f" done in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
        try:
            self.master.add_controller(controller, spec["measurements"], spec["commands"],
                                       period=period, delay=delay, name=name)
        except ConfigurationError as exc:
            raise ScenarioError(f"{here}: {exc}") from None

    def run(self, progress: bool = False, on_failure: str = "raise",
            controller_timeout: float | None = None) -> Result:
        """Run the scenario (see :meth:`Master.run
        <spintether_fmu.cosim.master.Master.run>`) with the file's ``[simulation]``
        settings.

        Parameters
        ----------
        progress : bool
            Show a progress bar of the simulated time; it counts in the plot's time unit
            (``[plot] time_scale`` and ``time_label``, e.g. orbits) when the file has
            one, else in FMU time units.
        on_failure : {"raise", "return"}
            On a failure midway, raise
            :class:`~spintether_fmu.cosim.master.SimulationError` or return the partial
            result with ``status == "failed"``.
        controller_timeout : float, optional
            Seconds a controller's ``reset`` or ``step`` may take; overrides the file's
            ``[simulation] controller_timeout``.

        Returns
        -------
        Result
            The run's :class:`~spintether_fmu.cosim.results.Result`.

        Raises
        ------
        spintether_fmu.cosim.scenario.ScenarioError
            A setting the master refuses at run time (named with the file).
        spintether_fmu.cosim.master.SimulationError
            The run failed midway (with ``on_failure="raise"``); ``.result`` is the
            partial result.

        Examples
        --------
        >>> from spintether_fmu.cosim.scenario import Scenario
        >>> scenario = Scenario({
        ...     "simulation": {"stop_time": 1.0, "output_interval": 0.5,
        ...                    "outputs": ["tether.phi1"]},
        ...     "fmu": {"tether": {"model": "TwoBarTether",
        ...                        "parameters": {"inclination": "20 deg"}}}})
        >>> result = scenario.run()
        >>> result.status, result.time.tolist()
        ('completed', [0.0, 0.5, 1.0])
        >>> scenario.close()
        """
        options = dict(self.run_options)
        if controller_timeout is not None:
            options["controller_timeout"] = controller_timeout
        if progress and "time_scale" in self.plot_options:
            progress = (self.plot_options["time_scale"],
                        self.plot_options.get("time_label", "time units"))
        try:
            return self.master.run(progress=progress, on_failure=on_failure, **options)
        except ConfigurationError as exc:
            raise ScenarioError(f"{self.path or 'scenario'}: {exc}") from None

    def close(self) -> None:
        """Free the scenario's FMU instances (its master's); the scenario cannot run
        afterwards."""
        self.master.close()


def shipped_scenarios() -> dict[str, Path]:
    """The scenario files that come with the package, by name (``spin_hold``, ...): the
    closed loops of the controllers. In a source checkout they are ``scenarios/``.

    Returns
    -------
    dict of str to Path
        File stem -> ``.toml`` file, sorted by name; empty if no scenario folder is
        installed.

    Examples
    --------
    >>> from spintether_fmu.cosim.scenario import shipped_scenarios
    >>> "spin_hold" in shipped_scenarios()
    True
    """
    package = Path(__file__).resolve().parent.parent      # spintether_fmu/ when installed
    for folder in (package / "scenarios", package.parent / "scenarios"):
        if folder.is_dir():
            return {p.stem: p for p in sorted(folder.glob("*.toml"))}
    return {}


def load_scenario(path: str | Path, progress: bool = False) -> Scenario:
    """Read and check a scenario file (all errors name the file and the entry).

    Parameters
    ----------
    path : str or path
        A scenario file, or the name of a shipped one (:func:`shipped_scenarios`, e.g.
        ``"spin_hold"``; a file of that name in the working folder comes first).
    progress : bool
        Say on stderr which controller is being set up (a design can take seconds).

    Returns
    -------
    Scenario
        Checked and ready to run (close it, or its FMU instances stay loaded).

    Raises
    ------
    spintether_fmu.cosim.scenario.ScenarioError
        No such file or shipped scenario (with the closest name), a file that is not
        UTF-8 text or not valid TOML, or any entry the checks of :class:`Scenario`
        refuse.

    Examples
    --------
    >>> from spintether_fmu.cosim.scenario import load_scenario
    >>> load_scenario("spin_hol")
    Traceback (most recent call last):
    ...
    spintether_fmu.cosim.scenario.ScenarioError: no scenario file spin_hol and no shipped scenario of that name (did you mean 'spin_hold'?); shipped: ...
    """
    path = Path(path)
    shipped = shipped_scenarios()
    if not path.exists() and path.parent == Path(".") and path.stem in shipped \
            and path.suffix in ("", ".toml"):
        path = shipped[path.stem]
    elif not path.exists() and path.parent == Path(".") and path.suffix == "":
        hint = difflib.get_close_matches(path.name, list(shipped), n=1)
        raise ScenarioError(f"no scenario file {path} and no shipped scenario of that name"
                            + (f" (did you mean {hint[0]!r}?)" if hint else "")
                            + f"; shipped: {', '.join(shipped)}")
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario {path}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") \
            from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML: {exc}") from None
    return Scenario(data, path, progress=progress)


def prepare_output(out_dir: str | Path) -> Path:
    """Make sure results can be written to ``out_dir`` (created if missing), before a run.

    An empty probe file is written and removed.

    Parameters
    ----------
    out_dir : str or Path
        The output folder (its parents are created too).

    Returns
    -------
    Path
        ``out_dir``.

    Raises
    ------
    ScenarioError
        ``out_dir`` is a file, or cannot be created or written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"output folder {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ScenarioError(f"cannot write results to {out}: {exc.strerror or exc}") from None
    return out


def run_scenario(path: str | Path, out_dir: str | Path | None = None, plot: bool = False,
                 progress: bool = False, controller_timeout: float | None = None) -> Result:
    """Run a scenario file; with ``out_dir``, write ``<name>.csv``, ``<name>.npz`` (and
    ``<name>.png`` with ``plot``).

    The output folder is checked before the run. A failed run still writes its partial
    result, then raises :class:`spintether_fmu.cosim.master.SimulationError`; so does an
    interrupted one (Ctrl-C: the ``KeyboardInterrupt`` is re-raised after the write, with
    the partial result as its ``result``). Every file is written atomically.

    Parameters
    ----------
    path : str or Path
        A scenario file, or the name of a shipped one (:func:`load_scenario`).
    out_dir : str or Path, optional
        Where to write the results; default: nothing is written.
    plot : bool
        Also write the figure of the ``[plot]`` table (:func:`plot_scenario`), when the
        run recorded any point.
    progress : bool
        Report the controllers' set-up on stderr and show a progress bar of the run.
    controller_timeout : float, optional
        Seconds a controller's ``reset`` or ``step`` may take (overrides the file's).

    Returns
    -------
    Result
        The completed run's :class:`~spintether_fmu.cosim.results.Result`.

    Raises
    ------
    spintether_fmu.cosim.scenario.ScenarioError
        The file or an entry is wrong, or ``out_dir`` cannot be written.
    spintether_fmu.cosim.master.SimulationError
        The run failed midway (its partial result written first).
    KeyboardInterrupt
        The run was interrupted (its partial result written first).

    Examples
    --------
    >>> from pathlib import Path
    >>> from spintether_fmu.cosim.scenario import run_scenario
    >>> with open("tiny.toml", "w", encoding="utf-8") as toml:
    ...     for line in ("[simulation]", "stop_time = 1.0", 'outputs = ["tether.phi1"]',
    ...                  "[fmu.tether]", 'model = "TwoBarTether"'):
    ...         print(line, file=toml)
    >>> result = run_scenario("tiny.toml", out_dir="out")
    >>> sorted(p.name for p in Path("out").iterdir())
    ['tiny.csv', 'tiny.npz']
    """
    if out_dir is not None:
        prepare_output(out_dir)
    scenario = load_scenario(path, progress=progress)
    try:
        try:
            result = scenario.run(progress=progress, controller_timeout=controller_timeout)
        except (SimulationError, KeyboardInterrupt) as exc:
            partial = getattr(exc, "result", None)
            if out_dir is not None and partial is not None:
                _write(scenario, partial, Path(out_dir), plot)
            raise
        if out_dir is not None:
            _write(scenario, result, Path(out_dir), plot)
        return result
    finally:
        scenario.close()


def _check_plot(where: str, table: Any, master: Master,
                outputs: list[str] | None) -> list[DerivedSeries]:
    """Check the ``[plot]`` table before the run (a typo must not cost a long run); return
    its derived series."""
    _check_keys(where, table, _PLOT)
    for key in ("title", "time_label"):
        if key in table and not isinstance(table[key], str):
            raise ScenarioError(f"{where} {key} = {table[key]!r} must be a string")
    if "time_scale" in table:
        _number(f"{where} time_scale", table["time_scale"], positive=True)
    log = table.get("log", [])
    if not isinstance(log, list) or not all(isinstance(n, str) for n in log):
        raise ScenarioError(f"{where} log must be a list of variable names")
    bounds = table.get("bounds", {})
    if not isinstance(bounds, dict):
        raise ScenarioError(f"{where} bounds must be a table of name = value (or [values])")
    for name, value in bounds.items():
        for v in value if isinstance(value, list) else [value]:
            _number(f"{where} bounds {name!r}", v)
    derived = _derived_series(f"{where[:-1]}.derived]", table.get("derived", {}), master,
                              outputs)
    variables = table.get("variables", [])
    if not isinstance(variables, list):
        raise ScenarioError(f"{where} variables must be a list (of names, or of lists of "
                            "names: one panel each)")
    known = {d.name for d in derived}
    for entry in variables:
        for name in [entry] if isinstance(entry, str) else entry if isinstance(entry, list) \
                else [entry]:
            if not isinstance(name, str):
                raise ScenarioError(f"{where} variables: {name!r} is not a name")
            if name in known:
                continue
            if outputs is not None and name not in outputs:
                hint = difflib.get_close_matches(name, sorted(outputs) + sorted(known), n=1)
                raise ScenarioError(f"{where} variables: {name!r} is neither recorded "
                                    "([simulation] outputs) nor derived ([plot.derived])"
                                    + (f"; did you mean {hint[0]!r}?" if hint else ""))
            try:
                master._ref(name)
            except ConfigurationError as exc:
                raise ScenarioError(f"{where} variables: {exc}") from None
    return derived


def _derived_series(where: str, table: Any, master: Master,
                    outputs: list[str] | None) -> list[DerivedSeries]:
    """The ``[plot.derived]`` series, checked against the FMUs and the recorded outputs."""
    if not isinstance(table, dict):
        raise ScenarioError(f"{where} must be a table of name = {{ expression = ..., "
                            "unit = ... }} entries")
    found = []
    for name, spec in table.items():
        here = f"{where} {name!r}"
        _check_keys(here, spec, _DERIVED, {"expression"})
        if not all(isinstance(spec.get(k, ""), str) for k in _DERIVED):
            raise ScenarioError(f"{here}: expression and unit must be strings")
        try:
            series = DerivedSeries(name, spec["expression"], spec.get("unit", ""))
        except ValueError as exc:
            raise ScenarioError(f"{where}: {exc}") from None
        for ref in series.series:
            instance = ref.split(".")[0]
            if instance not in master.nodes:
                hint = difflib.get_close_matches(instance, list(master.nodes), n=1)
                raise ScenarioError(f"{here}: no FMU named {instance!r} (in {ref})"
                                    + (f"; did you mean {hint[0]!r}?" if hint else ""))
            try:
                master.nodes[instance].variable(ref.split(".", 1)[1])
            except ConfigurationError as exc:
                raise ScenarioError(f"{here}: {exc}") from None
            if outputs is not None and ref not in outputs:
                raise ScenarioError(f"{here}: {ref} is not recorded; add it to "
                                    "[simulation] outputs")
        found.append(series)
    return found


def plot_scenario(scenario: Scenario, result: Result, path: str | Path | None = None):
    """The figure of a scenario's ``[plot]`` table for ``result`` (saved if ``path``).

    The ``[plot]`` entries are those of :meth:`Result.plot
    <spintether_fmu.cosim.results.Result.plot>`; the title defaults to the scenario's
    name, the ``[plot.derived]`` series are evaluated on ``result``.

    Parameters
    ----------
    scenario : Scenario
        The scenario whose ``[plot]`` table is drawn.
    result : Result
        A run of it (:class:`~spintether_fmu.cosim.results.Result`).
    path : str or Path, optional
        Also write the figure here (PNG unless the suffix says otherwise).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, open in ``matplotlib.pyplot`` (close it when done).

    Raises
    ------
    spintether_fmu.cosim.scenario.ScenarioError
        A derived series reads a series that ``result`` did not record.
    KeyError
        A plotted variable is not recorded in ``result``.
    """
    opts = scenario.plot_options
    derived = {}
    for series in scenario.derived:
        try:
            derived[series.name] = (series.evaluate(result), series.unit)
        except KeyError as exc:
            raise ScenarioError(f"{scenario.path or 'scenario'}: [plot.derived] "
                                f"{series.name!r}: {exc.args[0]}") from None
    scale = opts.get("time_scale")
    return result.plot(opts.get("variables"), path=path,
                       time_scale=None if scale is None else float(scale),
                       time_label=opts.get("time_label"),
                       title=opts.get("title", scenario.name), derived=derived,
                       log=opts.get("log", ()), bounds=opts.get("bounds"))


def _write(scenario: Scenario, result: Result, out: Path, plot: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    result.to_csv(out / f"{scenario.name}.csv")
    result.save(out / f"{scenario.name}.npz")
    if plot and len(result.time):
        fig = plot_scenario(scenario, result, out / f"{scenario.name}.png")
        import matplotlib.pyplot as plt

        plt.close(fig)
