"""Linear stability of FMU models: linearization, equilibria, periodic orbits by shooting,
monodromy matrices, Floquet multipliers and stroboscopic (Poincaré) maps.

Everything goes through FMI calls, so it works on any FMI 2.0 FMU with Model Exchange and
Co-Simulation (ours, or another tool's):

* Jacobians ``∂ẋ/∂x``, ``∂ẋ/∂u`` come from ``fmi2GetDirectionalDerivative`` (exact in our
  FMUs: complex step) on a Model Exchange instance.
* Trajectories come from ``fmi2DoStep`` of a Co-Simulation instance: the FMU's own
  integrator (DOPRI5 in our FMUs) runs the whole interval in C. A shooting run is
  ``fmi2Reset`` → set parameters, inputs and the start point → initialize → one
  ``fmi2DoStep`` → read the end point: a few FMI calls per trajectory, no Python per step.
* Monodromy matrices are finite differences of such runs (method ``"central"`` or
  ``"forward"``), or, as an independent check, the variational equations
  ``Φ' = A(t) Φ`` integrated by SciPy with ``A`` from directional derivatives along the
  orbit (``"variational"``: slow, Python per step, for tests).

Accuracy of finite differences. With adaptive steps the map ``x ↦ φ(x)`` computed by the
integrator is only piecewise smooth (the step sequence depends on ``x``), which puts noise of
the order of the tolerance divided by the difference step into a difference quotient.
``Flow(fixed_step=h)`` instead sets the FMU's ``cs_fixed_step``: every ``fmi2DoStep`` takes
equal internal steps of at most ``h`` that divide it, with no error control (DOPRI5, or GBS
extrapolation of a fixed order, ``cs_extrapolation_order``). The same arithmetic then runs
for every start point, so the computed map is a smooth function of it: central differences
are accurate to ``O(δ²)`` plus rounding, and the discretization error is measured by
refining ``h`` (see ``converged_step``). This is the default of the tether analyses.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from spintether_fmu.checks import (choice, count, describe_value, number, numbers_by_name,
                                   optional_number, vector)
from spintether_fmu.declaration import CS_INTEGRATORS
from spintether_fmu.fmi import ExtractedFMU, FMIError, FMUInstance, open_fmu

__all__ = [
    "FlowError", "ConvergenceError", "state_names", "Flow", "ModelView",
    "Linearization", "linearize", "Equilibrium", "equilibrium", "PeriodicOrbit",
    "periodic_orbit", "monodromy", "floquet_multipliers", "floquet_exponents",
    "StroboscopicMap", "poincare_map", "FixedPoint", "converged_step", "modal_weights",
    "label_modes", "exponential_monodromy",
]


class FlowError(RuntimeError):
    """A trajectory could not be computed (the FMU's reason is in the message)."""


class ConvergenceError(RuntimeError):
    """Newton's method (an equilibrium, a periodic orbit) did not converge.

    Parameters
    ----------
    message : str
        What failed, with the residual reached and the number of Newton steps.
    last : numpy.ndarray, optional
        The last iterate (a state vector), kept as the attribute ``last``.
    residual : float
        Its residual norm (``nan`` when unknown), kept as the attribute ``residual``:
        ``max |f|`` for an equilibrium, the nominal-scaled shooting residual for a
        periodic orbit.
    """

    def __init__(self, message: str, last: np.ndarray | None = None,
                 residual: float = math.nan):
        super().__init__(message)
        self.last, self.residual = last, residual


# ---- FMUs ----------------------------------------------------------------------------

def state_names(fmu: str | Path | ExtractedFMU) -> list[str]:
    """The names of an FMU's continuous states, in the order of its state vector.

    Parameters
    ----------
    fmu : str, pathlib.Path or ExtractedFMU
        A model identifier of ours (built on first use), an ``.fmu`` path or an extracted
        FMU (anything :func:`spintether_fmu.fmi.open_fmu` takes).

    Returns
    -------
    list of str
        The variables whose derivatives the modelDescription lists, in that order.

    Raises
    ------
    FileNotFoundError
        ``fmu`` is neither an FMU file nor one of our models.
    spintether_fmu.fmi.FMUArchiveError
        The file is not a readable FMU.

    Examples
    --------
    >>> from spintether_fmu.cosim.stability import state_names
    >>> state_names("OneBarTether")
    ['theta', 'phi', 'theta_rate', 'phi_rate']
    """
    md = open_fmu(fmu).model_description
    return [d.variable.derivative.name for d in md.derivatives]


def _nominal(var) -> float:
    try:
        value = float(var.nominal) if var.nominal is not None else 1.0
    except (TypeError, ValueError):
        value = 1.0
    return abs(value) if value else 1.0


# ---- the flow map, by Co-Simulation ------------------------------------------------------

_u32p = ctypes.c_void_p
#: the Co-Simulation integrator settings of our FMUs (spintether_fmu.declaration)
_SETTINGS = ("cs_tolerance", "cs_max_step", "cs_fixed_step", "cs_extrapolation_order",
             "cs_integrator")
#: cs_integrator's code of GBS: the extrapolation whose order ``order`` sets
_GBS = float(CS_INTEGRATORS["gbs"][0])


class Flow:
    """The map ``x ↦ y``: the variables ``start`` set to ``x`` at ``t0``, the FMU advanced
    by one ``fmi2DoStep`` to ``t1``, the variables ``observe`` read.

    Parameters
    ----------
    fmu : str, pathlib.Path or ExtractedFMU
        A model identifier, an ``.fmu`` path or an extracted FMU (needs Co-Simulation).
    parameters, inputs : dict, optional
        Values set before every run, by name, in the FMU's units (inputs are held
        constant over the run).
    start : names, optional
        What ``x`` sets: states (their start values) or parameters from which the FMU
        computes its initial state. Default: the continuous states.
    observe : names, optional
        What ``y`` reads: states or outputs. Default: the continuous states.
    tolerance : float
        ``cs_tolerance`` of the FMU's adaptive integrator (when ``fixed_step`` is None).
        These settings are parameters of our FMUs; on an FMU without them (another
        tool's) the runs use its own integrator as it is, and ``fixed_step`` and
        ``order`` are refused.
    fixed_step : float, optional
        The FMU's ``cs_fixed_step``: equal internal steps of at most this size (FMU time
        units) that divide each ``fmi2DoStep``, no error control. The step sequence then
        does not depend on the start point, so the map is smooth (see the module
        docstring).
    order : int, optional
        With ``fixed_step``: the FMU's ``cs_extrapolation_order`` (even, for FMUs that
        integrate by GBS extrapolation; default: the FMU's own, 12 in ours).
    fd_step : float, optional
        Relative finite-difference step: start variable ``j`` is perturbed by ``fd_step``
        times its nominal value (default 1e-5 for central differences, about the cube root
        of the rounding error; 1e-8 for forward differences, its square root).

    Raises
    ------
    ValueError
        A tolerance or step that is not > 0, ``start``/``observe`` that are not lists of
        names, an unknown parameter or input, or ``fixed_step``/``order`` on an FMU
        without ``cs_fixed_step``/``cs_extrapolation_order``.
    FileNotFoundError, spintether_fmu.fmi.FMUArchiveError
        ``fmu`` cannot be found or read.

    Examples
    --------
    The in-plane libration of the rigid tether (``OneBarTether``, no current): a small
    pitch angle ``θ`` (rad) returns after one period ``2π/√3`` of FMU time (argument of
    latitude, rad):

    >>> import math
    >>> from spintether_fmu.cosim.stability import Flow
    >>> with Flow("OneBarTether") as flow:
    ...     y = flow([0.01, 0.0, 0.0, 0.0], 0.0, 2 * math.pi / math.sqrt(3))
    >>> print(y.round(4))               # θ, φ (rad), θ', φ' (rad per rad)
    [0.01 0.   0.   0.  ]
    """

    def __init__(self, fmu: str | Path | ExtractedFMU, parameters: Mapping[str, float] | None = None,
                 inputs: Mapping[str, float] | None = None, *,
                 start: Sequence[str] | None = None, observe: Sequence[str] | None = None,
                 tolerance: float = 1e-10, fixed_step: float | None = None,
                 order: int | None = None, fd_step: float | None = None):
        tolerance = number("tolerance", tolerance, positive=True)
        fixed_step = optional_number("fixed_step", fixed_step, positive=True)
        fd_step = optional_number("fd_step", fd_step, positive=True)
        order = None if order is None else count("order", order)
        for what, names in (("start", start), ("observe", observe)):
            if names is not None and (isinstance(names, (str, bytes)) or not all(
                    isinstance(v, str) for v in names)):
                raise ValueError(f"{what} = {describe_value(names)} must be a list of names")
        self.fmu = open_fmu(fmu)
        self.inst: FMUInstance = self.fmu.instantiate("CoSimulation")
        states = state_names(self.fmu)
        self.start = list(start) if start is not None else states
        self.observe = list(observe) if observe is not None else (
            self.start if start is None or set(self.start) <= set(states) else states)
        self.n, self.m = len(self.start), len(self.observe)
        self.scale = np.array([_nominal(self.fmu.variable(s)) for s in self.start])
        self.fd_step = fd_step
        self.tolerance = float(tolerance)
        self.fixed_step = fixed_step
        self.order = order
        #: the integrator settings this FMU takes as parameters (an FMU of another tool
        #: may have none: its runs then use its own integrator as it is)
        self._settable = {v.name for v in self.fmu.model_description.modelVariables
                          if v.name in _SETTINGS}
        model = self.fmu.model_description.modelName
        if fixed_step is not None and "cs_fixed_step" not in self._settable:
            raise ValueError(f"fixed_step = {fixed_step}: {model} has no cs_fixed_step "
                             "parameter (fixed-step runs need one)")
        if order is not None and "cs_extrapolation_order" not in self._settable:
            raise ValueError(f"order = {order}: {model} does not integrate by "
                             "extrapolation (no cs_extrapolation_order parameter)")
        self.runs = 0                    # trajectories computed (for cost accounting)
        I = self.inst
        self._c = I.component
        self._reset = I.raw("fmi2Reset")
        self._setup = I.raw("fmi2SetupExperiment", ctypes.c_int, ctypes.c_double,
                            ctypes.c_double, ctypes.c_int, ctypes.c_double)
        self._enter = I.raw("fmi2EnterInitializationMode")
        self._exit = I.raw("fmi2ExitInitializationMode")
        self._set_real = I.raw("fmi2SetReal", _u32p, ctypes.c_size_t, ctypes.c_void_p)
        self._get_real = I.raw("fmi2GetReal", _u32p, ctypes.c_size_t, ctypes.c_void_p)
        self._do_step = I.raw("fmi2DoStep", ctypes.c_double, ctypes.c_double, ctypes.c_int)
        self._values: dict[str, float] = {}
        self.set(parameters or {}, inputs or {})
        self._out = np.zeros(self.m)
        self._out_vr = (ctypes.c_uint * max(self.m, 1))(*I.vr(self.observe))

    # the values of every run: parameters, inputs, integrator settings, then x
    def set(self, parameters: Mapping[str, float] | None = None,
            inputs: Mapping[str, float] | None = None, replace: bool = False) -> None:
        """Change parameters or inputs of all later runs.

        Parameters
        ----------
        parameters, inputs : dict, optional
            Values by name (FMU units); an integrator setting (``cs_tolerance`` …) given
            here overrides the flow's own.
        replace : bool
            Forget the values set before (else the new ones are added to them).

        Raises
        ------
        ValueError
            A value that is not a number, a name the FMU does not have, or one of the
            flow's ``start`` variables.
        """
        values = {**numbers_by_name("parameters", parameters or {}),
                  **numbers_by_name("inputs", inputs or {})}
        if replace:
            self._values = {}
        for name, value in values.items():
            try:
                self.fmu.variable(name)
            except KeyError:
                raise ValueError(f"parameters/inputs: {self.fmu.model_description.modelName} "
                                 f"has no variable {name!r}") from None
            if name in self.start:
                raise ValueError(f"{name} is a start variable of this flow")
            self._values[name] = value
        settings = self.settings()
        names = [k for k in self._values if k not in settings] + list(settings) + self.start
        self._names = names
        self._nfix = len(names) - self.n
        self._vr = (ctypes.c_uint * len(names))(*self.inst.vr(names))
        self._vals = np.zeros(len(names))
        self._vals[: self._nfix] = [self._values[k] if k in self._values else settings[k]
                                    for k in names[: self._nfix]]

    def settings(self) -> dict[str, float]:
        """The integrator settings set before every run.

        Returns
        -------
        dict of str to float
            Those of ``cs_tolerance``, ``cs_max_step``, ``cs_fixed_step``,
            ``cs_extrapolation_order`` and ``cs_integrator`` the FMU has: from
            ``tolerance``, ``fixed_step`` and ``order`` (``cs_integrator`` = GBS when an
            order is given) unless set explicitly as parameters. Empty for an FMU
            without these parameters.
        """
        out = {"cs_tolerance": self.tolerance, "cs_max_step": 0.0,
               "cs_fixed_step": float(self.fixed_step or 0.0)}
        if self.order is not None:
            out["cs_extrapolation_order"] = float(self.order)
            out["cs_integrator"] = _GBS        # the order is GBS's, whatever the default
        return {k: self._values.get(k, v) for k, v in out.items() if k in self._settable}

    @property
    def values(self) -> dict[str, float]:
        """The parameters and inputs set before every run (a copy, by name)."""
        return dict(self._values)

    def _fail(self, function: str, mark: int) -> FlowError:
        text = "; ".join(m.text for m in self.inst.messages[mark:] if m.status >= 1)
        return FlowError(f"{self.fmu.model_description.modelName}: {function} failed"
                         + (f": {text}" if text else ""))

    def _start(self, x, t0: float, mark: int) -> None:
        c, vals = self._c, self._vals
        vals[self._nfix:] = x
        if self._reset(c) > 1 or self._setup(c, 0, 0.0, t0, 0, 0.0) > 1 or \
                self._enter(c) > 1:
            raise self._fail("fmi2Reset/SetupExperiment/EnterInitializationMode", mark)
        if self._set_real(c, self._vr, len(vals), vals.ctypes.data) > 1:
            raise self._fail("fmi2SetReal", mark)
        if self._exit(c) > 1:
            raise self._fail("fmi2ExitInitializationMode", mark)
        if len(self.inst.messages) > 10000:      # keep the log of long sweeps bounded
            del self.inst.messages[:-100]

    def __call__(self, x: Sequence[float], t0: float, t1: float) -> np.ndarray:
        """The flow map: ``observe`` at ``t1`` after starting from ``start = x`` at ``t0``.

        Parameters
        ----------
        x : sequence of float
            Values of the ``start`` variables (FMU units).
        t0, t1 : float
            Start and end time (FMU time units); ``t1 <= t0`` reads the initialized
            values without stepping.

        Returns
        -------
        numpy.ndarray
            Values of ``observe`` at ``t1`` (a new array of length ``m``).

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            The FMU refused the start point or the step (its log message is included).
        """
        mark = len(self.inst.messages)
        self._start(x, t0, mark)
        self.runs += 1
        if t1 > t0 and self._do_step(self._c, t0, t1 - t0, 1) != 0:
            raise self._fail(f"fmi2DoStep from {t0:g} to {t1:g}", mark)
        if self._get_real(self._c, self._out_vr, self.m, self._out.ctypes.data) > 1:
            raise self._fail("fmi2GetReal", mark)
        return self._out.copy()

    def trajectory(self, x: Sequence[float], times: Sequence[float],
                   names: Sequence[str] | None = None) -> np.ndarray:
        """A trajectory sampled at given times, by successive ``fmi2DoStep`` calls from
        ``x`` (in fixed-step mode each call divides its interval into equal steps).

        Parameters
        ----------
        x : sequence of float
            Values of the ``start`` variables at ``times[0]``.
        times : sequence of float
            Increasing sample times (FMU time units), the first being the start time.
        names : sequence of str, optional
            The variables read (states or outputs); default ``observe``.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), len(names))``: row ``k`` holds the values at
            ``times[k]``.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            The FMU refused the start point or a step.
        KeyError
            A name the FMU does not have.

        Examples
        --------
        >>> from spintether_fmu.cosim.stability import Flow
        >>> with Flow("OneBarTether") as flow:
        ...     path = flow.trajectory([0.01, 0.0, 0.0, 0.0], [0.0, 0.5, 1.0], ["theta"])
        >>> path.shape
        (3, 1)
        """
        times = np.asarray(times, float)
        names = list(names or self.observe)
        mark = len(self.inst.messages)
        self._start(x, times[0], mark)
        read = self.inst.real_reader(names)
        out = np.empty((len(times), len(names)))
        out[0] = read()
        for k in range(1, len(times)):
            if self._do_step(self._c, times[k - 1], times[k] - times[k - 1], 1) != 0:
                raise self._fail(f"fmi2DoStep at t = {times[k - 1]:g}", mark)
            out[k] = read()
        self.runs += 1
        return out

    def jacobian(self, x: Sequence[float], t0: float, t1: float, scheme: str = "central",
                 base: np.ndarray | None = None) -> np.ndarray:
        """``∂y/∂x`` of the flow map by finite differences of runs.

        Start variable ``j`` is perturbed by ``fd_step`` times its nominal value.

        Parameters
        ----------
        x : sequence of float
            The point (values of ``start``).
        t0, t1 : float
            Start and end time of the runs (FMU time units).
        scheme : {"central", "forward"}
            "central": 2n runs, error O(δ²); "forward": n runs (n + 1 without
            ``base``), error O(δ).
        base : numpy.ndarray, optional
            For "forward": the run at ``x`` (``self(x, t0, t1)``) if already computed.

        Returns
        -------
        numpy.ndarray
            The ``m × n`` Jacobian (for states observed as themselves over a period: the
            monodromy matrix).

        Raises
        ------
        ValueError
            An unknown ``scheme``.
        spintether_fmu.cosim.stability.FlowError
            A perturbed run failed.
        """
        x = np.asarray(x, float)
        h = (self.fd_step or (1e-5 if scheme == "central" else 1e-8)) * self.scale
        J = np.empty((self.m, self.n))
        if scheme == "central":
            for j in range(self.n):
                xp, xm = x.copy(), x.copy()
                xp[j] += h[j]
                xm[j] -= h[j]
                J[:, j] = (self(xp, t0, t1) - self(xm, t0, t1)) / (2 * h[j])
        elif scheme == "forward":
            y0 = self(x, t0, t1) if base is None else base
            for j in range(self.n):
                xp = x.copy()
                xp[j] += h[j]
                J[:, j] = (self(xp, t0, t1) - y0) / h[j]
        else:
            raise ValueError(f"scheme = {scheme!r}: use 'central' or 'forward'")
        return J

    def close(self) -> None:
        """Free the Co-Simulation instance (the flow cannot run afterwards)."""
        self.inst.free()

    def __enter__(self) -> "Flow":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _as_flow(fmu, parameters, inputs, **flow_options) -> Flow:
    for name, values in (("parameters", parameters), ("inputs", inputs)):
        if values is not None:
            numbers_by_name(name, values)
    if isinstance(fmu, Flow):
        if parameters or inputs:
            fmu.set(parameters, inputs)
        return fmu
    return Flow(fmu, parameters, inputs, **flow_options)


# ---- Model Exchange: right-hand side and exact Jacobians ---------------------------------

class ModelView:
    """The right-hand side ``f(t, x, u)`` of an FMU and its exact Jacobians, on one
    initialized Model Exchange instance (states set with ``fmi2SetContinuousStates``).

    Parameters
    ----------
    fmu : str, pathlib.Path or ExtractedFMU
        A model identifier, an ``.fmu`` path or an extracted FMU (needs Model Exchange).
    parameters : dict, optional
        Parameters (and start values) of the instance, by name, in FMU units.
    inputs : names or dict, optional
        The inputs ``u``: their names are the columns of ``∂f/∂u`` in :meth:`evaluate`; a
        dict also sets their values at initialization.
    start_time : float
        FMU time of the initialization.

    Raises
    ------
    FileNotFoundError, spintether_fmu.fmi.FMUArchiveError
        ``fmu`` cannot be found or read.
    KeyError
        A parameter or input the FMU does not have.
    spintether_fmu.fmi.FMIError
        The FMU refuses the parameters or its initialization.

    Examples
    --------
    The averaged spin-plane model at inclination 0.87 rad with the current as input:

    >>> from spintether_fmu.cosim.stability import ModelView
    >>> with ModelView("SpinPlaneAveraged", {"inclination": 0.87},
    ...                inputs=["current"]) as view:
    ...     f, A, B = view.evaluate(0.0, view.initial_state(), [1.0])
    >>> view.states, A.shape, B.shape
    (['k_x', 'k_y', 'k_z', 'spin_rate'], (4, 4), (4, 1))
    """

    def __init__(self, fmu: str | Path | ExtractedFMU, parameters: Mapping[str, float] | None = None,
                 inputs: Mapping[str, float] | Sequence[str] | None = None,
                 start_time: float = 0.0):
        self.fmu = open_fmu(fmu)
        values = dict(inputs) if isinstance(inputs, Mapping) else {}
        self.inputs: list[str] = list(inputs or ())
        self.inst = self.fmu.instantiate("ModelExchange")
        self.inst.initialize({**(parameters or {}), **values}, start_time=start_time)
        self.states = state_names(self.fmu)
        self.derivatives = [d.variable.name for d in self.fmu.model_description.derivatives]
        self.n, self.m = len(self.states), len(self.inputs)
        self.evaluations = 0
        self._set_time = self.inst.raw("fmi2SetTime", ctypes.c_double)
        self._jacobian = None

    def initial_state(self) -> np.ndarray:
        """The state after initialization.

        Returns
        -------
        numpy.ndarray
            The continuous states the FMU computed from its start values and parameters
            (a state set since is returned instead: this reads the instance).
        """
        return self.inst.states()

    def set(self, t: float, x: Sequence[float], u: Mapping[str, float] | None = None
            ) -> None:
        """Set time, inputs and state of the instance (before reading derivatives).

        Parameters
        ----------
        t : float
            FMU time.
        x : sequence of float
            The continuous states, in the order of the view's ``states``.
        u : dict, optional
            Input values by name.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            ``fmi2SetTime`` failed.
        spintether_fmu.fmi.FMIError
            The FMU refused the inputs or the state.
        ValueError
            ``x`` has the wrong length.
        """
        if self._set_time(self.inst.component, float(t)) > 1:
            raise FlowError(f"fmi2SetTime({t}) failed")
        if u:
            self.inst.set(u)
        self.inst.set_states(np.asarray(x, float))

    def f(self, t: float, x: Sequence[float], u: Mapping[str, float] | None = None
          ) -> np.ndarray:
        """The right-hand side ``ẋ = f(t, x, u)``.

        Parameters
        ----------
        t, x, u
            Time, state and inputs (by name; kept by the instance for later calls), as
            for :meth:`set`.

        Returns
        -------
        numpy.ndarray
            The state derivatives (per unit FMU time).

        Raises
        ------
        spintether_fmu.fmi.FMIError
            The FMU refuses the point (e.g. outside its domain).

        Examples
        --------
        The restoring gravity-gradient torque of a pitched rigid tether, ``θ'' = −3 sin θ
        cos θ``:

        >>> from spintether_fmu.cosim.stability import ModelView
        >>> with ModelView("OneBarTether") as view:
        ...     print(view.f(0.0, [0.1, 0.0, 0.0, 0.0]).round(6))
        [ 0.        0.       -0.298004  0.      ]
        """
        self.set(t, x, u)
        return self.inst.derivatives()

    def jacobian(self, t: float, x: Sequence[float], u: Mapping[str, float] | None = None,
                 knowns: Sequence[str] | None = None,
                 unknowns: Sequence[str] | None = None) -> np.ndarray:
        """An exact Jacobian at one point, from the FMU's directional derivatives.

        Parameters
        ----------
        t, x, u
            Time, state and inputs, as for :meth:`set`.
        knowns : sequence of str, optional
            The variables differentiated by (columns); default the states.
        unknowns : sequence of str, optional
            The variables differentiated (rows); default the state derivatives.

        Returns
        -------
        numpy.ndarray
            ``∂ unknowns/∂ knowns``, shape ``(len(unknowns), len(knowns))``
            (default ``∂ẋ/∂x``, n × n).

        Raises
        ------
        spintether_fmu.fmi.FMIError
            The FMU refuses the point or the derivative.
        KeyError
            A name the FMU does not have.
        """
        self.set(t, x, u)
        return self.inst.jacobian(list(unknowns or self.derivatives),
                                  list(knowns or self.states))

    def evaluate(self, t: float, x: Sequence[float], u: Sequence[float] = ()
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``f(t, x, u)``, ``∂f/∂x`` and ``∂f/∂u`` at one point.

        Parameters
        ----------
        t : float
        x : array (n,)
        u : array (m,)
            Values of the view's ``inputs``, in that order.

        Returns
        -------
        f : array (n,)
        A : array (n, n)
        B : array (n, m)
        """
        u = np.asarray(u, float)
        if u.shape != (self.m,):
            raise ValueError(f"u has shape {u.shape}; this view has the inputs {self.inputs}")
        inst = self.inst
        if self._jacobian is None:          # all columns in one pass, buffers kept
            self._jacobian = inst.jacobian_reader(self.derivatives, self.states + self.inputs)
            self._write_inputs = inst.real_writer(self.inputs) if self.m else None
        self.set(t, x)
        if self.m:
            self._write_inputs(u)
        f = inst.derivatives()
        J = self._jacobian()
        self.evaluations += 1
        return f, J[:, : self.n].copy(), J[:, self.n:].copy()

    def close(self) -> None:
        """Free the instance."""
        self.inst.free()

    def __enter__(self) -> "ModelView":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class Linearization:
    """The linear model ``δẋ = A δx + B δu``, ``δy = C δx + D δu`` about ``(t, x, u)``.

    Parameters
    ----------
    A, B, C, D : numpy.ndarray
        ``∂ẋ/∂x`` (n × n), ``∂ẋ/∂u`` (n × m), ``∂y/∂x`` (p × n), ``∂y/∂u`` (p × m), per
        unit FMU time and in the variables' own units.
    t : float
        FMU time of the operating point.
    x : numpy.ndarray
        The state of the operating point.
    u : dict
        The input values set there, by name.
    states, inputs, outputs : list of str
        Names of the rows and columns: the states (of ``x``), the inputs (columns of
        ``B``, ``D``), the outputs (rows of ``C``, ``D``).
    """
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    t: float
    x: np.ndarray
    u: dict
    states: list
    inputs: list
    outputs: list

    @property
    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of ``A`` (per unit FMU time; complex)."""
        return np.linalg.eigvals(self.A)

    def frequencies(self) -> np.ndarray:
        """The oscillation frequencies of the linear model.

        Returns
        -------
        numpy.ndarray
            The distinct positive imaginary parts of the eigenvalues (rad per unit FMU
            time), increasing, rounded to 12 decimals so a conjugate pair counts once.
        """
        w = np.sort(np.abs(self.eigenvalues.imag))
        return np.unique(np.round(w[w > 1e-12], 12))


def linearize(fmu: str | Path | ExtractedFMU | ModelView, x: Sequence[float] | None = None,
              u: Mapping[str, float] | None = None, t: float = 0.0,
              parameters: Mapping[str, float] | None = None, inputs: Sequence[str] = (),
              outputs: Sequence[str] = ()) -> Linearization:
    """The linearization at ``(t, x, u)`` from the FMU's directional derivatives (exact:
    complex step in our FMUs).

    Parameters
    ----------
    fmu : str, pathlib.Path, ExtractedFMU or ModelView
        The model (a :class:`ModelView` is used as it is, else one is made and freed).
    x : sequence of float, optional
        The state; default the FMU's initial state.
    u : dict, optional
        Input values by name (FMU units).
    t : float
        FMU time.
    parameters : dict, optional
        Parameter values by name (ignored when ``fmu`` is a ModelView).
    inputs : sequence of str
        The inputs of ``B`` and ``D`` (default: the names of ``u``).
    outputs : sequence of str
        The outputs of ``C`` and ``D`` (default none).

    Returns
    -------
    Linearization
        ``A``, ``B``, ``C``, ``D`` with the operating point and the names.

    Raises
    ------
    ValueError
        A value that is not a number, ``inputs``/``outputs`` that are not lists of
        names, an unknown variable in ``parameters`` or ``u``, or ``x`` of the wrong
        length.
    spintether_fmu.fmi.FMIError
        The FMU refuses the point or a derivative.

    Examples
    --------
    The rigid tether at the local vertical librates at ``√3`` in plane and ``2`` out of
    plane (rad per rad of orbit):

    >>> from spintether_fmu.cosim.stability import linearize
    >>> linearize("OneBarTether").frequencies().round(6)
    array([1.732051, 2.      ])
    """
    t = number("t", t)
    if u is not None:
        u = numbers_by_name("u", u)
    if parameters is not None:
        parameters = numbers_by_name("parameters", parameters)
    for what, names in (("inputs", inputs), ("outputs", outputs)):
        if isinstance(names, (str, bytes)) or not isinstance(names, Sequence) or not all(
                isinstance(v, str) and v for v in names):
            raise ValueError(f"{what} = {describe_value(names)} must be a list of names")
    try:
        view = fmu if isinstance(fmu, ModelView) else ModelView(fmu, parameters, u)
    except KeyError as exc:      # an unknown variable in parameters or u
        raise ValueError(f"parameters/u: {exc.args[0] if exc.args else exc}") from None
    try:
        x = view.inst.states() if x is None else vector("x", x, view.n)
        inputs = list(inputs or (u or {}))
        view.set(t, x, u)
        A = view.inst.jacobian(view.derivatives, view.states)
        B = view.inst.jacobian(view.derivatives, inputs) if inputs else \
            np.zeros((view.n, 0))
        C = view.inst.jacobian(list(outputs), view.states) if outputs else \
            np.zeros((0, view.n))
        D = view.inst.jacobian(list(outputs), inputs) if outputs and inputs else \
            np.zeros((len(outputs), len(inputs)))
        return Linearization(A, B, C, D, float(t), x.copy(), dict(u or {}), view.states,
                             inputs, list(outputs))
    finally:
        if view is not fmu:
            view.close()


@dataclass
class Equilibrium:
    """An equilibrium ``f(t, x, u) = 0`` of an FMU, with its linearization.

    Parameters
    ----------
    x : numpy.ndarray
        The equilibrium state.
    residual : float
        ``max |f(t, x, u)|`` there.
    iterations : int
        Newton steps taken.
    linearization : Linearization
        The linear model about ``x``.
    """
    x: np.ndarray
    residual: float
    iterations: int
    linearization: Linearization

    @property
    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of the linearization's ``A`` (per unit FMU time)."""
        return self.linearization.eigenvalues


def equilibrium(fmu: str | Path | ExtractedFMU | ModelView, guess: Sequence[float],
                u: Mapping[str, float] | None = None, t: float = 0.0,
                parameters: Mapping[str, float] | None = None, tol: float = 1e-12,
                max_iter: int = 50) -> Equilibrium:
    """A state with ``f(t, x, u) = 0`` by Newton's method from ``guess``.

    The Jacobian is exact (directional derivatives); the steps are least-squares
    solutions, so manifolds of equilibria and first integrals are handled, with
    backtracking on ``|f|`` (a trial point the FMU refuses is skipped).

    Parameters
    ----------
    fmu : str, pathlib.Path, ExtractedFMU or ModelView
        The model (a :class:`ModelView` is used as it is, else one is made and freed).
    guess : sequence of float
        The start of Newton's method (a state).
    u : dict, optional
        Input values by name.
    t : float
        FMU time.
    parameters : dict, optional
        Parameter values by name (ignored when ``fmu`` is a ModelView).
    tol : float
        Convergence: ``max |f|`` at most this (per unit FMU time).
    max_iter : int
        Newton steps at most.

    Returns
    -------
    Equilibrium
        The state, its residual, the Newton steps and the linearization there.

    Raises
    ------
    spintether_fmu.cosim.stability.ConvergenceError
        No convergence in ``max_iter`` steps, or the FMU refuses every point along a
        step (``last`` holds the last iterate).
    spintether_fmu.fmi.FMIError
        The FMU refuses ``guess`` itself.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.stability import equilibrium
    >>> eq = equilibrium("OneBarTether", [0.1, 0.05, 0.0, 0.0])   # the local vertical
    >>> bool(np.allclose(eq.x, 0.0, atol=1e-12)), eq.iterations
    (True, 3)
    """
    view = fmu if isinstance(fmu, ModelView) else ModelView(fmu, parameters, u)
    try:
        x = np.asarray(guess, float).copy()
        r = view.f(t, x, u)
        for it in range(max_iter + 1):
            norm = float(np.linalg.norm(r, np.inf))
            if norm <= tol:
                lin = linearize(view, x, u, t)
                return Equilibrium(x, norm, it, lin)
            J = view.jacobian(t, x, u)
            dx = np.linalg.lstsq(J, -r, rcond=1e-12)[0]
            # backtracking: the first step that reduces |f|, else the shortest one the FMU
            # accepts (at most 1e-3); a trial point the FMU refuses (out of its domain) is
            # no candidate
            step, found = 1.0, None
            while step > 1e-6:
                x_try = x + step * dx
                try:
                    r_try = view.f(t, x_try, u)
                except FMIError:
                    step /= 4
                    continue
                found = (x_try, r_try)
                if np.linalg.norm(r_try, np.inf) < norm or step < 1e-3:
                    break
                step /= 2
            if found is None:
                raise ConvergenceError(f"equilibrium: the FMU refuses every point along the "
                                       f"Newton step from |f| = {norm:.3g} (step {it + 1})",
                                       x, norm)
            x, r = found
        raise ConvergenceError(f"equilibrium: |f| = {norm:.3g} after {max_iter} Newton steps",
                               x, norm)
    finally:
        if view is not fmu:
            view.close()


# ---- periodic orbits by shooting ---------------------------------------------------------

@dataclass
class PeriodicOrbit:
    """A periodic orbit ``x(t0 + T) = x(t0)`` of a (periodically forced) FMU.

    ``monodromy`` is ``∂x(t0 + T)/∂x(t0)``; with a half-period symmetry ``P``
    (``x(t + T/2) = P x(t)``), ``half_map`` is the Jacobian of ``G(x) = P φ_{T/2}(x)`` and
    ``monodromy = half_map²``.

    Parameters
    ----------
    x0 : numpy.ndarray
        The orbit's state at ``t0``.
    period : float
        The period ``T`` (FMU time units).
    t0 : float
        The time of the section ``x0`` lies on.
    monodromy : numpy.ndarray
        ``∂x(t0 + T)/∂x(t0)`` (n × n).
    multipliers : numpy.ndarray
        Its eigenvalues (Floquet multipliers), by decreasing modulus.
    residual : float
        The nominal-scaled shooting residual ``max |G(x0) − x0| / nominal``.
    iterations : int
        Newton steps taken.
    runs : int
        Trajectories computed (the cost).
    method : str
        How the monodromy was computed, in words.
    symmetry : numpy.ndarray, optional
        The involution ``P`` used, if any.
    half_map : numpy.ndarray, optional
        The Jacobian of ``G`` when ``symmetry`` is given.
    """
    x0: np.ndarray
    period: float
    t0: float
    monodromy: np.ndarray
    multipliers: np.ndarray
    residual: float
    iterations: int
    runs: int
    method: str
    symmetry: np.ndarray | None = None
    half_map: np.ndarray | None = None

    @property
    def moduli(self) -> np.ndarray:
        """``|λ|`` of the multipliers (same order)."""
        return np.abs(self.multipliers)

    @property
    def determinant(self) -> float:
        """``det M`` (real part): 1 for a Hamiltonian system (Liouville), a check of the
        monodromy's accuracy."""
        return float(np.linalg.det(self.monodromy).real)

    def exponents(self) -> np.ndarray:
        """The Floquet exponents ``log(λ)/T`` of the multipliers.

        Returns
        -------
        numpy.ndarray
            Complex, per unit FMU time (see :func:`floquet_exponents`).
        """
        return floquet_exponents(self.multipliers, self.period)

    @property
    def stable(self) -> bool:
        """Whether no multiplier lies outside the unit circle (``|λ| ≤ 1 + 1e-9``)."""
        return bool(np.all(self.moduli <= 1 + 1e-9))


def _check_symmetry(P, n):
    if P is None:
        return None
    P = vector("symmetry", P, shape=np.shape(P)) if np.ndim(P) == 2 else vector("symmetry", P)
    if P.ndim == 1:
        P = np.diag(P)
    if P.shape != (n, n) or not np.allclose(P @ P, np.eye(n), atol=1e-12):
        raise ValueError("symmetry must be an n x n involution (P @ P = I)")
    return P


def periodic_orbit(fmu: Flow | str | Path | ExtractedFMU, period: float,
                   guess: Sequence[float], symmetry: Sequence[float] | np.ndarray | None = None,
                   t0: float = 0.0, *,
                   parameters: Mapping[str, float] | None = None,
                   inputs: Mapping[str, float] | None = None, tol: float = 1e-11,
                   max_iter: int = 25, jacobian: np.ndarray | None = None,
                   scheme: str = "central", **flow_options) -> PeriodicOrbit:
    """The periodic orbit through (near) ``guess`` by shooting with Newton's method, and its
    monodromy matrix and Floquet multipliers.

    Parameters
    ----------
    fmu : Flow, str, pathlib.Path or ExtractedFMU
        A :class:`Flow` (used as it is; ``parameters``/``inputs`` are set on it), or what
        :class:`Flow` accepts (then ``parameters``, ``inputs`` and ``flow_options`` make
        the flow).
    period : float
        Period ``T`` in FMU time (the forcing period of a non-autonomous model).
    guess : sequence of float
        Start point at ``t0``.
    symmetry : n x n involution or its diagonal, optional
        ``P`` with ``x(t + T/2) = P x(t)`` on the orbit and ``f(P x, t + T/2) = P f(x, t)``:
        shooting then solves ``P φ_{T/2}(x) = x`` over half the period.
    t0 : float
        The section: the orbit is sought through ``guess`` at this time.
    parameters, inputs : dict, optional
        Values by name for the flow (FMU units).
    tol : float
        Convergence: scaled residual ``max |G(x) - x| / nominal`` below ``tol``.
    max_iter : int
        Newton steps at most.
    jacobian : array, optional
        An approximate Jacobian of the shooting map (e.g. the neighbouring point's
        ``half_map`` or ``monodromy`` in a continuation): Newton then starts with
        Broyden updates of it and differentiates only at the converged orbit.
    scheme : "central" | "forward"
        Finite differences of the final monodromy (see :meth:`Flow.jacobian`).
    **flow_options
        Keyword arguments of :class:`Flow` (``fixed_step``, ``order``, ``tolerance``,
        ``fd_step``, ...) when ``fmu`` is not a Flow.

    Returns
    -------
    PeriodicOrbit
        The orbit, its monodromy matrix, multipliers and cost.

    Raises
    ------
    spintether_fmu.cosim.stability.ConvergenceError
        Newton does not converge in ``max_iter`` steps, its matrix is singular, or the
        trajectories fail from the guess or near the orbit.
    spintether_fmu.cosim.stability.FlowError
        A trajectory of the final finite differences fails.
    ValueError
        A bad period, tolerance, count, scheme, guess, Jacobian or symmetry (not an
        n × n involution).

    Examples
    --------
    The periodic orbit of the rigid electrodynamic tether (Peláez et al. 2000) at
    ``ε = 0.02`` and inclination 45°, by half-period shooting with the mirror symmetry;
    the out-of-plane pair of multipliers lies just outside the unit circle (the
    instability):

    >>> import math
    >>> from spintether_fmu.cosim.stability import periodic_orbit
    >>> orbit = periodic_orbit("OneBarTether", 2 * math.pi, [-0.0047, 0.0, 0.0, 0.0],
    ...                        symmetry=(1, -1, 1, -1),
    ...                        parameters={"inclination": math.radians(45)},
    ...                        inputs={"eps": 0.02}, fixed_step=math.pi / 20, order=10)
    >>> orbit.moduli.round(6), orbit.stable
    (array([1.000001, 1.000001, 0.999999, 0.999999]), False)
    """
    period = number("period", period, positive=True)
    t0 = number("t0", t0)
    tol = number("tol", tol, positive=True)
    max_iter = count("max_iter", max_iter)
    choice("scheme", scheme, ("central", "forward"))
    flow = _as_flow(fmu, parameters, inputs, **flow_options)
    n = flow.n
    guess = vector("guess", guess, n)
    if jacobian is not None:
        jacobian = vector("jacobian", jacobian, shape=(n, n))
    P = _check_symmetry(symmetry, n)
    t1 = t0 + (period / 2 if P is not None else period)
    scale = flow.scale
    runs0 = flow.runs

    def G(x):
        y = flow(x, t0, t1)
        return P @ y if P is not None else y

    def DG(x, base=None):
        J = flow.jacobian(x, t0, t1, scheme=scheme,
                          base=None if base is None else (P @ base if P is not None else base))
        return P @ J if P is not None else J

    failures: list[str] = []

    def residual(x):
        try:
            r = G(x) - x
        except FlowError as exc:
            failures.append(str(exc))
            return None, math.inf
        return r, float(np.max(np.abs(r) / scale))

    x = np.asarray(guess, float).copy()
    B = None if jacobian is None else np.asarray(jacobian, float) - np.eye(n)
    fresh = False                      # is B the differenced Jacobian at x (not Broyden)?
    r, res = residual(x)
    if r is None:
        raise ConvergenceError(f"periodic_orbit: the trajectory from the guess fails: "
                               f"{failures[-1]}", x, res)
    it = 0
    while res > tol:
        if it >= max_iter:
            raise ConvergenceError(f"periodic_orbit: residual {res:.3g} after {it} Newton "
                                   f"steps", x, res)
        it += 1
        if B is None:
            B = DG(x, base=None if scheme == "central" else r + x) - np.eye(n)
            fresh = True
        try:
            dx = np.linalg.solve(B, -r)
        except np.linalg.LinAlgError:
            raise ConvergenceError("periodic_orbit: the Newton matrix (jacobian - I) is "
                                   "singular", x, res) from None
        r_new, res_new = residual(x + dx)
        if not res_new < res:
            if not fresh:              # a stale Broyden matrix: differentiate afresh at x
                B = None
                continue
            step = 0.5                 # the exact Jacobian: damp the step
            while not res_new < res and step > 1e-3:
                r_new, res_new = residual(x + step * dx)
                step /= 2
            if r_new is None:
                raise ConvergenceError("periodic_orbit: trajectories fail near the orbit",
                                       x, res)
            dx = dx * (2 * step)        # the last step tried
        if res_new > 0.25 * res:
            B = None                   # slow progress: differentiate afresh next time
        else:                          # Broyden's update keeps the secant condition B s = Δr
            B = B + np.outer(r_new - r - B @ dx, dx) / (dx @ dx)
        fresh = False
        x, r, res = x + dx, r_new, res_new
    H = DG(x, base=None if scheme == "central" else r + x)
    if P is not None:
        M = H @ H
        mu = np.linalg.eigvals(H)
        lam = mu * mu
    else:
        M = H
        lam = np.linalg.eigvals(M)
    return PeriodicOrbit(x, float(period), float(t0), M, _sort_multipliers(lam), res, it,
                         flow.runs - runs0, f"shooting, {scheme} differences of "
                         f"Co-Simulation runs" + (" (half period, symmetry)" if P is not None
                                                  else ""), P, H if P is not None else None)


def _sort_multipliers(lam: np.ndarray) -> np.ndarray:
    lam = np.asarray(lam, complex)
    return lam[np.lexsort((-lam.imag, -np.abs(lam)))]


def floquet_multipliers(M: np.ndarray | PeriodicOrbit) -> np.ndarray:
    """The Floquet multipliers: eigenvalues of a monodromy matrix.

    Parameters
    ----------
    M : numpy.ndarray or PeriodicOrbit
        A square monodromy matrix, or an orbit (its ``monodromy`` is used).

    Returns
    -------
    numpy.ndarray
        Complex eigenvalues by decreasing modulus (ties: decreasing imaginary part).

    Raises
    ------
    numpy.linalg.LinAlgError
        ``M`` is not square.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.stability import floquet_multipliers
    >>> floquet_multipliers(np.diag([0.5, 2.0]))
    array([2. +0.j, 0.5+0.j])
    """
    M = M.monodromy if isinstance(M, PeriodicOrbit) else np.asarray(M)
    return _sort_multipliers(np.linalg.eigvals(M))


def floquet_exponents(multipliers: Sequence[complex] | np.ndarray, period: float
                      ) -> np.ndarray:
    """The Floquet exponents ``log(λ)/T`` (principal branch of the logarithm).

    Parameters
    ----------
    multipliers : sequence of complex
        Floquet multipliers ``λ``.
    period : float
        The period ``T`` (FMU time units).

    Returns
    -------
    numpy.ndarray
        Complex exponents: the real part is the growth rate per unit time, the imaginary
        part the frequency modulo ``2π/T``.

    Examples
    --------
    >>> import math
    >>> from spintether_fmu.cosim.stability import floquet_exponents
    >>> floquet_exponents([math.e, 1.0], 1.0)
    array([1.+0.j, 0.+0.j])
    """
    return np.log(np.asarray(multipliers, complex)) / period


def monodromy(fmu: Flow | ModelView | str | Path | ExtractedFMU, x0: Sequence[float],
              period: float, t0: float = 0.0,
              symmetry: Sequence[float] | np.ndarray | None = None,
              method: str = "central", *, parameters: Mapping[str, float] | None = None,
              inputs: Mapping[str, float] | None = None, rtol: float = 1e-12,
              **flow_options) -> np.ndarray:
    """The monodromy matrix ``∂x(t0 + T)/∂x(t0)`` at ``x0``.

    Parameters
    ----------
    fmu : Flow, ModelView, str, pathlib.Path or ExtractedFMU
        The model: a :class:`Flow` for the difference methods, a :class:`ModelView` for
        ``"variational"`` (used as they are), or what they accept.
    x0 : sequence of float
        The start state (on the orbit, for the monodromy of a periodic orbit).
    period : float
        The period ``T`` (FMU time units).
    t0 : float
        The start time.
    symmetry : n x n involution or its diagonal, optional
        ``P`` with ``x(t + T/2) = P x(t)`` (difference methods only): the matrix is then
        ``H²`` with ``H = P ∂φ_{T/2}/∂x``.
    method : {"central", "forward", "variational"}
        ``"central"`` / ``"forward"``: finite differences of Co-Simulation runs
        (:meth:`Flow.jacobian`), over the half period when ``symmetry`` is given;
        ``"variational"``: ``Φ' = A(t, x(t)) Φ`` together with the state, integrated by
        SciPy's DOP853 (``rtol``), ``A`` from the FMU's directional derivatives on a Model
        Exchange instance. Independent of the Co-Simulation integrator; Python per step.
    parameters, inputs : dict, optional
        Values by name for the flow or view that is made.
    rtol : float
        Relative tolerance of ``"variational"`` (absolute: ``rtol/100``).
    **flow_options
        Keyword arguments of :class:`Flow` for the difference methods.

    Returns
    -------
    numpy.ndarray
        The n × n monodromy matrix.

    Raises
    ------
    ValueError
        An unknown ``method``, or ``symmetry`` not an n × n involution.
    spintether_fmu.cosim.stability.FlowError
        A run failed, or SciPy's integration of the variational equations failed.

    Examples
    --------
    At the local vertical without current the rigid tether's linear librations are
    neutral: every multiplier has modulus 1.

    >>> import math
    >>> from spintether_fmu.cosim.stability import floquet_multipliers, monodromy
    >>> M = monodromy("OneBarTether", [0.0] * 4, 2 * math.pi, fixed_step=math.pi / 20,
    ...               order=10)
    >>> abs(floquet_multipliers(M)).round(6)
    array([1., 1., 1., 1.])
    """
    choice("method", method, ("central", "forward", "variational"))
    if method in ("central", "forward"):
        flow = _as_flow(fmu, parameters, inputs, **flow_options)
        P = _check_symmetry(symmetry, flow.n)
        if P is None:
            return flow.jacobian(x0, t0, t0 + period, scheme=method)
        H = P @ flow.jacobian(x0, t0, t0 + period / 2, scheme=method)
        return H @ H
    from scipy.integrate import solve_ivp

    view = fmu if isinstance(fmu, ModelView) else ModelView(fmu, parameters, inputs)
    try:
        n = view.n

        def rhs(t, z):
            x = z[:n]
            view.set(t, x)
            dx = view.inst.derivatives()
            A = view.inst.jacobian(view.derivatives, view.states)
            return np.concatenate([dx, (A @ z[n:].reshape(n, n)).ravel()])

        z0 = np.concatenate([np.asarray(x0, float), np.eye(n).ravel()])
        sol = solve_ivp(rhs, (t0, t0 + period), z0, method="DOP853", rtol=rtol,
                        atol=rtol * 1e-2)
        if not sol.success:
            raise FlowError(f"variational equations: {sol.message}")
        return sol.y[n:, -1].reshape(n, n)
    finally:
        if view is not fmu:
            view.close()


# ---- stroboscopic (Poincaré) maps and their fixed points ---------------------------------

@dataclass
class FixedPoint:
    """A fixed point of a map (a stroboscopic map, the one-orbit map of the spin plane),
    with the map's Jacobian there.

    Parameters
    ----------
    x : numpy.ndarray
        The fixed point.
    jacobian : numpy.ndarray
        The map's Jacobian at ``x`` (for a stroboscopic map: the monodromy matrix).
    multipliers : numpy.ndarray
        Its eigenvalues.
    residual : float
        The residual ``|P(x) − x|`` (scaled as by the finder).
    iterations : int
        Newton steps taken.
    """
    x: np.ndarray
    jacobian: np.ndarray
    multipliers: np.ndarray
    residual: float
    iterations: int

    @property
    def index(self) -> int:
        """Lefschetz index ``sign det(I − DP)`` (0 if degenerate)."""
        d = np.linalg.det(np.eye(len(self.jacobian)) - self.jacobian)
        return int(np.sign(d)) if abs(d) > 1e-10 else 0

    def classify(self, tol: float = 1e-6) -> str:
        """The type of the fixed point, from its multipliers.

        Parameters
        ----------
        tol : float
            Tolerance on ``|λ| = 1`` and on a zero imaginary part.

        Returns
        -------
        str
            "elliptic" (all multipliers on the unit circle and complex), "parabolic"
            (all on the unit circle, some real: λ = ±1), "hyperbolic" (all real, some
            ``|λ| > 1``), else "unstable" (some ``|λ| > 1``) or "stable".

        Examples
        --------
        >>> import numpy as np
        >>> from spintether_fmu.cosim.stability import FixedPoint
        >>> J = np.array([[0.0, -1.0], [1.0, 0.0]])         # a quarter turn
        >>> FixedPoint(np.zeros(2), J, np.linalg.eigvals(J), 0.0, 0).classify()
        'elliptic'
        """
        lam = self.multipliers
        mod = np.abs(lam)
        if np.all(np.abs(mod - 1) < tol):
            if np.all(np.abs(lam.imag) > tol):
                return "elliptic"
            return "parabolic"
        if np.all(np.abs(lam.imag) < tol) and np.any(mod > 1 + tol):
            return "hyperbolic"
        return "unstable" if np.any(mod > 1 + tol) else "stable"


class StroboscopicMap:
    """``P(x) = φ_{t0 → t0+T}(x)``: the Poincaré map of a ``T``-periodic system on the
    section ``t = t0 (mod T)``. Its fixed points are the ``T``-periodic orbits.

    Parameters
    ----------
    flow : Flow
        The flow whose start and observed variables are the states.
    period : float
        The period ``T`` (FMU time units).
    t0 : float
        The section's time.
    scheme : {"central", "forward"}
        Finite differences of :meth:`jacobian` (see :meth:`Flow.jacobian`).

    Examples
    --------
    The local vertical is a fixed point of the rigid tether's one-orbit map:

    >>> import math
    >>> from spintether_fmu.cosim.stability import Flow, StroboscopicMap
    >>> with Flow("OneBarTether") as flow:
    ...     print(StroboscopicMap(flow, 2 * math.pi)([0.0] * 4))
    [0. 0. 0. 0.]
    """

    def __init__(self, flow: Flow, period: float, t0: float = 0.0, scheme: str = "central"):
        self.flow, self.period, self.t0, self.scheme = flow, float(period), float(t0), scheme

    def __call__(self, x: Sequence[float]) -> np.ndarray:
        """The image ``P(x)``: the state one period after ``x``.

        Parameters
        ----------
        x : sequence of float
            A state on the section.

        Returns
        -------
        numpy.ndarray
            The state at ``t0 + T``.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            The run failed.
        """
        return self.flow(x, self.t0, self.t0 + self.period)

    def jacobian(self, x: Sequence[float]) -> np.ndarray:
        """The map's Jacobian ``∂P/∂x`` by finite differences of the flow's runs.

        Parameters
        ----------
        x : sequence of float
            The point where the map is differentiated (the relative step is the flow's
            ``fd_step``, the scheme this map's ``scheme``).

        Returns
        -------
        numpy.ndarray
            n × n; at a fixed point, the monodromy matrix of the periodic orbit.

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            A perturbed run failed.
        """
        return self.flow.jacobian(x, self.t0, self.t0 + self.period, scheme=self.scheme)

    def iterate(self, x: Sequence[float], count: int) -> np.ndarray:
        """The orbit of the map: ``x, P(x), P²(x), …``.

        Parameters
        ----------
        x : sequence of float
            The first point.
        count : int
            Points wanted (``x`` included).

        Returns
        -------
        numpy.ndarray
            Shape ``(count, n)`` (one row for ``count <= 1``).

        Raises
        ------
        spintether_fmu.cosim.stability.FlowError
            A run failed.
        """
        out = [np.asarray(x, float)]
        for _ in range(count - 1):
            out.append(self(out[-1]))
        return np.array(out)

    def fixed_point(self, guess: Sequence[float], tol: float = 1e-11, max_iter: int = 30
                    ) -> FixedPoint:
        """The fixed point near ``guess`` (a ``T``-periodic orbit) by shooting
        (:func:`periodic_orbit` without symmetry).

        Parameters
        ----------
        guess : sequence of float
            Start of Newton's method.
        tol : float
            Convergence on the nominal-scaled residual.
        max_iter : int
            Newton steps at most.

        Returns
        -------
        FixedPoint
            With the monodromy matrix as Jacobian and its multipliers.

        Raises
        ------
        spintether_fmu.cosim.stability.ConvergenceError
            Newton does not converge.
        spintether_fmu.cosim.stability.FlowError
            A run of the final differences fails.
        """
        orbit = periodic_orbit(self.flow, self.period, guess, t0=self.t0, tol=tol,
                               max_iter=max_iter, scheme=self.scheme)
        return FixedPoint(orbit.x0, orbit.monodromy, orbit.multipliers, orbit.residual,
                          orbit.iterations)


def poincare_map(fmu: Flow | str | Path | ExtractedFMU, period: float, t0: float = 0.0, *,
                 parameters: Mapping[str, float] | None = None,
                 inputs: Mapping[str, float] | None = None, scheme: str = "central",
                 **flow_options) -> StroboscopicMap:
    """The stroboscopic map over one forcing period (the Poincaré map on ``t = t0 mod T``;
    the forced FMUs here are periodic in their time, so this is their natural section).

    Parameters
    ----------
    fmu : Flow, str, pathlib.Path or ExtractedFMU
        A :class:`Flow` (used as it is), or what :class:`Flow` accepts.
    period : float
        The forcing period ``T`` (FMU time units).
    t0 : float
        The section's time.
    parameters, inputs : dict, optional
        Values by name for the flow.
    scheme : {"central", "forward"}
        Finite differences of the map's Jacobian.
    **flow_options
        Keyword arguments of :class:`Flow` when ``fmu`` is not a Flow.

    Returns
    -------
    StroboscopicMap
        The map (it owns a new Flow unless one was given: close ``map.flow``).

    Raises
    ------
    ValueError
        Bad parameters, inputs or flow options.
    """
    return StroboscopicMap(_as_flow(fmu, parameters, inputs, **flow_options), period, t0,
                           scheme)


def converged_step(flow: Flow, x: Sequence[float], t0: float, t1: float, tol: float = 1e-11,
                   h0: float | None = None, max_halvings: int = 8) -> float:
    """The step size for ``Flow(fixed_step=...)`` that meets ``tol`` at ``x``.

    The largest of ``h0, h0/2, …`` whose fixed-step run differs from the run with half
    that step by less than ``tol`` (scaled by the nominals; Richardson: for a method of
    order p the error of step ``h`` is about 2^p/(2^p − 1) times that difference). The
    flow's own ``fixed_step`` is restored afterwards.

    Parameters
    ----------
    flow : Flow
        The flow (its FMU needs ``cs_fixed_step``).
    x : sequence of float
        The start point of the test runs.
    t0, t1 : float
        Start and end time of the test runs (FMU time units).
    tol : float
        Accepted difference between a run and the run with half its step.
    h0 : float, optional
        The first step tried; default ``(t1 − t0)/64``.
    max_halvings : int
        Halvings at most.

    Returns
    -------
    float
        The step (FMU time units); ``h0/2**max_halvings`` if no halving met ``tol``.

    Raises
    ------
    ValueError
        The FMU has no ``cs_fixed_step`` parameter.
    spintether_fmu.cosim.stability.FlowError
        A run failed.

    Examples
    --------
    >>> import math
    >>> from spintether_fmu.cosim.stability import Flow, converged_step
    >>> with Flow("OneBarTether", order=10, fixed_step=math.pi / 20) as flow:
    ...     h = converged_step(flow, [0.01, 0.0, 0.0, 0.0], 0.0, 2 * math.pi, tol=1e-9,
    ...                        h0=math.pi / 10)
    >>> round(h / math.pi, 3)
    0.1
    """
    if "cs_fixed_step" not in flow._settable:
        raise ValueError(f"{flow.fmu.model_description.modelName} has no cs_fixed_step "
                         "parameter: its runs cannot take fixed steps")
    saved = flow.fixed_step
    h = h0 or (t1 - t0) / 64
    try:
        flow.fixed_step = h
        flow.set()
        y = flow(x, t0, t1)
        for _ in range(max_halvings):
            flow.fixed_step = h / 2
            flow.set()
            y2 = flow(x, t0, t1)
            if np.max(np.abs(y2 - y) / np.maximum(flow.scale[: len(y)] if flow.m == flow.n
                                                  else 1.0, 1e-300)) < tol:
                return h
            h, y = h / 2, y2
        return h
    finally:
        flow.fixed_step = saved
        flow.set()


# ---- which mode is which -------------------------------------------------------------------

def modal_weights(vectors: np.ndarray, basis: np.ndarray) -> np.ndarray:
    """The modal shares of eigenvectors in a basis (e.g. the normal modes of the unforced
    system).

    Parameters
    ----------
    vectors : numpy.ndarray
        Eigenvectors as columns (n × r, real or complex).
    basis : numpy.ndarray
        Basis vectors as columns (n × n, invertible).

    Returns
    -------
    numpy.ndarray
        ``w[i, k]``: the share of ``vectors[:, i]`` on ``basis[:, k]`` (squared moduli of
        the coefficients of ``vectors`` in ``basis``, each row summing to 1).

    Raises
    ------
    numpy.linalg.LinAlgError
        ``basis`` is singular.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.stability import modal_weights
    >>> modal_weights(np.array([[1.0, 1.0], [1.0, -1.0]]), np.eye(2))
    array([[0.5, 0.5],
           [0.5, 0.5]])
    """
    c = np.linalg.solve(basis, vectors)
    w = np.abs(c.T) ** 2
    return w / w.sum(axis=1, keepdims=True)


def label_modes(vectors: np.ndarray, basis: np.ndarray, names: Sequence[str]) -> list[str]:
    """Name each eigenvector after the normal mode it continues.

    A one-to-one assignment of columns of ``vectors`` to columns of ``basis`` maximizing
    the total modal share (:func:`modal_weights`; Hungarian algorithm).

    Parameters
    ----------
    vectors, basis : numpy.ndarray
        As for :func:`modal_weights` (``vectors`` e.g. of a monodromy matrix, ``basis``
        the unforced normal modes); at most n columns of ``vectors``.
    names : sequence of str
        ``names[k]`` names ``basis[:, k]``.

    Returns
    -------
    list of str
        One name per column of ``vectors`` (``numpy.linalg.LinAlgError`` for a singular
        ``basis``, as :func:`modal_weights`).

    Examples
    --------
    >>> from spintether_fmu.cosim.stability import label_modes
    >>> label_modes(np.array([[0.1, 1.0], [1.0, 0.2]]), np.eye(2),
    ...             ["in-plane", "out-of-plane"])
    ['out-of-plane', 'in-plane']
    """
    from scipy.optimize import linear_sum_assignment

    w = modal_weights(vectors, basis)
    rows, cols = linear_sum_assignment(-w)
    out = [""] * w.shape[0]
    for r, c in zip(rows, cols):
        out[r] = names[c]
    return out


def exponential_monodromy(fmu: ModelView | str | Path | ExtractedFMU, times: Sequence[float],
                          states: np.ndarray,
                          parameters: Mapping[str, float] | None = None,
                          inputs: Mapping[str, float] | None = None) -> np.ndarray:
    """``Φ(t_N, t_0) ≈ Π_k exp(A_k (t_{k+1} − t_k))``, ``A_k`` the FMU's exact Jacobian at
    the midpoint of step ``k`` on a reference trajectory (``states[k]`` at
    ``(t_k + t_{k+1})/2``): the exponential midpoint (2nd-order Magnus) rule.

    For stiff oscillatory systems (tethers much stiffer than the slow dynamics of
    interest): each factor is exact for frozen coefficients, so the step need resolve only
    the variation of the reference motion, not the fast modes. Check by halving the steps.

    Parameters
    ----------
    fmu : ModelView, str, pathlib.Path or ExtractedFMU
        The model (a :class:`ModelView` is used as it is, with its inputs).
    times : sequence of float
        The step boundaries ``t_0 < … < t_N`` (FMU time units).
    states : numpy.ndarray
        The reference states at the step midpoints, one row per step (at least N rows).
    parameters, inputs : dict, optional
        Values by name for the view that is made.

    Returns
    -------
    numpy.ndarray
        The n × n transition matrix ``Φ(t_N, t_0)``.

    Raises
    ------
    spintether_fmu.fmi.FMIError
        The FMU refuses a reference state.

    Examples
    --------
    >>> import numpy as np
    >>> from spintether_fmu.cosim.stability import exponential_monodromy
    >>> times = np.linspace(0.0, 2 * np.pi, 201)
    >>> Phi = exponential_monodromy("OneBarTether", times, np.zeros((200, 4)))
    >>> abs(np.linalg.eigvals(Phi)).round(9)
    array([1., 1., 1., 1.])
    """
    from scipy.linalg import expm

    view = fmu if isinstance(fmu, ModelView) else ModelView(fmu, parameters, inputs)
    try:
        times = np.asarray(times, float)
        Phi = np.eye(view.n)
        for k in range(len(times) - 1):
            h = times[k + 1] - times[k]
            A = view.jacobian(0.5 * (times[k] + times[k + 1]), states[k])
            Phi = expm(A * h) @ Phi
        return Phi
    finally:
        if view is not fmu:
            view.close()
