"""An independent Model Exchange importer: SUNDIALS CVode (FMPy's bundled SUNDIALS 7,
through ``fmpy.sundials``) with root finding on the event indicators, as CVode-based tools
integrate an FMU.

Unlike ``fmpy.simulate_fmu``, which reinitializes CVode after every event, this importer
reinitializes only when the FMU asks for it (``valuesOfContinuousStatesChanged`` or
``nominalsOfContinuousStatesChanged`` after the event iteration); after an event that
changed nothing CVode continues with its history, as the FMI standard allows. It talks to
the FMU through FMPy's thin ctypes classes (``FMU2Model``, ``FMU3Model``), and in the
callbacks that CVode makes millions of times (right-hand side, event indicators) through
the FMU's C functions directly; nothing of ``spintether_fmu``: FMI 2.0 and FMI 3.0 alike.
"""

from __future__ import annotations

import time
from ctypes import CFUNCTYPE, POINTER, byref, c_double, c_int, c_long, c_size_t, c_void_p
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.sundials import (CV_BDF, CV_NORMAL, CV_ROOT_RETURN, CV_SUCCESS, CVode, CVodeCreate,
                           CVodeFree, CVodeReInit, CVodeSetLinearSolver,
                           CVodeSetMaxNumSteps, CVodeSetNoInactiveRootWarn, CVodeSVtolerances,
                           N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL, SUNContext,
                           SUNContext_Create, SUNContext_PushErrHandler, SUNDenseMatrix,
                           SUNErrHandlerFn, SUNLinSol_Dense, realtype)
from fmpy.sundials.libraries import sundials_cvode, sundials_nvecserial
from fmpy.sundials.sundials_nvector import N_Vector


def _c_function(library, name: str, argtypes: list, restype=c_int):
    """A fresh ctypes function object (FMPy's configured ones stay as they are)."""
    fn = library._FuncPtr((name, library))
    fn.argtypes, fn.restype = argtypes, restype
    return fn


# CVode's right-hand side and root callbacks with addresses as integers: int f(t, y,
# ydot or gout, user_data)
_RHS = CFUNCTYPE(c_int, c_double, c_void_p, c_void_p, c_void_p)
_cvode_init = _c_function(sundials_cvode, "CVodeInit", [c_void_p, _RHS, c_double, N_Vector])
_cvode_root_init = _c_function(sundials_cvode, "CVodeRootInit", [c_void_p, c_int, _RHS])
_set_max_order = _c_function(sundials_cvode, "CVodeSetMaxOrd", [c_void_p, c_int])
_data = _c_function(sundials_nvecserial, "N_VGetArrayPointer_Serial", [c_void_p], c_void_p)


def _bind(name: str):
    f = getattr(sundials_cvode, name)
    f.argtypes, f.restype = [c_void_p, POINTER(c_long)], c_int
    return f


_COUNTERS = {"steps": _bind("CVodeGetNumSteps"), "rhs": _bind("CVodeGetNumRhsEvals"),
             "error_test_failures": _bind("CVodeGetNumErrTestFails"),
             "jacobians": _bind("CVodeGetNumJacEvals")}


class ImporterError(RuntimeError):
    """CVode or the FMU stopped the run; the message says which and why."""


@dataclass
class MERun:
    """A Model Exchange run: outputs at the output times, and what it took."""

    time: np.ndarray
    values: dict[str, np.ndarray]
    events: int = 0          # root returns (state events)
    restarts: int = 0        # CVode reinitializations the FMU asked for
    cpu_seconds: float = 0.0
    counters: dict[str, int] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


