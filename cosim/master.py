"""The co-simulation master: FMUs (Model Exchange or Co-Simulation) connected output to
input, with Python controllers sampled at their own periods.

One solver loop serves scenarios, tests, examples and the analyses:

* Communication points are the union of the output grid, every controller's sample times
  ``t0 + k T`` and the stop time (plus ``communication_step`` if FMUs are connected).
* At a communication point: connections are propagated (outputs to inputs), controllers
  due there read their measurements and their commands are applied (at once, or one
  sample later with ``delay=True``), outputs are recorded.
* Between points each FMU advances: Co-Simulation FMUs by ``fmi2DoStep``; Model Exchange
  FMUs by CVode (FMPy's SUNDIALS) with the FMU's directional derivatives as Jacobian,
  state events located by root finding (the FMI 2.0 definition: an indicator changing
  sign), time events honoured. CVode is re-initialized only where the solution is not
  smooth: after an event or where an input actually changed value.
"""

from __future__ import annotations

import difflib
import math
import os
import queue
import signal
import threading
import time as _time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spintether_fmu.checks import choice, describe_value, number
from spintether_fmu.fmi import ExtractedFMU, FMIError, FMUArchiveError, FMUInstance, open_fmu
from spintether_fmu.units import UnitError, parse_quantity

from .controller import Controller, as_controller

from .cvode import CVodeIntegrator, IntegratorError
from .results import ControllerLog, Event, Result

__all__ = ["Master", "SimulationError", "ConfigurationError", "ControllerError"]


#: the most communication points a run may have (output grid, samples, exchange steps)
_MAX_POINTS = 10**8


class ConfigurationError(ValueError):
    """The simulation is set up wrongly (unknown FMU or variable, bad connection, ...)."""


class ControllerError(RuntimeError):
    """A controller raised or returned something unusable; names the controller and time."""


class SimulationError(RuntimeError):
    """A run failed midway. ``result`` holds everything recorded up to the failure.

    Raised by :meth:`Master.run` with ``on_failure="raise"`` (the default).

    Parameters
    ----------
    message : str
        When and where the run failed, and why (``"run failed at t = ... in <source>:
        <reason>"``).
    result : Result
        The run's result up to the failure: ``status == "failed"``, ``failure`` set.

    Attributes
    ----------
    result : Result
        As given.
    """

    def __init__(self, message: str, result: Result):
        super().__init__(message)
        self.result = result


def _load(fmu: str | Path | ExtractedFMU) -> ExtractedFMU:
    # the one loader (spintether_fmu.fmi.open_fmu), its errors as configuration errors
    try:
        return open_fmu(fmu)
    except (OSError, FMUArchiveError) as exc:     # missing file, unusable FMU folder
        raise ConfigurationError(str(exc)) from None
    except Exception as exc:     # FMPy's reader: a missing or invalid modelDescription.xml
        raise ConfigurationError(f"{fmu} is not a readable FMU: {exc}") from None


@dataclass
class _Node:
    """One FMU in the simulation."""

    name: str
    fmu: ExtractedFMU
    kind: str
    parameters: dict[str, float]
    solver: dict[str, Any]
    inst: FMUInstance | None = None
    integrator: CVodeIntegrator | None = None
    next_time_event: float = math.inf
    inputs_changed: bool = False
    do_step: Any = None            # raw fmi2DoStep (CS): the inner loop avoids wrappers
    component: Any = None
    stats: dict[str, int] = field(default_factory=lambda: {"steps": 0, "events": 0})

    def variable(self, var: str):
        try:
            return self.fmu.variable(var)
        except KeyError:
            names = [v.name for v in self.fmu.model_description.modelVariables]
            raise ConfigurationError(f"FMU {self.name!r} has no variable {var!r}"
                                     + suggestion(var, names)) from None


def suggestion(name: str, names: Sequence[str]) -> str:
    """``" (did you mean 'x'?)"`` for a close name, else the list of names."""
    close = difflib.get_close_matches(str(name), list(names), n=3, cutoff=0.6)
    if close:
        return " (did you mean " + " or ".join(repr(c) for c in close) + "?)"
    return f"; it has {', '.join(names)}"


@dataclass
class _Slot:
    """A controller in the simulation, with its wiring."""

    name: str
    controller: Controller
    period: float
    delay: bool
    measurements: dict[str, tuple[str, str]]   # controller name -> (node, variable)
    commands: dict[str, tuple[str, str]]
    readers: list = field(default_factory=list)
    writers: dict = field(default_factory=dict)
    pending: dict[str, float] | None = None
    last: dict[str, float] = field(default_factory=dict)
    log: ControllerLog | None = None
    k: int = 0
    call: Any = None               # how reset/step are called (directly or watched)


