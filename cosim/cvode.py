"""CVode (FMPy's bundled SUNDIALS 7) driving one Model Exchange FMU.

The right-hand side, root functions and Jacobian call the FMU directly through ctypes on
CVode's own vectors (no copies). The Jacobian comes from the FMU's directional derivatives
when the FMU provides them, else CVode's internal difference quotients are used.
"""

from __future__ import annotations

import ctypes
from ctypes import POINTER, byref, c_double, c_int, c_long, c_void_p

import numpy as np
from fmpy.sundials import (CV_NORMAL, CV_ROOT_RETURN, CV_SUCCESS, CVode, CVodeCreate,
                           CVodeGetRootInfo, CVodeInit, CVodeReInit, CVodeRootInit,
                           CVodeSetLinearSolver, CVodeSetMaxNumSteps, CVodeSetMaxStep,
                           CVodeSetNoInactiveRootWarn, CVodeSVtolerances, CVRhsFn, CVRootFn,
                           N_VNew_Serial, NV_DATA_S, SUN_COMM_NULL, SUNContext,
                           SUNContext_Create, SUNDenseMatrix, SUNLinSol_Dense, realtype)
from fmpy.sundials.cvode import CV_ADAMS, CV_BDF, CVodeFree
from fmpy.sundials.sundials_nvector import N_Vector
from fmpy.sundials.libraries import sundials_cvode, sundials_sunmatrixdense

from spintether_fmu.checks import choice
from spintether_fmu.fmi import FMIError, FMUInstance

__all__ = ["CVodeIntegrator", "IntegratorError"]

_CVLsJacFn = ctypes.CFUNCTYPE(c_int, realtype, N_Vector, N_Vector, c_void_p, c_void_p,
                              N_Vector, N_Vector, N_Vector)


def _bind(lib, name, restype, *argtypes):
    f = getattr(lib, name)
    f.restype, f.argtypes = restype, list(argtypes)
    return f


_SetJacFn = _bind(sundials_cvode, "CVodeSetJacFn", c_int, c_void_p, _CVLsJacFn)
_SetStopTime = _bind(sundials_cvode, "CVodeSetStopTime", c_int, c_void_p, realtype)
_ClearStopTime = _bind(sundials_cvode, "CVodeClearStopTime", c_int, c_void_p)
_GetNumSteps = _bind(sundials_cvode, "CVodeGetNumSteps", c_int, c_void_p, POINTER(c_long))
_GetNumRhsEvals = _bind(sundials_cvode, "CVodeGetNumRhsEvals", c_int, c_void_p, POINTER(c_long))
_DenseColumn = _bind(sundials_sunmatrixdense, "SUNDenseMatrix_Column", POINTER(c_double),
                     c_void_p, c_long)


class IntegratorError(RuntimeError):
    """CVode could not continue (the FMU's reason, if it gave one, is in the message)."""


