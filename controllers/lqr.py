"""Linear-quadratic regulators designed on the FMUs' own linearizations.

Both linearize an FMU through its directional derivatives (``fmi2GetDirectionalDerivative``,
exact in our FMUs, via :class:`~spintether_fmu.cosim.stability.ModelView`): no model
equation is written again. The Riccati machinery is :mod:`spintether_fmu.controllers.riccati`.

* :class:`SpinAxisLQR` — spin-plane pointing (and spin rate) of the spinning tether, designed
  on ``SpinPlaneAveraged``, run on ``SpinningTether`` (or on the averaged model itself).
* :class:`PeriodicOrbitLQR` — regulation about the periodic orbit of a periodically forced
  FMU (the two-bar tether's lateral motion), input bounds, fixed nominal input.

**Why a periodic discrete design for the spin axis.** Linearized about a commanded normal
``k*`` the averaged model is periodic in the true anomaly ν: the field ``b(ν)`` turns
through the orbit, and the actuator matrix of the ``cos 2φ, sin 2φ`` current harmonics is a
rotation by the field's angle in the spin plane, so its orbit mean is small (an eighth of
its typical size in closed loop 1): an orbit-averaged model would see almost no actuator.
The gravity-gradient torque to be cancelled at a non-equilibrium ``k*`` varies along the
orbit as well.
Hence: the model is sampled at the controller's update grid over one orbit (``Φ_j, Γ_j,
d_j``, ``d_j`` the drift of the non-equilibrium ``k*``), and the periodic Riccati equation
gives the periodic gains ``K_j`` and the feed-forward ``v_j`` — what ``control.dlqr``
computes for a time-invariant model (checked in the tests), extended to a periodic one: the
feed-forward is optimal over the orbit, not instant by instant. ``design="frozen"`` instead
schedules ``control.lqr`` gains of the frozen continuous model on ν with an instantaneous
least-squares trim; with the same weights it holds the spin plane as well but needs more
current (closed loop 1 of tests/test_controllers_closed_loop.py: peak 5.9 A vs 4.0 A, RMS
4.1 A vs 2.8 A, both 0.17° pointing error).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..checks import (bryson_weight, choice, count, number, numbers_by_name, optional_number,
                      vector)
from ..cosim.master import suggestion
from ..cosim.stability import (ConvergenceError, Flow, FlowError, ModelView, periodic_orbit,
                               state_names)
from ..fmi import FMIError, FMUArchiveError, open_fmu
from .riccati import (PeriodicGain, closed_loop_multipliers, compose, discretize, lqr_gain,
                      periodic_lqr, sampled_model)
from .spin import SPIN_INPUTS, SpinController, bound_command, project_current

__all__ = ["SpinAxisLQR", "PeriodicOrbitLQR"]

TWO_PI = 2.0 * math.pi


class SpinAxisLQR(SpinController):
    """Spin-plane pointing and spin-rate LQR of the spinning electrodynamic tether.

    Designed on ``SpinPlaneAveraged`` linearized (directional derivatives) about the
    commanded normal ``k*`` and spin rate ``Ω*`` with the nominal input ``(I_nom, 0, 0)``, on
    the update grid over one orbit; ``design="periodic"`` solves the periodic Riccati
    equation of that affine periodic model (see the module docstring for why), so the gain
    ``K_j`` and the feed-forward ``v_j`` that holds the non-equilibrium ``k*`` are scheduled
    on the true anomaly. At run time (:class:`SpinController`) it reads the full model's
    attitude, spin rate, spin phase and true anomaly and commands the tether current, the
    amplitudes scaled to the peak-current bound ``current_limit`` (and, with
    ``slew_rate_limit`` [A per rad of ν], rate-limited; ``rate_cuts`` records by how much
    each command was cut).

    Parameters
    ----------
    pointing_scale, spin_rate_scale, current_scale : float
        Bryson weights: ``Q = diag(1/pointing_scale² (k, 3×), 1/spin_rate_scale²)``,
        ``R = 1/current_scale² I`` (``pointing_scale`` in rad, > 0; ``spin_rate_scale``
        dimensionless, ``0`` leaves Ω unweighted; ``current_scale`` in A, default the
        limit).
    charge_scale : float, optional
        Weight ``1/charge_scale²`` [A rad] on the charge deficit ``∫(I0 − I_nom)dν`` (an
        integrator state of the controller): keeps the orbit-mean current at the program's
        while Ω is regulated. Needs the input ``current`` and ``design="periodic"``.
    design : {"periodic", "frozen"}
        Periodic Riccati solution, or ``control.lqr`` of the frozen model at each grid point.
    substeps : int
        Linearizations per update interval in the periodic design (1 … 64).
    slew_rate_limit : float, optional
        Largest change of an amplitude per rad of true anomaly [A/rad]; None: no limit.
    **options
        The keywords of :class:`~spintether_fmu.controllers.spin.SpinController`: the
        orbit (``inclination`` [rad], ``eccentricity``), the design spin rate
        ``spin_rate`` (per unit τ, also the reference unless ``spin_rate_ref``), the
        commanded normal (``normal`` or ``theta_ref, beta_ref`` [rad]),
        ``nominal_current`` [A] (the current program the controller deviates from, e.g. a
        deorbit current; the cost is on the deviation), ``current_limit`` [A],
        ``inputs`` (which harmonics it uses, default all three), ``updates_per_orbit``,
        ``samples_per_spin``, ``plant``, ``parameters`` (further model parameters, shared
        by both FMUs) and ``period``.

    Attributes
    ----------
    gain : PeriodicGain
        The designed law (:class:`~spintether_fmu.controllers.riccati.PeriodicGain`).
    Q, R : numpy.ndarray
        The state and input weights of the design.
    charge_deficit : float
        ``∫ (I0 − I_nom) dν`` of the run so far [A rad].
    rate_cuts : list of float
        How much the slew bound cut each command of the run [A].

    Raises
    ------
    ValueError
        When an argument is out of range or of the wrong kind (the message names it), or
        no LQR design exists at the commanded normal (e.g. a normal the currents cannot
        steer; the message names the normal, spin rate and currents).

    Notes
    -----
    No example here: the design builds the ``SpinPlaneAveraged`` FMU and linearizes it at
    every update of an orbit; ``tests/test_controllers_lqr.py`` and
    ``examples/controller_in_the_loop.py`` show it in use.
    """

    def __init__(self, *, pointing_scale: float = math.radians(1.0),
                 spin_rate_scale: float = 0.0, current_scale: float | None = None,
                 charge_scale: float | None = None, design: str = "periodic",
                 substeps: int = 2, slew_rate_limit: float | None = None, **options):
        super().__init__(**options)
        choice("design", design, ("periodic", "frozen"))
        pointing_scale = number("pointing_scale [rad]", pointing_scale, positive=True)
        spin_rate_scale = number("spin_rate_scale", spin_rate_scale, nonnegative=True)
        current_scale = optional_number("current_scale [A]", current_scale, positive=True)
        charge_scale = optional_number("charge_scale [A rad]", charge_scale, positive=True)
        substeps = count("substeps", substeps, maximum=64)
        self.design = design
        self.slew_rate_limit = optional_number("slew_rate_limit", slew_rate_limit, positive=True)
        q_omega = 0.0 if not spin_rate_scale else bryson_weight("spin_rate_scale",
                                                                 spin_rate_scale)
        if "current" not in self.inputs:
            q_omega = 0.0        # Ω cannot be steered without a constant current
        # without a constant current Ω is neither steerable nor changed (averaged model):
        # the design then has the normal k only, at the design Ω
        self.n_design = 4 if "current" in self.inputs else 3
        weights = [bryson_weight("pointing_scale [rad]", pointing_scale)] * 3 + \
            [q_omega][: self.n_design - 3]
        # the charge deficit q = ∫ (I0 − I_nom) dν: weighting it keeps the orbit-mean current
        # at the program's (a deorbit current is not given up to hold Ω)
        self.charge = charge_scale is not None
        if self.charge:
            if "current" not in self.inputs:
                raise ValueError("charge_scale needs the input 'current'")
            if design != "periodic":
                raise ValueError("charge_scale needs design = 'periodic'")
            if not charge_scale > 0:
                raise ValueError(f"charge_scale = {charge_scale!r} A rad must be > 0")
            weights.append(bryson_weight("charge_scale [A rad]", charge_scale))
        self.Q = np.diag(weights)
        r = (bryson_weight("current_limit [A] (the default current_scale)",
                           self.current_limit) if current_scale is None
             else bryson_weight("current_scale [A]", current_scale))
        self.R = np.diag(np.full(len(self.inputs), r))
        try:
            # an overflow in the design's arithmetic (a model far too fast for the sampling)
            # is an ArithmeticError like the others, not a numpy warning before it
            with np.errstate(over="raise", invalid="raise"):
                self.gain = self._design(substeps)
        except (np.linalg.LinAlgError, ValueError, ArithmeticError, FMIError) as exc:
            # e.g. a normal the currents cannot steer, or weights too far apart
            raise ValueError(f"{type(self).__name__}: no {design} LQR design at the commanded "
                             f"normal {np.round(self.normal, 6).tolist()} (normal or "
                             f"theta_ref/beta_ref), spin rate {self.spin_rate_ref:g}, "
                             f"nominal_current {self.nominal_current:g} A, current_limit "
                             f"{self.current_limit:g}: {exc}") from None
        self.reset(0.0)

    def reset(self, t0: float) -> None:
        """Start a run: as
        :meth:`~spintether_fmu.controllers.spin.SpinController.reset`, and the charge
        deficit and the record of slew cuts start from zero.

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units; not used).
        """
        super().reset(t0)
        self.charge_deficit = 0.0          # ∫ (I0 − I_nom) dν so far [A rad]
        self.rate_cuts: list[float] = []   # how much the slew bound cut each command [A]

    def _design(self, substeps: int) -> PeriodicGain:
        lin = self.averaged_model()
        try:
            N, h, x0, nd = self.updates_per_orbit, self.h, self.x_ref, self.n_design
            u_full = self.full_input(self.nominal)
            # the averaged model's inputs are all three; the controlled ones are columns
            cols = [SPIN_INPUTS.index(n) for n in self.inputs]
            if self.design == "periodic":
                Phi, Gam = np.zeros((N, nd, nd)), np.zeros((N, nd, len(cols)))
                d = np.zeros((N, nd))
                for j in range(N):
                    F, G, c = sampled_model(lin, j * h, h, x0, u_full, substeps)
                    Phi[j], Gam[j] = F[:nd, :nd], G[:nd, cols]
                    # drift of δx = x − x*
                    d[j] = (F @ x0 + G @ u_full + c - x0)[:nd]
                x0 = x0[:nd]
                if self.charge:          # q_{j+1} = q_j + h (I0_j − I_nom)
                    k0 = self.inputs.index("current")
                    Phi = np.pad(Phi, ((0, 0), (0, 1), (0, 1)))
                    Phi[:, 4, 4] = 1.0
                    Gam = np.pad(Gam, ((0, 0), (0, 1), (0, 0)))
                    Gam[:, 4, k0] = h
                    d = np.pad(d, ((0, 0), (0, 1)))
                    x0 = np.append(x0, 0.0)
                K, v, P, s, sweeps, change = periodic_lqr(Phi, Gam, self.Q, self.R, d)
                mult = closed_loop_multipliers(Phi, Gam, K)
                self.design_model = (Phi, Gam, d)
            else:
                self.design_model = []
                K, v = np.zeros((N, len(cols), nd)), np.zeros((N, len(cols)))
                P, s = np.zeros((N, nd, nd)), np.zeros((N, nd))
                for j in range(N):
                    f, A, B = lin.evaluate(j * h, x0, u_full)
                    A, B, f = A[:nd, :nd], B[:nd, cols], f[:nd]
                    K[j], P[j] = lqr_gain(A, B, self.Q, self.R)
                    v[j] = np.linalg.lstsq(B, f, rcond=None)[0]     # trim: B (-v) = -f
                    self.design_model.append((A, B, f))
                x0 = x0[:nd]
                sweeps, change, mult = 0, 0.0, np.zeros(0)
        finally:
            lin.close()
        return PeriodicGain(K, v, P, s, 0.0, h, np.tile(x0, (N, 1)),
                            np.tile(self.nominal, (N, 1)), sweeps, change, mult)

    def lqr_command(self, nu: float, x: Sequence[float] | np.ndarray) -> np.ndarray:
        """The unconstrained LQR amplitudes at a true anomaly for the measured state (the
        charge deficit is the controller's own).

        Parameters
        ----------
        nu : float
            True anomaly [rad]; the nearest grid point's gain is used.
        x : sequence of float
            Measured ``(k_x, k_y, k_z, spin_rate)``.

        Returns
        -------
        numpy.ndarray (m,)
            Amplitudes [A] of the controlled inputs, before the current and slew bounds.
        """
        x = np.asarray(x, float)[: self.n_design]
        if self.charge:
            x = np.append(x, self.charge_deficit)
        return self.gain.control(nu, x)

    def update(self, nu: float, x: np.ndarray) -> np.ndarray:
        """The amplitudes sent at an update: the LQR command (:meth:`lqr_command`) scaled
        to the peak-current bound and, with a slew-rate limit, rate-limited; the charge
        deficit is advanced by the last update's current first.

        Parameters
        ----------
        nu, x
            As in :meth:`~spintether_fmu.controllers.spin.SpinController.update`.

        Returns
        -------
        numpy.ndarray (m,)
            The bounded LQR amplitudes [A].
        """
        if self.charge and self.updates:
            last_nu, last_u = self.updates[-1]
            self.charge_deficit += (last_u[self.inputs.index("current")]
                                    - self.nominal[self.inputs.index("current")]) * (nu - last_nu)
        wanted = project_current(self.lqr_command(nu, x), self.current_limit, self.inputs)
        sent = bound_command(wanted, self._u, self.current_limit, self.slew_step(nu),
                             self.inputs)
        self.rate_cuts.append(float(np.max(np.abs(sent - wanted))))
        return sent

    def __repr__(self) -> str:
        return (f"SpinAxisLQR(normal={np.round(self.normal, 6).tolist()}, "
                f"spin_rate_ref={self.spin_rate_ref}, current_limit={self.current_limit}, "
                f"inputs={self.inputs}, design={self.design!r}, plant={self.plant!r})")


# ---- regulation about a periodic orbit ----------------------------------------------------

class PeriodicOrbitLQR:
    """LQR about the periodic orbit of a periodically forced FMU (e.g. ``TwoBarTether``,
    whose orbit at constant current replaces the local vertical and is unstable).

    At construction: the periodic orbit at the nominal inputs by shooting
    (:func:`spintether_fmu.cosim.stability.periodic_orbit`), the orbit sampled on the grid
    ``t_j = j h`` (``h = period/samples``) and at substep midpoints, the FMU linearized there
    (directional derivatives), discretized over each sample (zero-order hold), and the
    periodic Riccati equation solved (:func:`periodic_lqr`). At run time (sampled at ``h``,
    FMU time = the grid): ``u = u_nom − K_j (x − x_orbit(t_j))``, clipped to ``bounds``. The
    nominal input is the mean the law comes back to: once on the orbit the command is the
    nominal one (e.g. the mean drag current stays at ``eps1 = nominal``).

    Parameters
    ----------
    model : str or pathlib.Path
        FMU (model identifier or path).
    parameters : dict, optional
        Its parameters (FMU units).
    nominal : dict
        Nominal (mean) values of the controlled inputs, e.g. ``{"eps1": 0.5}`` (FMU input
        units).
    bounds : dict
        ``{input: [low, high]}`` (FMU input units; infinite bounds need
        ``input_scales``).
    orbit_period : float
        Forcing period of the FMU, in FMU time (2π: one orbit); the periodic orbit and the
        periodic gains have this period.
    samples : int
        Samples per forcing period; the controller's sampling period (``period``, what
        the master samples it at) is ``orbit_period / samples``.
    state_scales : dict or float, optional
        Bryson scales of the states (default: each state's nominal value).
    input_scales : dict or float, optional
        Bryson scales of the inputs (default: half the bounds' width).
    symmetry : list, optional
        Half-period symmetry of the orbit for shooting (diagonal of ``P``).
    fixed_inputs : dict, optional
        Other inputs held constant.
    substeps : int
        Linearizations per sample (at substep midpoints along the orbit).
    orbit_step : float, optional
        Fixed internal step of the shooting runs (default: the substep).

    Attributes
    ----------
    orbit : PeriodicOrbit
        The periodic orbit found (:func:`spintether_fmu.cosim.stability.periodic_orbit`,
        a :class:`~spintether_fmu.cosim.stability.PeriodicOrbit`).
    x_orbit : numpy.ndarray (samples, n)
        The orbit's states at the grid points.
    gain : PeriodicGain
        The designed law, with its closed-loop multipliers.
    open_loop_multipliers : numpy.ndarray
        The orbit's Floquet multipliers without control.

    Raises
    ------
    ValueError
        When an argument is of the wrong kind or out of range (the message names it), the
        FMU cannot be opened, a nominal input lies outside its bounds, or the periodic
        orbit is not found.

    Notes
    -----
    No example here: the design shoots for the periodic orbit of an FMU and linearizes it
    ``samples × substeps`` times; ``tests/test_controllers_lqr.py`` shows it on
    ``TwoBarTether``.
    """

    def __init__(self, model: str, parameters: Mapping[str, float] | None = None, *,
                 nominal: Mapping[str, float], bounds: Mapping[str, Sequence[float]],
                 orbit_period: float = TWO_PI, samples: int = 128,
                 state_scales: Mapping[str, float] | float | None = None,
                 input_scales: Mapping[str, float] | float | None = None,
                 symmetry: Sequence[float] | None = None,
                 fixed_inputs: Mapping[str, float] | None = None, substeps: int = 4,
                 orbit_step: float | None = None):
        if not isinstance(model, (str, Path)) or not str(model):
            raise ValueError(f"model = {model!r} must be a model identifier or an .fmu path")
        self.model = model
        self.parameters = numbers_by_name("parameters", parameters or {})
        nominal = numbers_by_name("nominal", nominal, empty=False)
        self.inputs = list(nominal)
        self.nominal = np.array([nominal[k] for k in self.inputs])
        if not isinstance(bounds, Mapping):
            raise ValueError(f"bounds = {bounds!r} must be a mapping {{input: [low, high]}}")
        missing = set(self.inputs) - set(bounds)
        if missing:
            raise ValueError(f"bounds missing for {sorted(missing)}")
        pairs = {}
        for k in self.inputs:
            pair = bounds[k]
            if isinstance(pair, (str, bytes)) or not isinstance(pair, Sequence) or len(pair) != 2:
                raise ValueError(f"bounds[{k!r}] = {pair!r} must be [low, high]")
            pairs[k] = (number(f"bounds[{k!r}] low", pair[0], finite=False),
                        number(f"bounds[{k!r}] high", pair[1], finite=False))
        self.low = np.array([pairs[k][0] for k in self.inputs])
        self.high = np.array([pairs[k][1] for k in self.inputs])
        if np.any(self.low > self.nominal) or np.any(self.high < self.nominal):
            raise ValueError("the nominal inputs must lie within their bounds")
        self.fixed_inputs = numbers_by_name("fixed_inputs", fixed_inputs or {})
        self.orbit_period = number("orbit_period", orbit_period, positive=True)
        self.samples = count("samples", samples, maximum=100_000)
        substeps = count("substeps", substeps, maximum=64)
        orbit_step = optional_number("orbit_step", orbit_step, positive=True)
        if isinstance(state_scales, Mapping):
            numbers_by_name("state_scales", state_scales, positive=True)
        elif state_scales is not None:
            number("state_scales", state_scales, positive=True)
        if isinstance(input_scales, Mapping):
            scales = numbers_by_name("input_scales", input_scales, positive=True)
            missing = set(self.inputs) - set(scales)
            if missing:
                raise ValueError(f"input_scales missing for {sorted(missing)}")
        elif input_scales is not None:
            number("input_scales", input_scales, positive=True)
        if not np.all(np.isfinite(self.low) & np.isfinite(self.high)) and input_scales is None:
            raise ValueError("unbounded inputs need input_scales (the default is half the "
                             "bounds' width)")
        if symmetry is not None:
            symmetry = vector("symmetry", symmetry)
        self.h = self.orbit_period / self.samples
        self.period = self.h               # the sampling period (the protocol's meaning)
        try:
            fmu = open_fmu(model)
        except (OSError, FMUArchiveError) as exc:
            raise ValueError(f"model = {model!r}: {exc}") from None
        self.states = state_names(fmu)
        self._refuse_unknown_names(fmu, state_scales, input_scales)
        n, m = len(self.states), len(self.inputs)
        # the weights before any design work (a scale whose 1/scale² is no double is refused)
        scales = self._scales(fmu, state_scales)
        self.Q = np.diag([bryson_weight(f"state scale of {k!r} (state_scales or its "
                                        "nominal)", v) for k, v in zip(self.states, scales)])
        if input_scales is None:
            iscale = 0.5 * (self.high - self.low)
        elif isinstance(input_scales, Mapping):
            iscale = np.array([float(input_scales[k]) for k in self.inputs])
        else:
            iscale = np.full(m, float(input_scales))
        self.R = np.diag([bryson_weight(f"input scale of {k!r} (input_scales or half its "
                                        "bounds)", v) for k, v in zip(self.inputs, iscale)])
        u_all = {**self.fixed_inputs, **dict(zip(self.inputs, self.nominal))}
        step = orbit_step or self.h / substeps
        flow = Flow(fmu, self.parameters, u_all, fixed_step=step)
        try:
            try:
                self.orbit = periodic_orbit(flow, self.orbit_period, np.zeros(n),
                                            symmetry=symmetry)
            except (ConvergenceError, FlowError) as exc:
                raise ValueError(f"PeriodicOrbitLQR: no design, the periodic orbit was not "
                                 f"found (orbit_period = {self.orbit_period:g}, orbit_step = "
                                 f"{step:g}, nominal = {dict(zip(self.inputs, self.nominal))})"
                                 f": {exc}") from None
            # the grid points and every substep midpoint, over one period
            times = np.arange(2 * self.samples * substeps + 1) * (self.h / (2 * substeps))
            path = flow.trajectory(self.orbit.x0, times)
        finally:
            flow.close()
        self.x_orbit = path[0:-1:2 * substeps]                     # at the grid points
        lin = ModelView(fmu, {**self.parameters, **self.fixed_inputs}, inputs=self.inputs)
        try:
            Phi, Gam = np.zeros((self.samples, n, n)), np.zeros((self.samples, n, m))
            hs = self.h / substeps
            for j in range(self.samples):
                out = None
                for k in range(substeps):
                    idx = 2 * (j * substeps + k) + 1                 # substep midpoint
                    # along the orbit: no drift beyond the linear terms
                    _, A, B = lin.evaluate(times[idx], path[idx], self.nominal)
                    stepm = discretize(A, B, np.zeros(n), hs)
                    out = stepm if out is None else compose(out, stepm)
                Phi[j], Gam[j] = out[0], out[1]
        finally:
            lin.close()
        K, v, P, s, sweeps, change = periodic_lqr(Phi, Gam, self.Q, self.R)
        self.gain = PeriodicGain(K, v, P, s, 0.0, self.h, self.x_orbit,
                                 np.tile(self.nominal, (self.samples, 1)), sweeps, change,
                                 closed_loop_multipliers(Phi, Gam, K))
        self.open_loop_multipliers = self.orbit.multipliers

    def _refuse_unknown_names(self, fmu, state_scales, input_scales) -> None:
        """Every name given is one of the model's, of the kind its keyword takes: a
        ValueError naming the keyword and the close names otherwise (a typo in
        ``state_scales`` would else fall back to the nominal silently, an extra
        ``input_scales`` entry be ignored)."""
        variables = fmu.model_description.modelVariables
        kinds = {"parameters": [v.name for v in variables],
                 "nominal": [v.name for v in variables if v.causality == "input"],
                 "fixed_inputs": [v.name for v in variables if v.causality == "input"],
                 "state_scales": self.states, "input_scales": self.inputs}
        given = {"parameters": self.parameters, "nominal": self.inputs,
                 "fixed_inputs": self.fixed_inputs,
                 "state_scales": state_scales if isinstance(state_scales, Mapping) else (),
                 "input_scales": input_scales if isinstance(input_scales, Mapping) else ()}
        model = fmu.model_description.modelName
        what = {"parameters": "variable", "nominal": "input", "fixed_inputs": "input",
                "state_scales": "state", "input_scales": "controlled input"}
        for keyword, names in given.items():
            for name in names:
                if name not in kinds[keyword]:
                    raise ValueError(f"{keyword}: {model} has no {what[keyword]} {name!r}"
                                     + suggestion(name, kinds[keyword]))

    def _scales(self, fmu, state_scales) -> np.ndarray:
        out = []
        for name in self.states:
            if isinstance(state_scales, Mapping) and name in state_scales:
                out.append(float(state_scales[name]))
            elif isinstance(state_scales, (int, float)):
                out.append(float(state_scales))
            else:
                nominal = fmu.variable(name).nominal
                out.append(abs(float(nominal)) if nominal else 1.0)
        return np.array(out)

    def reset(self, t0: float) -> None:
        """Start a run (the :class:`~spintether_fmu.cosim.controller.Controller` protocol):
        nothing to reset, the law holds no state.

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units).
        """

    def step(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """The periodic LQR command ``u_nom − K_j (x − x_orbit(t_j))`` clipped to the
        bounds.

        Parameters
        ----------
        t : float
            Sample time (FMU time units; the grid point nearest to it, modulo
            ``orbit_period``, sets the gain).
        y : mapping of str to float
            Measurements, the FMU's states by name.

        Returns
        -------
        dict of str to float
            The controlled inputs (FMU input units).

        Raises
        ------
        KeyError
            When a state is not measured.
        """
        x = np.array([y[name] for name in self.states])
        u = np.clip(self.gain.control(t, x), self.low, self.high)
        return {name: float(u[k]) for k, name in enumerate(self.inputs)}

    def __repr__(self) -> str:
        return (f"PeriodicOrbitLQR({self.model}, nominal={dict(zip(self.inputs, self.nominal))}"
                f", samples={self.samples})")