class Master:
    """Co-simulate FMUs and controllers.

    Examples
    --------
    >>> from spintether_fmu.cosim.master import Master
    >>> def modulation(t, y):            # a controller: any callable, given a period
    ...     return {"eps": 0.2 * (1 - 2.0 * y["phi"])}
    >>> with Master() as m:
    ...     m.add_fmu("tether", "TwoBarTether", parameters={"inclination": 0.5})
    ...     m.add_controller(modulation, measurements={"phi": "tether.phi1"},
    ...                      commands={"eps": "tether.eps1"}, period=0.05)
    ...     result = m.run(stop_time=6.28, output_interval=0.1)
    >>> sorted(result.controllers)
    ['modulation']
    >>> result.status
    'completed'
    """

    def __init__(self) -> None:
        self.nodes: dict[str, _Node] = {}
        self.connections: list[tuple[tuple[str, str], tuple[str, str]]] = []
        self.slots: list[_Slot] = []

    # -- configuration --------------------------------------------------------------------

    def add_fmu(self, name: str, fmu: str | Path | ExtractedFMU, kind: str = "ModelExchange",
                parameters: Mapping[str, float] | None = None, solver: str = "bdf",
                jacobian: bool = True, max_step: float = math.inf) -> None:
        """Add an FMU.

        Parameters
        ----------
        name : str
            Name used in connections and result series (``"<name>.<variable>"``).
        fmu : str, path or ExtractedFMU
            One of our model identifiers, an ``.fmu`` path, or an extracted FMU.
        kind : {"ModelExchange", "CoSimulation"}
        parameters : mapping
            Parameter and start values by variable name, set before initialization: numbers
            in the variable's unit, or strings with a unit (``"50 deg"``).
        solver : {"bdf", "adams"}
            CVode's method for Model Exchange.
        jacobian : bool
            Give CVode the FMU's directional derivatives as Jacobian (ME).
        max_step : float
            CVode's largest step (ME).
        """
        if not isinstance(name, str) or not name or "." in name:
            raise ConfigurationError(f"FMU name {name!r} must be a non-empty string without "
                                     "'.'")
        if name in self.nodes:
            raise ConfigurationError(f"an FMU named {name!r} was already added")
        choice("kind", kind, ("ModelExchange", "CoSimulation"), ConfigurationError)
        choice("solver", solver, ("bdf", "adams"), ConfigurationError)
        if not isinstance(jacobian, (bool, np.bool_)):
            raise ConfigurationError(f"jacobian = {describe_value(jacobian)} must be True or "
                                     "False")
        max_step = number("max_step", max_step, positive=True, finite=False,
                          error=ConfigurationError)
        if parameters is not None and not isinstance(parameters, Mapping):
            raise ConfigurationError(f"parameters = {describe_value(parameters)} must be a "
                                     "mapping of variable names to numbers")
        if not isinstance(fmu, (str, Path, ExtractedFMU)) or (isinstance(fmu, str) and not fmu):
            raise ConfigurationError(f"fmu = {describe_value(fmu)}: give a model identifier, "
                                     "an .fmu path or an ExtractedFMU")
        node = _Node(name, _load(fmu), kind, {},
                     {"method": solver, "jacobian": bool(jacobian), "max_step": max_step})
        md = node.fmu.model_description
        if (md.modelExchange if kind == "ModelExchange" else md.coSimulation) is None:
            raise ConfigurationError(f"FMU {name!r} ({md.modelName}) does not support {kind}")
        for var, value in (parameters or {}).items():
            if not isinstance(var, str):
                raise ConfigurationError(f"FMU {name!r}: parameter name {var!r} must be a string")
            sv = node.variable(var)
            if sv.causality not in ("parameter", "input") and sv.initial not in ("exact", "approx"):
                raise ConfigurationError(f"{name}.{var} is a {sv.causality} variable and "
                                         "cannot be set before the run")
            if isinstance(value, str):      # a quantity with a unit: "50 deg"
                try:
                    value = parse_quantity(value, sv.unit, f"{name}.{var}")
                except UnitError as exc:
                    raise ConfigurationError(str(exc)) from None
            node.parameters[var] = number(f"{name}.{var}", value, error=ConfigurationError)
        self.nodes[name] = node

    def _ref(self, ref: str) -> tuple[str, str]:
        """``"fmu.var"`` (or ``"var"`` with a single FMU) -> (fmu, var), checked."""
        if not isinstance(ref, str) or not ref:
            raise ConfigurationError(f"variable reference {ref!r} must be a non-empty string")
        if "." in ref and ref.split(".", 1)[0] in self.nodes:
            node, var = ref.split(".", 1)
        elif len(self.nodes) == 1:
            node, var = next(iter(self.nodes)), ref
        else:
            raise ConfigurationError(f"{ref!r}: write '<fmu>.<variable>' with one of the "
                                     f"FMUs {', '.join(self.nodes) or '(none added yet)'}")
        self.nodes[node].variable(var)
        return node, var

    def connect(self, source: str, target: str) -> None:
        """Feed an FMU output (or state) into another FMU's input at every communication
        point.

        Parameters
        ----------
        source : str
            ``"fmu.variable"`` to read: any variable that is not an input (an output, a
            state, a parameter, a local).
        target : str
            ``"fmu.variable"`` of an input of another FMU (an FMU cannot feed itself:
            use a controller for feedback), not yet connected.

        Raises
        ------
        spintether_fmu.cosim.master.ConfigurationError
            An unknown FMU or variable; ``target`` is not an input or is connected
            already; ``source`` is an input; both are of the same FMU.
        """
        src, dst = self._ref(source), self._ref(target)
        s_var = self.nodes[src[0]].variable(src[1])
        d_var = self.nodes[dst[0]].variable(dst[1])
        if d_var.causality != "input":
            raise ConfigurationError(f"cannot connect {source} -> {target}: {target} is "
                                     f"{d_var.causality}, not an input")
        if s_var.causality == "input":
            raise ConfigurationError(f"cannot connect {source} -> {target}: {source} is an "
                                     "input, not an output")
        if any(c[1] == dst for c in self.connections):
            raise ConfigurationError(f"{target} is already connected")
        if src[0] == dst[0]:
            raise ConfigurationError(f"{source} -> {target} connects an FMU to itself; "
                                     "use a controller for feedback")
        self.connections.append((src, dst))

    def add_controller(self, controller: Any, measurements: Mapping[str, str] | Sequence[str],
                       commands: Mapping[str, str] | Sequence[str],
                       period: float | None = None, delay: bool = False,
                       name: str | None = None) -> None:
        """Add a controller.

        Parameters
        ----------
        controller : Controller or callable
            See :mod:`spintether_fmu.cosim.controller`.
        measurements, commands : mapping or list
            ``{controller name: "fmu.variable"}``; a list of ``"fmu.variable"`` uses the
            variable names as controller names.
        period : float, optional
            Sampling period (default: the controller's ``period``).
        delay : bool
            Apply each sample's commands one period later (a computation delay of one
            sample); until the first delayed command arrives the inputs keep their values.
        name : str, optional
            The controller's name in the result (``result.controllers[name]``). Default:
            a function's ``__name__``, an object's class name (``"controller"`` for a
            lambda), with ``_2``, ``_3``, ... if taken.

        Measurements may name any variable of an FMU: outputs, states, inputs,
        parameters, calculated parameters and local variables; each is read at every
        sample (so a calculated parameter such as a derived scale factor is available to
        the controller). Commands must name inputs.
        """
        if name is not None and (not isinstance(name, str) or not name):
            raise ConfigurationError(f"controller name {describe_value(name)} must be a "
                                     "non-empty string")
        if period is not None:
            period = number(f"period of controller {name!r}" if name else "period", period,
                            positive=True, error=ConfigurationError)
        if not isinstance(delay, (bool, np.bool_)):
            raise ConfigurationError(f"delay = {describe_value(delay)} must be True or False")
        try:
            ctrl = as_controller(controller, period)
        except (TypeError, ValueError) as exc:
            raise ConfigurationError(f"controller {name or describe_value(controller)}: "
                                     f"{exc}") from None
        if name is None:
            name = _default_name(controller, {s.name for s in self.slots})
        if any(s.name == name for s in self.slots):
            raise ConfigurationError(f"a controller named {name!r} was already added")

        def wiring(spec, what):
            if isinstance(spec, Mapping):
                items = list(spec.items())
            elif isinstance(spec, Sequence) and not isinstance(spec, str):
                items = [(ref.split(".", 1)[-1] if isinstance(ref, str) else ref, ref)
                         for ref in spec]
            else:
                raise ConfigurationError(f"controller {name!r}: {what} = "
                                         f"{describe_value(spec)} must be a mapping "
                                         "{name: 'fmu.variable'} or a list of 'fmu.variable'")
            out = {}
            for key, ref in items:
                if not isinstance(key, str) or not key:
                    raise ConfigurationError(f"controller {name!r}: {what} name "
                                             f"{describe_value(key)} must be a non-empty "
                                             "string")
                node, var = self._ref(ref)
                sv = self.nodes[node].variable(var)
                if what == "commands" and sv.causality != "input":
                    raise ConfigurationError(f"controller {name!r} commands {ref}, which is "
                                             f"{sv.causality}, not an input")
                if what == "commands" and any(c[1] == (node, var) for c in self.connections):
                    raise ConfigurationError(f"{ref} is driven by a connection already")
                out[key] = (node, var)
            return out

        meas = wiring(measurements, "measurements")
        cmds = wiring(commands, "commands")
        for slot in self.slots:
            clash = set(slot.commands.values()) & set(cmds.values())
            if clash:
                raise ConfigurationError(f"{clash} already commanded by controller {slot.name!r}")
        self.slots.append(_Slot(name, ctrl, float(ctrl.period), bool(delay), meas, cmds))

    # -- running --------------------------------------------------------------------------

    def _initialize(self, node: _Node, t0: float, stop: float, rtol: float) -> None:
        if node.inst is None:
            node.inst = node.fmu.instantiate(node.kind, name=node.name)
        else:
            node.inst.reset()        # reuse the instance: no new extraction or load
        node.integrator = None
        node.next_time_event = math.inf
        node.stats = {"steps": 0, "events": 0}
        inst = node.inst
        # rtol is CVode's (Model Exchange); a Co-Simulation FMU keeps its own cs_tolerance
        inst.setupExperiment(startTime=t0, stopTime=stop,
                             tolerance=rtol if node.kind == "ModelExchange" else None)
        inst.enterInitializationMode()
        try:
            inst.set({k: float(v) for k, v in node.parameters.items()})
        except FMIError as exc:
            raise ConfigurationError(f"FMU {node.name!r}: {exc}") from None
        try:
            inst.exitInitializationMode()
        except FMIError as exc:
            raise ConfigurationError(f"FMU {node.name!r}: {exc}") from None
        if node.kind == "CoSimulation":
            import ctypes

            node.do_step = inst.raw("fmi2DoStep", ctypes.c_double, ctypes.c_double, ctypes.c_int)
            node.component = inst.component
        if node.kind == "ModelExchange":
            self._event_iteration(node, t0, initial=True)
            inst.enterContinuousTimeMode()
            node.integrator = CVodeIntegrator(
                inst, t0, rtol=rtol, method=node.solver["method"],
                jacobian=node.solver["jacobian"], max_step=node.solver["max_step"])

    def _event_iteration(self, node: _Node, t: float, initial: bool = False) -> bool:
        inst = node.inst
        while True:
            info = inst.newDiscreteStates()
            needed, terminate, _, _, defined, next_time = info
            if terminate:
                return True
            if not needed:
                break
        node.next_time_event = next_time if defined else math.inf
        return False

    def _handle_event(self, node: _Node, t: float, kind: str, result: Result) -> None:
        inst = node.inst
        inst.enterEventMode()
        terminate = self._event_iteration(node, t)
        inst.enterContinuousTimeMode()
        node.integrator.restart(t)
        node.stats["events"] += 1
        result.events.append(Event(t, node.name, kind))
        if terminate:
            raise _Terminate(node.name, t)

    def _advance(self, node: _Node, t: float, t_next: float, result: Result) -> None:
        if node.kind == "CoSimulation":
            mark = len(node.inst.messages)
            status = node.do_step(node.component, t, t_next - t, 1)
            if status > 1:     # what the FMU said during this call only
                raise FMIError("fmi2DoStep", status, node.inst.messages[mark:])
            node.stats["steps"] += 1
            return
        integ = node.integrator
        if node.inputs_changed:     # a jump in an input: the solution has a kink here
            integ.restart(t)
            node.inputs_changed = False
        while integ.t < t_next:
            target = min(t_next, node.next_time_event)
            reached, root = integ.advance(target)
            enter, terminate = node.inst.completedIntegratorStep()
            if terminate:
                raise _Terminate(node.name, reached)
            if root:
                crossed = integ.roots_found()
                which = ",".join(str(k) for k in np.nonzero(crossed)[0])
                self._handle_event(node, reached, f"state event (indicators {which})", result)
            elif reached >= node.next_time_event:
                self._handle_event(node, reached, "time event", result)
            elif enter:
                self._handle_event(node, reached, "step event", result)

    def run(self, stop_time: float, start_time: float = 0.0,
            output_interval: float | None = None, outputs: Sequence[str] | None = None,
            rtol: float = 1e-8, communication_step: float | None = None,
            progress: bool | tuple[float, str] = False, on_failure: str = "raise",
            controller_timeout: float | None = None) -> Result:
        """Run from ``start_time`` to ``stop_time``.

        Parameters
        ----------
        stop_time, start_time : float
            FMU time units.
        output_interval : float, optional
            Spacing of recorded points (default: 500 intervals); the stop time is always
            recorded too.
        outputs : list of str, optional
            ``"fmu.variable"`` names to record (default: every input, output and state).
        rtol : float
            CVode's relative tolerance for ME FMUs (absolute: ``rtol * nominal``).
        communication_step : float, optional
            Largest step between data exchanges of connected FMUs (default: the output
            interval).
        progress : bool or (scale, unit)
            Show a tqdm progress bar of the simulated time, in FMU time units, or in
            ``unit`` = ``scale`` FMU time units (e.g. ``(2 * math.pi, "orbits")``).
        on_failure : {"raise", "return"}
            On a failure midway, raise :class:`SimulationError` (its ``result`` keeps the
            partial result) or return the partial result with ``status == "failed"``.
        controller_timeout : float, optional
            Seconds a controller's ``reset`` or ``step`` may take; a controller that takes
            longer ends the run with a failure naming it (its partial result kept). The
            calls then run in a helper thread. Default: no limit.

        Returns
        -------
        Result

        Raises
        ------
        ConfigurationError
            A bad argument, or a run whose recorded output would not fit in memory.
        SimulationError
            The run failed midway (``on_failure="raise"``); ``.result`` is the partial
            result. A ``KeyboardInterrupt`` (Ctrl-C) propagates with the partial result as
            its ``result`` attribute.
        """
        if not self.nodes:
            raise ConfigurationError("add at least one FMU before running")
        stop_time = number("stop_time", stop_time, error=ConfigurationError)
        start_time = number("start_time", start_time, error=ConfigurationError)
        if not stop_time > start_time:
            raise ConfigurationError(f"stop_time = {stop_time} must be > start_time = {start_time}")
        if not math.isfinite(stop_time - start_time):
            raise ConfigurationError(f"stop_time - start_time = {stop_time - start_time} "
                                     "must be finite")
        if output_interval is None:
            output_interval = (stop_time - start_time) / 500
        output_interval = number("output_interval", output_interval, positive=True,
                                 error=ConfigurationError)
        if communication_step is not None:
            communication_step = number("communication_step", communication_step,
                                        positive=True, error=ConfigurationError)
        choice("on_failure", on_failure, ("raise", "return"), ConfigurationError)
        rtol = number("rtol", rtol, error=ConfigurationError)
        if not (0 < rtol < 1):
            raise ConfigurationError(f"rtol = {rtol!r} must be in (0, 1)")
        if controller_timeout is not None:
            controller_timeout = number("controller_timeout", controller_timeout,
                                        positive=True, error=ConfigurationError)
        scale, unit = _progress_unit(progress)
        if outputs is not None and (isinstance(outputs, str) or not isinstance(outputs, Sequence)):
            raise ConfigurationError(f"outputs = {describe_value(outputs)} must be a list of "
                                     "'fmu.variable' names")
        names = self._output_names(outputs)
        schedule = _Schedule(start_time, stop_time, output_interval,
                             {f"period of controller {s.name!r}": s.period for s in self.slots},
                             (communication_step or output_interval) if self.connections
                             else None)
        self._check_memory(schedule, len(names))
        result = Result([f"{n}.{v}" for n, v in names],
                        {f"{n}.{v}": self.nodes[n].variable(v).unit or "" for n, v in names},
                        {f"{n}.{v}": self.nodes[n].variable(v).description or ""
                         for n, v in names})
        wall0 = _time.perf_counter()
        t = start_time
        source = "master"
        bar = None
        for slot in self.slots:
            slot.call = _Watchdog(slot.name, controller_timeout) if controller_timeout \
                else _direct
        try:
            for node in self.nodes.values():
                source = node.name
                self._initialize(node, start_time, stop_time, rtol)
            readers = self._readers(names)
            self._wire(result)
            for slot in self.slots:
                source = slot.name
                self._call(slot, "reset", start_time, slot.controller.reset, start_time)
            nodes = list(self.nodes.values())
            links = self._links
            if scale:
                from tqdm import tqdm
                bar = tqdm(total=round((stop_time - start_time) / scale, 2), unit=unit,
                           leave=False, bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} "
                           "{unit} [{elapsed}<{remaining}]")
            points = iter(schedule)
            tc, due, record = next(points)
            k = 0
            while True:
                t = tc
                if links:
                    source = "connections"
                    self._propagate()
                for i in due:
                    slot = self.slots[i]
                    source = slot.name
                    self._sample(slot, tc, result)
                if record:
                    result.record(tc, np.concatenate([r() for r in readers]) if readers
                                  else np.zeros(0))
                following = next(points, None)
                if following is None:
                    break
                t_next = following[0]
                for node in nodes:
                    source = node.name
                    self._advance(node, tc, t_next, result)
                k += 1
                if bar is not None and k % 512 == 0:
                    bar.update(round((t_next - start_time) / scale, 2) - bar.n)
                tc, due, record = following
            result.status = "completed"
        except _Terminate as term:
            result.status = "completed"
            result.events.append(Event(term.time, term.node, "terminate",
                                       "the FMU requested the end of the simulation"))
        except ConfigurationError:
            raise
        except (FMIError, IntegratorError, ControllerError) as exc:
            self._fail(result, t, source, exc)
        except KeyboardInterrupt as exc:
            self._fail(result, t, source, "interrupted (Ctrl-C)")
            result.status = "interrupted"
            exc.result = result
            raise
        except Exception as exc:          # a defect or an unforeseen input: keep the result
            self._fail(result, t, source, f"{type(exc).__name__}: {exc}")
        finally:
            if bar is not None:
                bar.close()
            for slot in self.slots:
                slot.call.close()
            result.metadata.update(self._metadata(start_time, stop_time, output_interval, rtol,
                                                  _time.perf_counter() - wall0))
        if result.status == "failed" and on_failure == "raise":
            raise SimulationError(f"run failed at t = {result.failure['time']:.9g} in "
                                  f"{result.failure['source']}: {result.failure['reason']}",
                                  result)
        return result

    def _call(self, slot: "_Slot", what: str, t: float, function, *args):
        """A controller's ``reset``/``step``, its exceptions and hangs as ControllerError."""
        try:
            return slot.call(function, *args)
        except _Hung:
            raise ControllerError(f"controller {slot.name!r} did not return from {what}() "
                                  f"within {slot.call.timeout:g} s at t = {t:.9g} (its thread "
                                  "is left behind)") from None
        except Exception as exc:
            where = "" if what == "step" else f" in {what}()"
            raise ControllerError(f"controller {slot.name!r} raised{where} at t = {t:.9g}: "
                                  f"{type(exc).__name__}: {exc}") from exc

    def _check_memory(self, schedule: "_Schedule", n_names: int) -> None:
        """Refuse a run whose recorded output (series and controller logs) would not fit."""
        rows = schedule.counts[0] + 2
        need = rows * (n_names + 1) * 8
        for slot, n in zip(self.slots, schedule.counts[1:]):
            # Python floats in lists: about 32 bytes a value
            need += (n + 2) * (2 + len(slot.measurements) + len(slot.commands)) * 32
        have = _available_memory()
        if have is not None and need > 0.8 * have:
            raise ConfigurationError(
                f"the run would record about {need / 2**30:.3g} GiB ({rows:.3g} output rows of "
                f"{n_names} series and the controller logs) but only {have / 2**30:.3g} GiB "
                "of memory is available: raise output_interval, record fewer outputs or "
                "split the run")

    def _fail(self, result: Result, t: float, source: str, exc: Exception) -> None:
        reached = t
        node = self.nodes.get(source)
        if node is not None and node.integrator is not None:
            reached = node.integrator.t
        elif node is not None and node.kind == "CoSimulation" and node.inst is not None:
            try:   # a discarded step keeps the FMU at its last accepted time
                reached = float(node.inst.getRealStatus(2))   # fmi2LastSuccessfulTime
            except Exception:
                pass
        result.status = "failed"
        result.failure = {"time": reached, "source": source, "reason": str(exc)}
        result.events.append(Event(reached, source, "failure", str(exc)))

    def _output_names(self, outputs):
        if outputs is not None:
            return [self._ref(o) for o in outputs]
        names = []
        for node in self.nodes.values():
            md = node.fmu.model_description
            states = {d.variable.derivative.name for d in md.derivatives}
            for v in md.modelVariables:
                if v.type == "Real" and (v.causality in ("output", "input")
                                         or v.name in states):
                    names.append((node.name, v.name))
        return names

    def _readers(self, names):
        readers = []
        # group consecutive names of the same node into one fmi2GetReal call
        groups: list[tuple[str, list[str]]] = []
        for node, var in names:
            if groups and groups[-1][0] == node:
                groups[-1][1].append(var)
            else:
                groups.append((node, [var]))
        for node, vars_ in groups:
            inst = self.nodes[node].inst
            reals = [v for v in vars_ if self.nodes[node].variable(v).type == "Real"]
            if len(reals) != len(vars_):
                readers.append(_mixed_reader(inst, self.nodes[node], vars_))
            else:
                readers.append(inst.real_reader(vars_))
        return readers

    def _wire(self, result: Result) -> None:
        self._links = []
        for (sn, sv), (dn, dv) in self.connections:
            self._links.append((self.nodes[sn].inst.real_reader([sv]),
                                self.nodes[dn].inst.real_writer([dv]), self.nodes[dn]))
        for slot in self.slots:
            slot.k = 0
            slot.pending = None
            by_node: dict[str, list[tuple[str, str]]] = {}
            for key, (n, v) in slot.measurements.items():
                by_node.setdefault(n, []).append((key, v))
            slot.readers = [([k for k, _ in items],
                             self.nodes[n].inst.real_reader([v for _, v in items]))
                            for n, items in by_node.items()]
            slot.writers = {key: (self.nodes[n].inst.real_writer([v]), self.nodes[n])
                            for key, (n, v) in slot.commands.items()}
            slot.last = {}
            slot.log = result.controllers[slot.name] = ControllerLog(
                slot.name, slot.period, measurements={k: [] for k in slot.measurements},
                commands={k: [] for k in slot.commands})

    def _propagate(self) -> None:
        for read, write, node in self._links:
            value = read()
            write(value)
            node.inputs_changed = True

    def _sample(self, slot: _Slot, t: float, result: Result) -> None:
        # the inner loop of every controlled run: kept lean (one FMI call per FMU read)
        measured = {}
        for keys, read in slot.readers:
            values = read()
            for k, key in enumerate(keys):
                measured[key] = float(values[k])
        c0 = _time.perf_counter()
        commands = self._call(slot, "step", t, slot.controller.step, t, measured)
        elapsed = _time.perf_counter() - c0
        if type(commands) is not dict and not isinstance(commands, Mapping):
            raise ControllerError(f"controller {slot.name!r} returned {type(commands).__name__}"
                                  f" at t = {t:.9g}; it must return a mapping of commands")
        writers = slot.writers
        for key, value in commands.items():
            if key not in writers:
                unknown = sorted(map(repr, set(commands) - set(writers)))
                raise ControllerError(f"controller {slot.name!r} returned unknown commands "
                                      f"[{', '.join(unknown)}]; it commands {sorted(writers)}")
            if type(value) is not float:
                commands = dict(commands)
                commands[key] = number(f"controller {slot.name!r} command {key} at t = {t:.9g}",
                                       value, error=ControllerError)
            elif not -math.inf < value < math.inf:
                raise ControllerError(f"controller {slot.name!r} commanded {key} = {value!r} "
                                      f"at t = {t:.9g}: not a finite number")
        log = slot.log
        log.times.append(t)
        log.step_seconds.append(elapsed)
        for key, value in measured.items():
            log.measurements[key].append(value)
        for key, column in log.commands.items():
            column.append(float(commands[key]) if key in commands else math.nan)
        slot.k += 1
        if slot.delay:
            commands, slot.pending = slot.pending or {}, dict(commands)
        last = slot.last
        for key, value in commands.items():
            if last.get(key) != value:     # an unchanged input needs no solver restart
                write, node = writers[key]
                write((float(value),))
                last[key] = value
                node.inputs_changed = True

    def _metadata(self, t0, t1, dt, rtol, wall):
        meta = {"start_time": t0, "stop_time": t1, "output_interval": dt, "rtol": rtol,
                "wall_seconds": wall, "fmus": {}, "controllers": {}}
        for node in self.nodes.values():
            info = {"model": node.fmu.model_description.modelName, "kind": node.kind,
                    "guid": node.fmu.model_description.guid, "parameters": node.parameters,
                    **node.stats}
            if node.integrator is not None:
                info["solver"] = f"CVode-{node.solver['method']}"
                info["fmu_jacobian"] = node.integrator.uses_fmu_jacobian
                info.update({f"cvode_{k}": v for k, v in node.integrator.statistics().items()})
            meta["fmus"][node.name] = info
        for slot in self.slots:
            meta["controllers"][slot.name] = {"period": slot.period, "delay": slot.delay,
                                              "samples": slot.k, "type": repr(slot.controller)}
        return meta

    def close(self) -> None:
        """Free every FMU instance."""
        for node in self.nodes.values():
            node.integrator = None
            if node.inst is not None:
                node.inst.free()
                node.inst = None

    def __enter__(self) -> "Master":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _default_name(controller: Any, taken: set[str]) -> str:
    """A function's ``__name__``, else an object's class name, made unique."""
    if hasattr(controller, "step"):
        base = type(controller).__name__
    else:
        base = getattr(controller, "__name__", "")
        base = base if base.isidentifier() else "controller"      # "<lambda>"
    name, k = base, 1
    while name in taken:
        k += 1
        name = f"{base}_{k}"
    return name