class _FMU:
    """The FMI 2.0 / 3.0 calls the importer needs, on FMPy's ctypes classes."""

    def __init__(self, path: Path, md, unzipdir: str):
        self.md = md
        self.fmi3 = md.fmiVersion.startswith("3")
        ident = md.modelExchange.modelIdentifier
        if self.fmi3:
            from fmpy.fmi3 import FMU3Model

            self.fmu = FMU3Model(guid=md.guid, unzipDirectory=unzipdir,
                                 modelIdentifier=ident, instanceName="cvode_me")
            self.fmu.instantiate()
        else:
            from fmpy.fmi2 import FMU2Model

            self.fmu = FMU2Model(guid=md.guid, unzipDirectory=unzipdir,
                                 modelIdentifier=ident, instanceName="cvode_me")
            self.fmu.instantiate()
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.kind = {v.name: v.type for v in md.modelVariables}

    def raw_continuous(self):
        """The C functions of the continuous-time callbacks (set time, set states, get
        derivatives, get event indicators), each ``f(instance, value or array, n) ->
        status``, on fresh ctypes function objects (FMPy's own stay as they are)."""
        names = (("fmi3SetTime", "fmi3SetContinuousStates",
                  "fmi3GetContinuousStateDerivatives", "fmi3GetEventIndicators")
                 if self.fmi3 else
                 ("fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetDerivatives",
                  "fmi2GetEventIndicators"))
        arrays = [c_void_p, c_void_p, c_size_t]
        return [_c_function(self.fmu.dll, name, [c_void_p, c_double] if k == 0 else arrays)
                for k, name in enumerate(names)]

    def initialize(self, start_time: float, rtol: float, start_values: dict[str, float]):
        f = self.fmu
        if self.fmi3:
            f.enterInitializationMode(tolerance=rtol, startTime=start_time)
        else:
            f.setupExperiment(tolerance=rtol, startTime=start_time)
            f.enterInitializationMode()
        for name, value in start_values.items():
            self.set_real(name, value)
        f.exitInitializationMode()

    def set_real(self, name: str, value: float):
        if self.fmi3:
            self.fmu.setFloat64([self.vr[name]], [float(value)])
        else:
            self.fmu.setReal([self.vr[name]], [float(value)])

    def get(self, names: list[str]) -> list[float]:
        out = []
        for name in names:
            integer = self.kind[name] in ("Integer", "Int32")
            if self.fmi3:
                getter = self.fmu.getInt32 if integer else self.fmu.getFloat64
            else:
                getter = self.fmu.getInteger if integer else self.fmu.getReal
            out.append(float(getter([self.vr[name]])[0]))
        return out

    def event_iteration(self) -> tuple[bool, float | None]:
        """Update the discrete states until converged: (states or nominals changed, next
        event time or None)."""
        while True:
            if self.fmi3:
                (needed, terminate, nominals, values, defined,
                 next_time) = self.fmu.updateDiscreteStates()
            else:
                (needed, terminate, nominals, values, defined,
                 next_time) = self.fmu.newDiscreteStates()
            if terminate:
                raise ImporterError("the FMU asked to terminate the simulation")
            if not needed:
                return bool(nominals or values), (next_time if defined else None)


