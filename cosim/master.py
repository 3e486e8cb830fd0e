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

import math
import time as _time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .controller import Controller, as_controller
from spintether_fmu.fmi import ExtractedFMU, FMIError, FMUArchiveError, FMUInstance, open_fmu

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
    """A run failed midway. ``result`` holds everything recorded up to the failure."""

    def __init__(self, message: str, result: Result):
        super().__init__(message)
        self.result = result


def _load(fmu: str | Path | ExtractedFMU) -> ExtractedFMU:
    # the one loader (spintether_fmu.fmi.open_fmu), its errors as configuration errors
    try:
        return open_fmu(fmu)
    except (FileNotFoundError, FMUArchiveError) as exc:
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
            raise ConfigurationError(f"FMU {self.name!r} has no variable {var!r}; it has "
                                     f"{', '.join(names)}") from None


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


class Master:
    """Co-simulate FMUs and controllers.

    Examples
    --------
    >>> m = Master()                                            # doctest: +SKIP
    >>> m.add_fmu("tether", "TwoBarTether", parameters={"inclination": 0.5})
    >>> m.add_controller(ctrl, measurements={"phi": "tether.phi1"},
    ...                  commands={"eps": "tether.eps1"}, period=0.05)
    >>> result = m.run(stop_time=62.8, output_interval=0.1)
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
            Parameter and start values by variable name, set before initialization.
        solver : {"bdf", "adams"}
            CVode's method for Model Exchange.
        jacobian : bool
            Give CVode the FMU's directional derivatives as Jacobian (ME).
        max_step : float
            CVode's largest step (ME).
        """
        if not name or "." in name:
            raise ConfigurationError(f"FMU name {name!r} must be non-empty and contain no '.'")
        if name in self.nodes:
            raise ConfigurationError(f"an FMU named {name!r} was already added")
        if kind not in ("ModelExchange", "CoSimulation"):
            raise ConfigurationError(f"kind = {kind!r}: use 'ModelExchange' or 'CoSimulation'")
        if solver not in ("bdf", "adams"):
            raise ConfigurationError(f"solver = {solver!r}: use 'bdf' or 'adams'")
        node = _Node(name, _load(fmu), kind, dict(parameters or {}),
                     {"method": solver, "jacobian": jacobian, "max_step": max_step})
        md = node.fmu.model_description
        if (md.modelExchange if kind == "ModelExchange" else md.coSimulation) is None:
            raise ConfigurationError(f"FMU {name!r} ({md.modelName}) does not support {kind}")
        for var, value in node.parameters.items():
            sv = node.variable(var)
            if sv.causality not in ("parameter", "input") and sv.initial not in ("exact", "approx"):
                raise ConfigurationError(f"{name}.{var} is a {sv.causality} variable and "
                                         "cannot be set before the run")
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                raise ConfigurationError(f"{name}.{var} = {value!r} is not a number")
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
        point."""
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
        """
        ctrl = as_controller(controller, period)
        name = name or f"{type(ctrl).__name__}{len(self.slots)}"
        if any(s.name == name for s in self.slots):
            raise ConfigurationError(f"a controller named {name!r} was already added")

        def wiring(spec, what):
            if isinstance(spec, Mapping):
                items = list(spec.items())
            else:
                items = [(ref.split(".", 1)[-1], ref) for ref in spec]
            out = {}
            for key, ref in items:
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
            status = node.do_step(node.component, t, t_next - t, 1)
            if status > 1:
                raise FMIError("fmi2DoStep", status, node.inst.messages[-3:])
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
            progress: bool = False, on_failure: str = "raise") -> Result:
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
        progress : bool
            Show a tqdm progress bar.
        on_failure : {"raise", "return"}
            On a failure midway, raise :class:`SimulationError` (its ``result`` keeps the
            partial result) or return the partial result with ``status == "failed"``.

        Returns
        -------
        Result
        """
        if not self.nodes:
            raise ConfigurationError("add at least one FMU before running")
        for what, value in (("stop_time", stop_time), ("start_time", start_time)):
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigurationError(f"{what} = {value!r} must be a finite number")
        if not stop_time > start_time:
            raise ConfigurationError(f"stop_time = {stop_time} must be > start_time = {start_time}")
        if output_interval is None:
            output_interval = (stop_time - start_time) / 500
        if not (math.isfinite(output_interval) and output_interval > 0):
            raise ConfigurationError(f"output_interval = {output_interval!r} must be > 0")
        if on_failure not in ("raise", "return"):
            raise ConfigurationError(f"on_failure = {on_failure!r}: use 'raise' or 'return'")
        if not (0 < rtol < 1):
            raise ConfigurationError(f"rtol = {rtol!r} must be in (0, 1)")
        names = self._output_names(outputs)
        result = Result([f"{n}.{v}" for n, v in names],
                        {f"{n}.{v}": self.nodes[n].variable(v).unit or "" for n, v in names},
                        {f"{n}.{v}": self.nodes[n].variable(v).description or ""
                         for n, v in names})
        wall0 = _time.perf_counter()
        t = start_time
        source = "master"
        try:
            for node in self.nodes.values():
                source = node.name
                self._initialize(node, start_time, stop_time, rtol)
            readers = self._readers(names)
            self._wire(result)
            for slot in self.slots:
                source = slot.name
                slot.controller.reset(start_time)
            grid = self._grid(start_time, stop_time, output_interval, communication_step)
            due, record = self._schedule(grid, start_time, stop_time, output_interval)
            nodes = list(self.nodes.values())
            links = self._links
            bar = None
            if progress:
                from tqdm import tqdm
                bar = tqdm(total=stop_time - start_time, unit="time", leave=False)
            last = len(grid) - 1
            for k, tc in enumerate(grid):
                t = tc
                if links:
                    source = "connections"
                    self._propagate()
                for slot in due[k]:
                    source = slot.name
                    self._sample(slot, tc, result)
                if record[k]:
                    result.record(tc, np.concatenate([r() for r in readers]) if readers
                                  else np.zeros(0))
                if k < last:
                    t_next = grid[k + 1]
                    for node in nodes:
                        source = node.name
                        self._advance(node, tc, t_next, result)
                    if bar is not None and (k % 512 == 0 or k + 1 == last):
                        bar.update(t_next - bar.n - start_time)
            if bar is not None:
                bar.close()
            result.status = "completed"
        except _Terminate as term:
            result.status = "completed"
            result.events.append(Event(term.time, term.node, "terminate",
                                       "the FMU requested the end of the simulation"))
        except (FMIError, IntegratorError, ControllerError) as exc:
            self._fail(result, t, source, exc)
        except ConfigurationError:
            raise
        finally:
            result.metadata.update(self._metadata(start_time, stop_time, output_interval, rtol,
                                                  _time.perf_counter() - wall0))
        if result.status == "failed" and on_failure == "raise":
            raise SimulationError(f"run failed at t = {result.failure['time']:.9g} in "
                                  f"{result.failure['source']}: {result.failure['reason']}",
                                  result)
        return result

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
        try:
            commands = slot.controller.step(t, measured)
        except Exception as exc:
            raise ControllerError(f"controller {slot.name!r} raised at t = {t:.9g}: "
                                  f"{type(exc).__name__}: {exc}") from exc
        elapsed = _time.perf_counter() - c0
        if type(commands) is not dict and not isinstance(commands, Mapping):
            raise ControllerError(f"controller {slot.name!r} returned {type(commands).__name__}"
                                  f" at t = {t:.9g}; it must return a mapping of commands")
        writers = slot.writers
        for key, value in commands.items():
            if key not in writers:
                raise ControllerError(f"controller {slot.name!r} returned unknown commands "
                                      f"{sorted(set(commands) - set(writers))}; it commands "
                                      f"{sorted(writers)}")
            if (type(value) is not float and not isinstance(value, (int, np.floating))) \
                    or isinstance(value, bool) or not -math.inf < value < math.inf:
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

    def _grid(self, t0, t1, dt_out, comm_step) -> list[float]:
        """Communication points: outputs, controller samples, connection steps, t1."""
        def ticks(step):
            n = math.floor((t1 - t0) / step + 1e-9)
            if n > _MAX_POINTS:    # refuse at once rather than exhaust memory
                raise ConfigurationError(f"a step of {step:g} from t = {t0:g} to {t1:g} gives "
                                         f"{n:.3g} communication points (at most {_MAX_POINTS})")
            return t0 + step * np.arange(int(n) + 1)

        parts = [ticks(dt_out)] + [ticks(slot.period) for slot in self.slots]
        if self.connections:
            parts.append(ticks(comm_step or dt_out))
        points = np.unique(np.clip(np.concatenate(parts + [np.array([t1])]), t0, t1))
        # merge points closer than rounding (k T and j dt that should coincide)
        keep = np.concatenate([[True], np.diff(points) > 1e-12 * np.maximum(1.0, np.abs(points[1:]))])
        points = points[keep]
        points[-1] = t1
        return points.tolist()

    def _schedule(self, grid, t0, t1, dt_out):
        """Which controllers are due, and whether to record, at each grid point."""
        g = np.asarray(grid)
        tol = 1e-12 * np.maximum(1.0, np.abs(g))

        def hits(step):
            n = int(math.floor((t1 - t0) / step + 1e-9))
            targets = t0 + step * np.arange(n + 1)
            idx = np.searchsorted(g + tol, targets)      # first point >= target - tol
            return np.unique(np.minimum(idx, len(g) - 1))

        due: list[list[_Slot]] = [[] for _ in grid]
        for slot in self.slots:
            for i in hits(slot.period):
                due[i].append(slot)
        record = np.zeros(len(grid), dtype=bool)
        record[hits(dt_out)] = True
        record[-1] = True                # the end state, also off the output grid
        return due, record.tolist()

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