class CVodeIntegrator:
    """Integrate one Model Exchange FMU instance in continuous-time mode.

    Parameters
    ----------
    inst : FMUInstance
        An initialized ME instance in continuous-time mode.
    t0 : float
        Start time.
    rtol : float
        Relative tolerance; the absolute tolerance of state i is ``rtol * nominal_i``.
    method : {"bdf", "adams"}
    max_step : float
        Largest step (``inf``: no limit).
    jacobian : bool
        Use the FMU's directional derivatives as CVode's Jacobian (if provided).
    max_num_steps : int
        CVode's limit of internal steps per call.
    """

    def __init__(self, inst: FMUInstance, t0: float, rtol: float = 1e-8,
                 method: str = "bdf", max_step: float = np.inf, jacobian: bool = True,
                 max_num_steps: int = 100_000):
        choice("method", method, ("bdf", "adams"))
        self.inst = inst
        self.nx = max(inst.n_states, 1)        # CVode needs a state: a dummy one if none
        self.real_nx = inst.n_states
        self.nz = inst.n_event_indicators
        self.rtol = rtol
        self.t = t0
        self.error: FMIError | None = None
        self._mark = 0                  # messages logged before the current callback
        comp = inst.component
        self._comp = comp
        self._set_time = inst.raw("fmi2SetTime", c_double)
        self._set_x = inst.raw("fmi2SetContinuousStates", c_void_p, ctypes.c_size_t)
        self._get_x = inst.raw("fmi2GetContinuousStates", c_void_p, ctypes.c_size_t)
        self._get_dx = inst.raw("fmi2GetDerivatives", c_void_p, ctypes.c_size_t)
        self._get_z = inst.raw("fmi2GetEventIndicators", c_void_p, ctypes.c_size_t)
        self._dd = inst.raw("fmi2GetDirectionalDerivative", c_void_p, ctypes.c_size_t,
                            c_void_p, ctypes.c_size_t, c_void_p, c_void_p)

        self.ctx = SUNContext()
        self._check(SUNContext_Create(SUN_COMM_NULL, byref(self.ctx)), "SUNContext_Create")
        self.x = N_VNew_Serial(self.nx, self.ctx)
        self.abstol = N_VNew_Serial(self.nx, self.ctx)
        self.px = NV_DATA_S(self.x)
        self.x_view = np.ctypeslib.as_array(self.px, (self.nx,))
        abstol = np.ctypeslib.as_array(NV_DATA_S(self.abstol), (self.nx,))
        if self.real_nx:
            nominal = (c_double * self.real_nx)()
            inst.getNominalsOfContinuousStates(nominal, self.real_nx)
            abstol[:] = rtol * np.abs(np.ctypeslib.as_array(nominal))
            self._read_states()
        else:
            abstol[:] = 1.0
            self.x_view[:] = 0.0
        self.mem = CVodeCreate(CV_BDF if method == "bdf" else CV_ADAMS, self.ctx)
        self._f = CVRhsFn(self._rhs)
        self._g = CVRootFn(self._roots)
        self._check(CVodeInit(self.mem, self._f, t0, self.x), "CVodeInit")
        self._check(CVodeSVtolerances(self.mem, rtol, self.abstol), "CVodeSVtolerances")
        if self.nz:
            self._check(CVodeRootInit(self.mem, self.nz, self._g), "CVodeRootInit")
            self._check(CVodeSetNoInactiveRootWarn(self.mem), "CVodeSetNoInactiveRootWarn")
        self.A = SUNDenseMatrix(self.nx, self.nx, self.ctx)
        self.LS = SUNLinSol_Dense(self.x, self.A, self.ctx)
        self._check(CVodeSetLinearSolver(self.mem, self.LS, self.A), "CVodeSetLinearSolver")
        md = inst.fmu.model_description
        provides = bool(md.modelExchange.providesDirectionalDerivative)
        self.uses_fmu_jacobian = jacobian and provides and self.real_nx > 0
        if self.uses_fmu_jacobian:
            self._state_vrs = (ctypes.c_uint * self.real_nx)(*[
                sv.valueReference for sv in _states(md)])
            self._der_vrs = (ctypes.c_uint * self.real_nx)(*[
                sv.valueReference for sv in _derivatives(md)])
            self._seed = (c_double * 1)(1.0)
            self._jac = _CVLsJacFn(self._jacobian)
            self._check(_SetJacFn(self.mem, self._jac), "CVodeSetJacFn")
        if np.isfinite(max_step):
            self._check(CVodeSetMaxStep(self.mem, max_step), "CVodeSetMaxStep")
        self._check(CVodeSetMaxNumSteps(self.mem, max_num_steps), "CVodeSetMaxNumSteps")
        self._roots_found = np.zeros(max(self.nz, 1), dtype=np.int32)
        self._totals = {"steps": 0, "rhs_evaluations": 0}
        self.restarts = 0

    # -- callbacks (errors are kept and reported after CVode returns) ---------------------

    def _fail(self, function: str) -> int:
        # only what the FMU said in this callback (not earlier calls or runs)
        if self.error is None:
            self.error = FMIError(function, 3, self.inst.messages[self._mark:])
        return -1

    def _rhs(self, t, y, ydot, user_data) -> int:
        self._mark = len(self.inst.messages)
        try:
            return self._rhs_body(t, y, ydot)
        except Exception as exc:      # never let an exception cross the C boundary
            self.error = self.error or exc
            return -1

    def _rhs_body(self, t, y, ydot) -> int:
        if self._set_time(self._comp, t) > 1:
            return self._fail("fmi2SetTime")
        if self.real_nx:
            if self._set_x(self._comp, NV_DATA_S(y), self.real_nx) > 1:
                return self._fail("fmi2SetContinuousStates")
            status = self._get_dx(self._comp, NV_DATA_S(ydot), self.real_nx)
            if status == 2:
                return 1          # fmi2Discard: recoverable, CVode retries with a smaller step
            if status > 2:
                return self._fail("fmi2GetDerivatives")
        else:
            NV_DATA_S(ydot)[0] = 0.0
        return 0

    def _roots(self, t, y, gout, user_data) -> int:
        self._mark = len(self.inst.messages)
        try:
            return self._roots_body(t, y, gout)
        except Exception as exc:
            self.error = self.error or exc
            return -1

    def _roots_body(self, t, y, gout) -> int:
        if self._set_time(self._comp, t) > 1:
            return self._fail("fmi2SetTime")
        if self.real_nx and self._set_x(self._comp, NV_DATA_S(y), self.real_nx) > 1:
            return self._fail("fmi2SetContinuousStates")
        if self._get_z(self._comp, gout, self.nz) > 1:
            return self._fail("fmi2GetEventIndicators")
        return 0

    def _jacobian(self, t, y, fy, jac, user_data, tmp1, tmp2, tmp3) -> int:
        self._mark = len(self.inst.messages)
        try:
            return self._jacobian_body(t, y, jac)
        except Exception as exc:
            self.error = self.error or exc
            return -1

    def _jacobian_body(self, t, y, jac) -> int:
        if self._set_time(self._comp, t) > 1 or \
                self._set_x(self._comp, NV_DATA_S(y), self.real_nx) > 1:
            return self._fail("fmi2SetContinuousStates")
        for j in range(self.real_nx):
            column = _DenseColumn(jac, j)
            known = ctypes.byref(self._state_vrs, j * ctypes.sizeof(ctypes.c_uint))
            if self._dd(self._comp, self._der_vrs, self.real_nx, known, 1, self._seed,
                        column) > 1:
                return self._fail("fmi2GetDirectionalDerivative")
        return 0

    # -- driving --------------------------------------------------------------------------

    def _check(self, flag: int, what: str) -> None:
        if flag != CV_SUCCESS:
            raise IntegratorError(f"{what} failed with flag {flag}")

    def _read_states(self) -> None:
        mark = len(self.inst.messages)
        if self.real_nx and self._get_x(self._comp, self.px, self.real_nx) > 1:
            raise FMIError("fmi2GetContinuousStates", 3, self.inst.messages[mark:])

    def advance(self, t_stop: float) -> tuple[float, bool]:
        """Integrate to ``t_stop`` (not beyond) or to the first state event before it.

        Parameters
        ----------
        t_stop : float
            The time to reach (FMU time units); at or before the current time nothing
            is integrated and ``(t, False)`` is returned.

        Returns
        -------
        t : float
            The time reached; the FMU's time and states are set to it.
        root : bool
            True if an event indicator crossed zero at ``t``.

        Raises
        ------
        spintether_fmu.cosim.cvode.IntegratorError
            CVode failed (step size too small, too many steps, or the FMU refused a
            trial state); the message holds the FMU's last warning or error, if any.
        spintether_fmu.fmi.FMIError
            An FMI call of the right-hand side, root functions or Jacobian failed, or
            setting the states of the point reached failed.
        Exception
            Any other exception raised inside a callback is re-raised here.
        """
        if t_stop <= self.t:
            return self.t, False
        self._check(_SetStopTime(self.mem, t_stop), "CVodeSetStopTime")
        tret = realtype(self.t)
        mark = len(self.inst.messages)
        flag = CVode(self.mem, t_stop, self.x, byref(tret), CV_NORMAL)
        if flag < 0:
            err, self.error = self.error, None
            if err is not None:
                raise err
            said = [m.text for m in self.inst.messages[mark:] if m.status >= 2]
            reason = f"; the FMU said: {said[-1]}" if said else \
                " (step size too small or too many steps)"
            self.t = tret.value
            raise IntegratorError(f"CVode failed (flag {flag}) at t = {tret.value:.17g}{reason}")
        self.t = tret.value
        # leave the FMU at the returned point (CVode may have evaluated elsewhere last)
        self._set_time(self._comp, self.t)
        mark = len(self.inst.messages)
        if self.real_nx and self._set_x(self._comp, self.px, self.real_nx) > 1:
            raise FMIError("fmi2SetContinuousStates", 3, self.inst.messages[mark:])
        return self.t, flag == CV_ROOT_RETURN

    def roots_found(self) -> np.ndarray:
        """Which indicators crossed at the last root return (+1 rising, -1 falling).

        Returns
        -------
        numpy.ndarray of int32
            One entry per event indicator: +1 rising, -1 falling, 0 no crossing; valid
            after :meth:`advance` returned ``root=True``.
        """
        CVodeGetRootInfo(self.mem, self._roots_found.ctypes.data_as(POINTER(c_int)))
        return self._roots_found[: self.nz].copy()

    def restart(self, t: float) -> None:
        """Re-initialize at ``t`` from the FMU's states (after an event or an input jump).

        The step and evaluation counts so far are kept for :meth:`statistics`.

        Parameters
        ----------
        t : float
            The time to restart from (FMU time units).

        Raises
        ------
        spintether_fmu.fmi.FMIError
            The FMU's continuous states could not be read.
        spintether_fmu.cosim.cvode.IntegratorError
            ``CVodeReInit`` failed.
        """
        for key, value in self._counters().items():
            self._totals[key] += value
        self.restarts += 1
        self._read_states()
        self.t = t
        self._check(CVodeReInit(self.mem, t, self.x), "CVodeReInit")

    def _counters(self) -> dict[str, int]:
        steps, rhs = c_long(), c_long()
        _GetNumSteps(self.mem, byref(steps))
        _GetNumRhsEvals(self.mem, byref(rhs))
        return {"steps": steps.value, "rhs_evaluations": rhs.value}

    def statistics(self) -> dict[str, int]:
        """Steps and right-hand-side evaluations over the whole run, and restarts.

        Returns
        -------
        dict of str to int
            ``steps`` and ``rhs_evaluations`` (CVode's counters summed over every
            restart) and ``restarts`` (calls of :meth:`restart`).
        """
        now = self._counters()
        out = {k: self._totals[k] + now[k] for k in now}
        out["restarts"] = self.restarts
        return out

    def __del__(self):
        mem = getattr(self, "mem", None)
        if mem:
            CVodeFree(byref(c_void_p(mem)))
            self.mem = None


def _states(md):
    """The continuous states in FMI order (the order of ModelStructure/Derivatives)."""
    return [d.variable.derivative for d in md.derivatives]


def _derivatives(md):
    return [d.variable for d in md.derivatives]