class _Terminate(Exception):
    def __init__(self, node: str, t: float):
        super().__init__(node, t)
        self.node, self.time = node, t


def _mixed_reader(inst: FMUInstance, node: _Node, names: Sequence[str]):
    kinds = [node.variable(n).type for n in names]

    def read():
        out = np.empty(len(names))
        for k, (n, kind) in enumerate(zip(names, kinds)):
            vr = inst.vr(n)
            out[k] = inst.getReal(vr)[0] if kind == "Real" else float(inst.getInteger(vr)[0])
        return out

    return read


class _Schedule:
    """The communication points, made lazily (memory O(1) however many there are).

    Iterating gives ``(t, due, record)``: the time, the indices of the controllers sampled
    there and whether outputs are recorded. The points are the union of the output grid
    ``t0 + k dt``, every controller's samples ``t0 + k T``, the exchange steps of connected
    FMUs and ``t1``; ticks closer than rounding (1e-12 relative) are one point, and
    ``t1`` is always a recorded point.
    """

    def __init__(self, t0: float, t1: float, output_interval: float,
                 periods: Mapping[str, float], exchange: float | None):
        self.t0, self.t1 = t0, t1
        named = {"output_interval": output_interval, **periods}
        if exchange:
            named["communication_step"] = exchange
        self.steps = list(named.values())
        self.counts = []
        resolution = math.ulp(max(abs(t0), abs(t1)))
        for what, step in named.items():
            if not step > 4 * resolution:          # t + step would not advance time
                raise ConfigurationError(f"{what} = {step:g} is below the resolution of time "
                                         f"between start_time = {t0:.6g} and stop_time = "
                                         f"{t1:.6g} (spacing {resolution:g}); shift the times "
                                         "nearer 0 or take longer steps")
            n = (t1 - t0) / step + 1e-9            # may be inf for a subnormal step
            if not n <= _MAX_POINTS:   # refuse at once rather than run out of memory or time
                raise ConfigurationError(f"{what} = {step:g} from start_time = {t0:g} to "
                                         f"stop_time = {t1:g} gives {n:.3g} communication "
                                         f"points (at most {_MAX_POINTS})")
            self.counts.append(math.floor(n))
        self.n_slots = len(periods)

    def __iter__(self) -> Iterator[tuple[float, list[int], bool]]:
        # the inner loop of every run: plain locals, no temporaries beyond the result
        t0, t1, steps, counts = self.t0, self.t1, self.steps, self.counts
        sources = range(len(steps))
        n_slots = self.n_slots
        k = [0] * len(steps)
        ticks = [t0] * len(steps)
        inf = math.inf
        while True:
            t = min(ticks)
            if t > t1:
                t = t1
            edge = t + 1e-12 * (t if t > 1.0 else -t if t < -1.0 else 1.0)
            final = edge >= t1
            if final:              # every tick left is at t1 (rounding)
                t, edge = t1, math.nextafter(inf, 0.0)
            due = []
            record = final
            for i in sources:
                if ticks[i] <= edge:
                    k[i] += 1
                    ticks[i] = t0 + steps[i] * k[i] if k[i] <= counts[i] else inf
                    if i == 0:
                        record = True
                    elif i <= n_slots:
                        due.append(i - 1)
            yield t, due, record
            if final:
                return