def simulate_me(fmu: str | Path, stop_time: float, output_interval: float,
                outputs: list[str], start_values: dict[str, float] | None = None,
                rtol: float = 1e-8, start_time: float = 0.0,
                max_steps: int = 10_000_000, max_order: int | None = None) -> MERun:
    """Integrate ``fmu`` (FMI 2.0 or 3.0) as Model Exchange with CVode (BDF, dense Newton,
    ``atol = rtol * nominal``), locating the zero crossings of its event indicators.

    Parameters
    ----------
    fmu : path
    stop_time, output_interval : float
        In the FMU's time unit; outputs are recorded at start + k * output_interval.
    outputs : list of str
        Variables to record (Real/Float64 or Integer/Int32).
    start_values : dict, optional
        Parameters and start values, set in initialization mode.
    rtol : float
        CVode's relative tolerance (also passed to the FMU as the experiment's tolerance).
    max_steps : int
        CVode's limit of internal steps per output interval.
    max_order : int, optional
        Highest BDF order (CVode's default 5); 2 keeps BDF A-stable, for undamped stiff
        oscillations (TetheredFormation's tethers).

    Returns
    -------
    MERun

    Raises
    ------
    ImporterError
        CVode or the FMU failed (the reason CVode gave).
    """
    path = Path(fmu)
    md = read_model_description(str(path))
    unzipdir = extract(str(path))
    f = _FMU(path, md, unzipdir)
    nx = md.numberOfContinuousStates
    nz = (len(md.eventIndicators) if f.fmi3 else md.numberOfEventIndicators)
    if nx == 0:
        raise ImporterError(f"{md.modelName} has no continuous states")
    cpu0 = time.process_time()
    f.initialize(start_time, rtol, start_values or {})
    changed, next_event = f.event_iteration()
    f.fmu.enterContinuousTimeMode()
    context = SUNContext()
    if SUNContext_Create(SUN_COMM_NULL, byref(context)) != CV_SUCCESS:
        raise ImporterError("SUNContext_Create failed")
    x, atol = N_VNew_Serial(nx, context), N_VNew_Serial(nx, context)
    px, patol = NV_DATA_S(x), NV_DATA_S(atol)
    f.fmu.getContinuousStates(px, nx)
    f.fmu.getNominalsOfContinuousStates(patol, nx)
    np.ctypeslib.as_array(patol, (nx,))[:] *= rtol
    error: list[str] = []

    # The callbacks call the FMU's C functions directly (as a C importer would), with
    # addresses as plain integers: CVode calls them millions of times, and FMPy's checked
    # Python wrappers and pointer objects cost several microseconds each. A status above
    # warning goes back to CVode: discard (a trial state outside the model's domain) as a
    # recoverable failure, so that CVode retries a smaller step; error stops it.
    set_time, set_x, get_dx, get_z = f.raw_continuous()
    comp = f.fmu.component

    def to_cvode(worst: int) -> int:
        if worst <= 1:
            return 0
        if worst == 2:
            return 1
        error.append(f"the FMU returned status {worst} in a callback")
        return -1

    def rhs(t, y, ydot, user_data):
        try:
            return to_cvode(max(set_time(comp, t), set_x(comp, _data(y), nx),
                                get_dx(comp, _data(ydot), nx)))
        except BaseException as exc:          # never let CVode go on with garbage
            error.append(f"right-hand side: {exc!r}")
            return -1

    def roots(t, y, gout, user_data):
        try:
            return to_cvode(max(set_time(comp, t), set_x(comp, _data(y), nx),
                                get_z(comp, gout, nz)))
        except BaseException as exc:
            error.append(f"event indicators: {exc!r}")
            return -1

    def on_error(line, func, file, msg, code, user_data, ctx):
        error.append(f"{func.decode()}: {msg.decode()}")

    callbacks = (_RHS(rhs), _RHS(roots), SUNErrHandlerFn(on_error))
    mem = CVodeCreate(CV_BDF, context)
    SUNContext_PushErrHandler(context, callbacks[2], None)
    matrix = SUNDenseMatrix(nx, nx, context)
    solver = SUNLinSol_Dense(x, matrix, context)
    for status in (_cvode_init(mem, callbacks[0], start_time, x),
                   CVodeSVtolerances(mem, rtol, atol),
                   _cvode_root_init(mem, nz, callbacks[1]),
                   CVodeSetLinearSolver(mem, solver, matrix),
                   CVodeSetMaxNumSteps(mem, max_steps),
                   CVodeSetNoInactiveRootWarn(mem)):
        if status != CV_SUCCESS:
            raise ImporterError(f"setting up CVode failed: {error}")
    if max_order is not None and _set_max_order(mem, max_order) != CV_SUCCESS:
        raise ImporterError(f"CVode refused max_order = {max_order!r}: {error}")
    run = MERun(np.array([start_time]), {n: [v] for n, v in zip(outputs, f.get(outputs))})
    n_out = int(round((stop_time - start_time) / output_interval))
    t = start_time
    try:
        for k in range(1, n_out + 1):
            t_out = start_time + k * output_interval
            while True:
                target = min(t_out, next_event) if next_event is not None else t_out
                t_ret = realtype(t)
                flag = CVode(mem, target, x, byref(t_ret), CV_NORMAL)
                if flag < 0:
                    raise ImporterError(f"CVode failed at t = {t_ret.value!r}: "
                                        f"{'; '.join(error) or flag}")
                t = t_ret.value
                f.fmu.setTime(t)
                f.fmu.setContinuousStates(px, nx)
                time_event = next_event is not None and t >= next_event
                if flag == CV_ROOT_RETURN or time_event:
                    run.events += 1
                    f.fmu.enterEventMode()
                    changed, next_event = f.event_iteration()
                    f.fmu.enterContinuousTimeMode()
                    if changed:          # only then does CVode start afresh
                        f.fmu.getContinuousStates(px, nx)
                        f.fmu.getNominalsOfContinuousStates(patol, nx)
                        np.ctypeslib.as_array(patol, (nx,))[:] *= rtol
                        CVodeReInit(mem, t, x)
                        run.restarts += 1
                if t >= t_out:
                    break
            run.time = np.append(run.time, t)
            for name, value in zip(outputs, f.get(outputs)):
                run.values[name].append(value)
        for name, counter in _COUNTERS.items():
            value = c_long()
            counter(mem, byref(value))
            run.counters[name] = value.value
    finally:
        run.cpu_seconds = time.process_time() - cpu0
        CVodeFree(byref(c_void_p(mem)))
        f.fmu.freeInstance()
    run.values = {n: np.asarray(v) for n, v in run.values.items()}
    return run
