"""What the spin-axis controllers of the spinning electrodynamic tether share: the
current harmonics they command, the peak-current and slew bounds, and the plant interface
(:class:`SpinController`, the base of :class:`~spintether_fmu.controllers.lqr.SpinAxisLQR`
and :class:`~spintether_fmu.controllers.mpc.CurrentMPC`).

The tether current over a spin is ``I = I0 + I_c cos 2φ + I_s sin 2φ``: the constant part
``I0`` changes the spin rate, the second harmonics turn the spin plane (spec, spinning
tether); its peak over a spin is ``|I0| + sqrt(I_c² + I_s²)``.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Mapping, Sequence

import numpy as np

from ..checks import choice, count, name_list, number, numbers_by_name, vector

from ..cosim.stability import ModelView

__all__ = ["SPIN_INPUTS", "SPIN_STATES", "spin_plane_normal", "project_current",
           "bound_command", "peak_current", "SpinController"]

# an array argument: an array or (nested) sequences of numbers, as numpy.asarray takes
_Array = np.ndarray | Sequence

TWO_PI = 2.0 * math.pi
#: the averaged model's inputs: constant current and its cos 2φ, sin 2φ harmonics [A]
SPIN_INPUTS = ("current", "current_cos2phi", "current_sin2phi")
#: the averaged model's states: spin-plane normal and spin rate
SPIN_STATES = ("k_x", "k_y", "k_z", "spin_rate")


def spin_plane_normal(theta: float, beta: float) -> np.ndarray:
    """The unit spin-plane normal ``k_B = (sin θ sin β, −cos θ sin β, cos β)`` of the
    3-1-3 angles (the models' convention: ``θ`` the node of the spin plane, ``β`` its
    tilt from the orbit normal's reference axis).

    Parameters
    ----------
    theta : float
        First 3-1-3 angle ``θ`` [rad].
    beta : float
        Second 3-1-3 angle ``β`` [rad].

    Returns
    -------
    numpy.ndarray (3,)
        ``k_B`` in inertial coordinates (unit vector).

    Examples
    --------
    >>> import math
    >>> spin_plane_normal(0.0, math.pi / 2).round(6)
    array([ 0., -1.,  0.])
    """
    return np.array([math.sin(theta) * math.sin(beta), -math.cos(theta) * math.sin(beta),
                     math.cos(beta)])


def project_current(u: _Array, limit: float, inputs: Sequence[str] = SPIN_INPUTS
                    ) -> np.ndarray:
    """The current harmonics scaled to a peak-current bound: ``u`` times
    ``limit / peak`` when the peak current over a spin, ``|I0| + sqrt(I_c² + I_s²)``,
    exceeds ``limit`` (direction kept: the torque keeps its direction, only its size is
    cut).

    Parameters
    ----------
    u : array_like (m,)
        Harmonic amplitudes [A], in the order of ``inputs``.
    limit : float
        Largest peak current over a spin [A].
    inputs : sequence of str
        The names of the entries of ``u``, from :data:`SPIN_INPUTS`.

    Returns
    -------
    numpy.ndarray (m,)
        The bounded amplitudes [A] (a copy of ``u`` when within the bound).

    Examples
    --------
    A peak of 1 + 5 = 6 A cut to 3 A:

    >>> project_current([1.0, 3.0, 4.0], 3.0)
    array([0.5, 1.5, 2. ])
    """
    u = np.asarray(u, float)
    peak = peak_current(u, inputs)
    return u * (limit / peak) if peak > limit else u.copy()


def bound_command(u: _Array, u_prev: _Array | None, limit: float, step: float | None,
                  inputs: Sequence[str] = SPIN_INPUTS) -> np.ndarray:
    """The command sent: ``u`` scaled to the peak-current bound, then, with a slew bound
    ``step`` (largest change of each amplitude per update) and the previous amplitudes
    ``u_prev``, moved from ``u_prev`` toward it only as far as the slew bound allows. Both
    bounds then hold exactly (the segment between two points within the magnitude bound
    stays within it); when ``u_prev`` itself exceeds the magnitude bound (a limit lowered
    at run time) the magnitude bound wins.

    Parameters
    ----------
    u : array_like (m,)
        Amplitudes the control law asks for [A], in the order of ``inputs``.
    u_prev : array_like (m,) or None
        Amplitudes sent at the previous update [A]; None: no slew bound applies.
    limit : float
        Largest peak current over a spin [A] (:func:`project_current`).
    step : float or None
        Largest change of each amplitude at this update [A]; None: no slew bound.
    inputs : sequence of str
        The names of the entries of ``u``, from :data:`SPIN_INPUTS`.

    Returns
    -------
    numpy.ndarray (m,)
        The amplitudes to send [A].

    Examples
    --------
    The bounded target ``[0.5, 1.5, 2]`` reached from zero in steps of at most 0.2 A:

    >>> bound_command([1.0, 3.0, 4.0], [0.0, 0.0, 0.0], 3.0, 0.2)
    array([0.05, 0.15, 0.2 ])
    """
    c = project_current(u, limit, inputs)
    if step is None or u_prev is None:
        return c
    u_prev = np.asarray(u_prev, float)
    if peak_current(u_prev, inputs) > limit * (1 + 1e-12):
        return c
    change = float(np.max(np.abs(c - u_prev))) if len(c) else 0.0
    if change <= step:
        return c
    return u_prev + (step / change) * (c - u_prev)


def peak_current(u: Sequence[float] | np.ndarray, inputs: Sequence[str] = SPIN_INPUTS
                 ) -> float:
    """The peak current over a spin, ``|I0| + sqrt(I_c² + I_s²)``, of harmonic amplitudes
    (a harmonic not among ``inputs`` counts as zero).

    Parameters
    ----------
    u : sequence of float
        Harmonic amplitudes [A], in the order of ``inputs``.
    inputs : sequence of str
        The names of the entries of ``u``, from :data:`SPIN_INPUTS`.

    Returns
    -------
    float
        The peak current [A].

    Examples
    --------
    >>> peak_current([1.0, 3.0, 4.0])
    6.0
    >>> peak_current([-2.0], ["current"])
    2.0
    """
    names = list(inputs)
    i0 = abs(u[names.index("current")]) if "current" in names else 0.0
    c = u[names.index("current_cos2phi")] if "current_cos2phi" in names else 0.0
    s = u[names.index("current_sin2phi")] if "current_sin2phi" in names else 0.0
    return i0 + math.hypot(c, s)


class SpinController(abc.ABC):
    """What every spin-axis controller shares: the plant interface and the two rates.

    The harmonic amplitudes ``u = (I0, I_c, I_s)`` (of ``I = I0 + I_c cos 2φ + I_s sin 2φ``)
    are updated on a grid of true anomalies ``ν_j = j h``, ``h = 2π/updates_per_orbit``
    (held in between: the zero-order hold the design assumes), by :meth:`update`.

    ``plant="full"`` (``SpinningTether``): sampled ``samples_per_spin`` times per spin in τ;
    measures ``kB_x, kB_y, kB_z, spin_rate, phi`` and the true anomaly ``nu`` (a state);
    commands ``current = I0 + I_c cos 2φ' + I_s sin 2φ'`` at the mid-sample phase
    ``φ' = φ + Ω T/2`` (the hold then has no phase lag), clipped to ``±current_limit``.

    ``plant="averaged"`` (``SpinPlaneAveraged``, FMU time ν): sampled at the update grid;
    measures ``kB_x, kB_y, kB_z, spin_rate``; commands ``current, current_cos2phi,
    current_sin2phi`` = ``u`` directly.

    Parameters
    ----------
    inclination : float
        Orbit inclination ``i`` [rad], in ``[0, π]``.
    eccentricity : float
        Orbit eccentricity ``e``, in ``[0, 1)``.
    spin_rate : float
        Design spin rate ``Ω = Ω_⊥/ω_O`` (dimensionless, per unit τ; nonzero), the spin
        rate of the averaged model the design linearizes unless ``spin_rate_ref`` is given.
    normal : sequence of float, optional
        Commanded spin-plane normal (inertial, any nonzero length; normalized).
    theta_ref, beta_ref : float, optional
        The commanded normal as 3-1-3 angles [rad] (:func:`spin_plane_normal`), used when
        ``normal`` is not given.
    spin_rate_ref : float, optional
        Commanded spin rate (dimensionless, nonzero); ``spin_rate`` when omitted.
    nominal_current : float
        Constant current ``I0`` [A] held before the first update; when ``current`` is not
        among ``inputs`` it is a fixed program current added to every command.
    current_limit : float
        Largest tether current [A] (> 0): the peak-current bound of the designs and the
        clip of the full plant's command.
    inputs : sequence of str
        The controlled harmonics, from :data:`SPIN_INPUTS`.
    updates_per_orbit : int
        Control updates per orbit (1 … 4096): the update grid ``h = 2π/updates_per_orbit``
        in true anomaly.
    samples_per_spin : int
        Samples per spin of the full plant (1 … 4096).
    plant : str
        ``"full"`` (``SpinningTether``) or ``"averaged"`` (``SpinPlaneAveraged``).
    parameters : mapping of str to float, optional
        Further FMU parameters of the averaged model (``dipole_tilt`` must be 0);
        ``inclination`` and ``eccentricity`` are set from the arguments above.
    period : float, optional
        Sampling period in FMU time units (τ for the full plant, ν for the averaged);
        default one spin over ``samples_per_spin`` (full) or ``h`` (averaged).

    Attributes
    ----------
    normal : numpy.ndarray (3,)
        The commanded unit spin-plane normal.
    x_ref : numpy.ndarray (4,)
        The reference state ``(k_x, k_y, k_z, spin_rate)`` of the averaged model.
    h : float
        Update interval in true anomaly [rad].
    slew_rate_limit : float or None
        Largest change of an amplitude per rad of ν [A/rad] (set by the subclasses);
        None: no limit.
    updates : list of tuple
        ``(ν, u)`` at every update of the current run.

    Raises
    ------
    ValueError
        When an argument is out of its range or of the wrong kind (the message names it),
        no commanded normal is given, an input name is unknown, or ``dipole_tilt`` is
        nonzero.

    Notes
    -----
    An abstract base: the examples are those of its subclasses, whose designs build and
    linearize the ``SpinPlaneAveraged`` FMU.
    """

    def __init__(self, *, inclination: float, eccentricity: float, spin_rate: float,
                 normal: Sequence[float] | None = None, theta_ref: float | None = None,
                 beta_ref: float | None = None, spin_rate_ref: float | None = None,
                 nominal_current: float = 0.0, current_limit: float = 10.0,
                 inputs: Sequence[str] = SPIN_INPUTS, updates_per_orbit: int = 32,
                 samples_per_spin: int = 32, plant: str = "full",
                 parameters: Mapping[str, float] | None = None, period: float | None = None):
        choice("plant (full: SpinningTether, averaged: SpinPlaneAveraged)", plant,
               ("full", "averaged"))
        inclination = number("inclination [rad]", inclination, low=0.0, high=math.pi)
        eccentricity = number("eccentricity", eccentricity, nonnegative=True)
        if not eccentricity < 1:
            raise ValueError(f"eccentricity = {eccentricity!r} must be < 1 (a closed orbit)")
        current_limit = number("current_limit [A]", current_limit, positive=True)
        spin_rate = number("spin_rate", spin_rate)
        if not spin_rate:
            raise ValueError("spin_rate = 0: the averaged model needs a spinning tether")
        inputs = name_list("inputs", inputs)
        unknown = set(inputs) - set(SPIN_INPUTS)
        if unknown:
            raise ValueError(f"inputs {sorted(unknown)}: choose from {SPIN_INPUTS}")
        self.parameters = numbers_by_name("parameters", parameters or {})
        if self.parameters.get("dipole_tilt", 0.0):
            raise ValueError("dipole_tilt != 0 makes the field aperiodic in the orbit; the "
                             "periodic design needs the non-tilted dipole")
        self.parameters.update(inclination=inclination, eccentricity=eccentricity)
        if normal is not None:
            k = vector("normal", normal, 3)
        elif theta_ref is not None and beta_ref is not None:
            k = spin_plane_normal(number("theta_ref [rad]", theta_ref),
                                  number("beta_ref [rad]", beta_ref))
        else:
            raise ValueError("give the commanded spin-plane normal: normal = [x, y, z] or "
                             "theta_ref and beta_ref [rad]")
        if k.shape != (3,) or not np.all(np.isfinite(k)) or not np.linalg.norm(k) > 0:
            raise ValueError(f"normal = {normal!r} must be a finite nonzero 3-vector")
        self.normal = k / np.linalg.norm(k)
        self.spin_rate = spin_rate
        self.spin_rate_ref = spin_rate if spin_rate_ref is None else \
            number("spin_rate_ref", spin_rate_ref)
        if not self.spin_rate_ref:
            raise ValueError("spin_rate_ref = 0: the reference must be a spinning tether")
        self.inputs = list(inputs)
        self.current_limit = current_limit
        nominal_current = number("nominal_current [A]", nominal_current)
        self.nominal_current = nominal_current
        self.nominal = np.array([nominal_current if n == "current" else 0.0
                                 for n in self.inputs])
        if "current" not in self.inputs and nominal_current:
            self._fixed_current = nominal_current      # a program, not controlled
        else:
            self._fixed_current = 0.0
        self.updates_per_orbit = count("updates_per_orbit", updates_per_orbit, minimum=1,
                                       maximum=4096)
        self.h = TWO_PI / self.updates_per_orbit
        self.samples_per_spin = count("samples_per_spin", samples_per_spin, minimum=1,
                                      maximum=4096)
        self.plant = plant
        if period is not None:
            self.period = number("period", period, positive=True)
        elif plant == "full":
            self.period = TWO_PI / (abs(self.spin_rate_ref) * self.samples_per_spin)
        else:
            self.period = self.h
        self.x_ref = np.concatenate([self.normal, [self.spin_rate_ref]])
        self.slew_rate_limit: float | None = None
        self.updates: list[tuple[float, np.ndarray]] = []    # (ν, u) at every update
        self.reset(0.0)

    # -- the model the designs use ---------------------------------------------------------

    def averaged_model(self) -> ModelView:
        """The ``SpinPlaneAveraged`` FMU at the design spin rate, with all three harmonics
        as inputs: the model the designs linearize.

        Returns
        -------
        ModelView
            The FMU's right-hand side with the controller's parameters and
            ``spin_rate0`` = the reference spin rate (the FMU is built on first use).
        """
        p = dict(self.parameters, spin_rate0=self.x_ref[3])
        return ModelView("SpinPlaneAveraged", p, inputs=SPIN_INPUTS)

    def full_input(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """All three averaged-model inputs for the controlled amplitudes (plus a fixed
        program current when ``current`` is not controlled).

        Parameters
        ----------
        u : sequence of float
            Amplitudes of the controlled inputs [A], in the order of ``inputs``.

        Returns
        -------
        numpy.ndarray (3,)
            ``(I0, I_c, I_s)`` [A] in the order of :data:`SPIN_INPUTS`.
        """
        out = np.array([self._fixed_current, 0.0, 0.0])
        for k, name in enumerate(self.inputs):
            out[SPIN_INPUTS.index(name)] = u[k]
        return out

    # -- run time -------------------------------------------------------------------------

    def reset(self, t0: float) -> None:
        """Start a run: the nominal amplitudes are held, the first call of :meth:`step`
        updates, and the update log is cleared.

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units; not used: the update grid is fixed in
            true anomaly).
        """
        self._u = self.nominal.copy()
        self._next_nu = -math.inf
        self.updates = []

    def measured_state(self, y: Mapping[str, float]) -> np.ndarray:
        """The averaged model's state from the measurements.

        Parameters
        ----------
        y : mapping of str to float
            Measurements by the controller's names (:meth:`wiring`): ``kB_x, kB_y, kB_z``
            and ``spin_rate`` at least.

        Returns
        -------
        numpy.ndarray (4,)
            ``(k_x, k_y, k_z, spin_rate)``.

        Raises
        ------
        KeyError
            When a measurement is missing.
        """
        return np.array([y["kB_x"], y["kB_y"], y["kB_z"], y["spin_rate"]])

    @abc.abstractmethod
    def update(self, nu: float, x: np.ndarray) -> np.ndarray:
        """The harmonic amplitudes for the measured state at a true anomaly (each
        controller's own law: LQR, MPC).

        Parameters
        ----------
        nu : float
            True anomaly of the update [rad].
        x : numpy.ndarray (4,)
            Measured state ``(k_x, k_y, k_z, spin_rate)`` (:meth:`measured_state`).

        Returns
        -------
        numpy.ndarray (m,)
            Amplitudes [A] of the controlled inputs, held until the next update.
        """

    def slew_step(self, nu: float) -> float | None:
        """Largest change of an amplitude allowed at this update: the slew-rate limit
        [A per rad of ν] times the true anomaly since the last update (one update interval
        ``h`` at the first, from the input held before the run).

        Parameters
        ----------
        nu : float
            True anomaly of this update [rad].

        Returns
        -------
        float or None
            The largest change [A]; None when there is no slew-rate limit.
        """
        if self.slew_rate_limit is None:
            return None
        if not self.updates:
            return self.slew_rate_limit * self.h
        return self.slew_rate_limit * max(0.0, nu - self.updates[-1][0])

    def step(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """One sample of the controller (the :class:`~spintether_fmu.cosim.controller.Controller`
        protocol): update the amplitudes when the true anomaly reached the next update
        grid point, then command the current.

        Parameters
        ----------
        t : float
            Sample time (FMU time units: τ for the full plant, ν for the averaged one).
        y : mapping of str to float
            Measurements by the controller's names (:meth:`wiring`).

        Returns
        -------
        dict of str to float
            Full plant: ``{"current": I}`` [A], ``I0 + I_c cos 2φ' + I_s sin 2φ'`` at the
            mid-sample phase, clipped to ``±current_limit``. Averaged plant: the three
            harmonics [A].

        Raises
        ------
        KeyError
            When a measurement is missing.
        """
        nu = t if self.plant == "averaged" else y["nu"]
        if nu >= self._next_nu - 1e-9 * self.h:
            self._u = np.asarray(self.update(nu, self.measured_state(y)), float)
            self.updates.append((nu, self._u.copy()))
            j = math.floor(nu / self.h + 1e-9) + 1
            self._next_nu = j * self.h
        u = self.full_input(self._u)
        if self.plant == "averaged":
            return {"current": float(u[0]), "current_cos2phi": float(u[1]),
                    "current_sin2phi": float(u[2])}
        phase = 2.0 * (y["phi"] + 0.5 * y["spin_rate"] * self.period)
        current = u[0] + u[1] * math.cos(phase) + u[2] * math.sin(phase)
        limit = self.current_limit
        return {"current": limit if current > limit else -limit if current < -limit
                else current}

    def wiring(self, fmu: str) -> tuple[dict[str, str], dict[str, str]]:
        """How to connect the controller to its plant in the co-simulation master.

        Parameters
        ----------
        fmu : str
            The name of the plant FMU in the master.

        Returns
        -------
        measurements : dict of str to str
            The controller's measurement names -> ``"<fmu>.<variable>"``.
        commands : dict of str to str
            Its command names -> FMU inputs; the pair goes to
            :meth:`spintether_fmu.cosim.master.Master.add_controller`.
            Full plant: ``kB_x, kB_y, kB_z, spin_rate, phi, nu`` measured, ``current``
            commanded; averaged plant: the first four measured, the three harmonics
            commanded.
        """
        names = ["kB_x", "kB_y", "kB_z", "spin_rate"]
        if self.plant == "full":
            names += ["phi", "nu"]
            commands = ["current"]
        else:
            commands = list(SPIN_INPUTS)
        return ({n: f"{fmu}.{n}" for n in names}, {n: f"{fmu}.{n}" for n in commands})

    # -- what a test or report asks -------------------------------------------------------

    def update_log(self) -> dict[str, np.ndarray]:
        """The true anomaly and the amplitudes of every update of the run.

        Returns
        -------
        dict of str to numpy.ndarray
            ``"nu"`` [rad] and, per controlled input name, its amplitudes [A].
        """
        nu = np.array([t for t, _ in self.updates])
        u = np.array([a for _, a in self.updates]).reshape(len(nu), len(self.inputs))
        return {"nu": nu, **{name: u[:, k] for k, name in enumerate(self.inputs)}}

    def slew_rates(self) -> np.ndarray:
        """The largest change of any amplitude between consecutive updates, per rad of ν.

        Returns
        -------
        numpy.ndarray
            One rate [A/rad] per pair of consecutive updates (empty with fewer than two).
        """
        log = self.update_log()
        if len(log["nu"]) < 2:
            return np.zeros(0)
        u = np.column_stack([log[n] for n in self.inputs])
        dnu = np.diff(log["nu"])
        return np.max(np.abs(np.diff(u, axis=0)), axis=1) / np.maximum(dnu, 1e-12)

    def peak_currents(self) -> np.ndarray:
        """The peak current over a spin, ``|I0| + sqrt(I_c² + I_s²)``, of every update.

        Returns
        -------
        numpy.ndarray
            One peak current [A] per update (fixed program current included).
        """
        return np.array([peak_current(self.full_input(u), SPIN_INPUTS)
                         for _, u in self.updates])