class _Hung(Exception):
    """A watched controller call did not return in time."""


class _Direct:
    """Call a controller in this thread (no time limit)."""

    timeout = None

    def __call__(self, function, *args):
        return function(*args)

    def close(self) -> None:
        pass


_direct = _Direct()


def _check_signals() -> None:
    """Run the handler of a signal that arrived while the helper thread ran the controller
    (a Ctrl-C the kernel gave to that thread): ``pthread_kill`` with signal 0 sends nothing
    and then checks for pending signals in this thread, where Python handles them, so that
    the KeyboardInterrupt comes now and not at some later point of the run."""
    if _PTHREAD_KILL is not None and threading.current_thread() is threading.main_thread():
        _PTHREAD_KILL(threading.get_ident(), 0)


_PTHREAD_KILL = getattr(signal, "pthread_kill", None)


class _Watchdog:
    """Call a controller in a helper thread, waiting at most ``timeout`` seconds; a call
    that does not return in time raises :class:`_Hung` and the thread is abandoned (a
    daemon: it cannot keep the interpreter alive)."""

    def __init__(self, name: str, timeout: float):
        self.timeout = timeout
        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        self._replies: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._serve, name=f"controller {name}",
                                        daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        while True:
            request = self._requests.get()
            if request is None:
                return
            function, args = request
            try:
                self._replies.put((True, function(*args)))
            except BaseException as exc:       # handed to the caller's thread
                self._replies.put((False, exc))

    def __call__(self, function, *args):
        self._requests.put((function, args))
        try:
            ok, value = self._replies.get(timeout=self.timeout)
        except queue.Empty:
            raise _Hung() from None
        _check_signals()
        if ok:
            return value
        raise value

    def close(self) -> None:
        self._requests.put(None)


def _progress_unit(progress) -> tuple[float | None, str]:
    """(scale, unit) of the progress bar; scale None: no bar."""
    if progress is True:
        return 1.0, "time units"
    if progress is False or progress is None:
        return None, ""
    if isinstance(progress, tuple) and len(progress) == 2 and isinstance(progress[1], str):
        return number("progress scale", progress[0], positive=True,
                      error=ConfigurationError), progress[1]
    raise ConfigurationError(f"progress = {describe_value(progress)}: use True, False or "
                             "(scale, unit)")


def _available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux: MemAvailable), or None."""
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None
