"""Orbital maneuvers of the spinning electrodynamic tether (``SpinningTetherOrbit``): the
first harmonic of the current moves the orbit, the mean and second harmonics turn the spin
plane, and all share the one peak bound ``max_φ |I(φ)| ≤ I_max`` (spec:
``orbital_maneuvering.md``).

* :class:`SpinningManeuver` — the optimal-current law ``c = ±s P⊥(B × g_q)/|P⊥(B × g_q)|``
  for an element ``q`` (deorbit/reboost: ``a``; plane change: ``i``, ``raan``), with the spin
  plane left free (``hold=None``) or held at a commanded plane by a spin-axis controller:
  ``"lqr"`` (:class:`~spintether_fmu.controllers.lqr.SpinAxisLQR`, the attitude served
  first, the thrust ``s`` the largest the bound leaves) or ``"mpc"``
  (:class:`ManeuverMPC`, the bound allocated by the QP).
* :class:`ManeuverMPC` — :class:`~spintether_fmu.controllers.mpc.CurrentMPC` with the
  thrust amplitude ``s`` as a fourth input: no mean torque (a zero column of the prediction
  model), a quadratic pull toward ``s = I_max`` in the cost, and the peak bound written
  exactly as linear constraints at sampled spin phases, ``|I0 + s cos(φ_k − ψ_j) +
  I_c cos 2φ_k + I_s sin 2φ_k| ≤ I_max`` (``ψ_j``: phase of the thrust direction in the
  spin plane at stage ``j``, predicted on the design orbit).

The attitude controllers are designed on ``SpinPlaneAveraged`` (node and perigee on
``i_I``, time = true anomaly). The dipole is axisymmetric about ``k_I``, so the plant is that
model rotated about ``k_I`` by its osculating node: the measured normal is rotated by
``−RAAN`` into the design frame, the argument of latitude (unwrapped) is the design's true
anomaly (circular orbits), and the harmonic phases, measured from the spin plane's node,
are the same in both frames.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from ..checks import (bryson_weight, choice, count, describe_value, number, numbers_by_name,
                      optional_number, vector)
from ..cosim.maneuvering import OrbitSamples, optimal_spin_plane, sample_orbit
from .lqr import SpinAxisLQR
from .mpc import LTVQP, CurrentMPC
from .spin import SPIN_INPUTS

__all__ = ["harmonic_peak", "largest_thrust", "SpinningManeuver", "ManeuverMPC",
           "MEASUREMENTS", "COMMANDS"]

TWO_PI = 2.0 * math.pi
_XYZ = "xyz"
#: what SpinningManeuver reads (its names are the FMU's output names)
MEASUREMENTS = ([f"r_{a}" for a in _XYZ] + [f"field_{a}" for a in _XYZ] + [f"kB_{a}" for a in _XYZ]
                + [f"gauss_{q}_{a}" for q in ("a", "i", "raan") for a in _XYZ]
                + ["spin_rate", "raan", "argument_of_latitude"])
#: what it commands (the FMU's current-harmonic inputs)
COMMANDS = ["current", "current_c_x", "current_c_y", "current_c_z", "current_cos2phi",
            "current_sin2phi"]


def harmonic_peak(I0: float, A: float, B: float, C: float, D: float,
                  samples: int = 96) -> float:
    """The peak over a spin of a current with first and second harmonics,
    ``max_φ |I0 + A cos φ + B sin φ + C cos 2φ + D sin 2φ|``: the best of ``samples``
    phases refined by three Newton steps on the derivative (exact to rounding).

    Parameters
    ----------
    I0 : float
        Constant part [A].
    A, B : float
        Amplitudes of ``cos φ`` and ``sin φ`` [A] (the thrust harmonic).
    C, D : float
        Amplitudes of ``cos 2φ`` and ``sin 2φ`` [A] (the attitude harmonics).
    samples : int
        Phases sampled before the Newton refinement.

    Returns
    -------
    float
        ``max_φ |I(φ)|`` [A].

    Examples
    --------
    >>> harmonic_peak(0.0, 1.0, 0.0, 0.5, 0.0)     # cos φ + cos 2φ / 2, at φ = 0
    1.5
    """
    phi = TWO_PI * np.arange(samples) / samples
    f = I0 + A * np.cos(phi) + B * np.sin(phi) + C * np.cos(2 * phi) + D * np.sin(2 * phi)
    p = float(phi[int(np.argmax(np.abs(f)))])
    for _ in range(3):
        d1 = -A * math.sin(p) + B * math.cos(p) - 2 * C * math.sin(2 * p) + 2 * D * math.cos(2 * p)
        d2 = -A * math.cos(p) - B * math.sin(p) - 4 * C * math.cos(2 * p) - 4 * D * math.sin(2 * p)
        if d2 == 0.0 or abs(d1 / d2) > TWO_PI / samples:
            break
        p -= d1 / d2
    value = abs(I0 + A * math.cos(p) + B * math.sin(p) + C * math.cos(2 * p)
                + D * math.sin(2 * p))
    return max(value, float(np.max(np.abs(f))))


def largest_thrust(I0: float, C: float, D: float, psi: float, limit: float,
                   wanted: float) -> float:
    """The largest thrust amplitude the peak bound leaves: the largest ``s ∈ [0, wanted]``
    with ``max_φ |I0 + s cos(φ − ψ) + C cos 2φ + D sin 2φ| ≤ limit`` (bisection; 0 when the
    attitude harmonics alone reach the bound; without a second harmonic the peak is
    ``|I0| + s``).

    Parameters
    ----------
    I0 : float
        Constant part of the current [A].
    C, D : float
        Amplitudes of ``cos 2φ`` and ``sin 2φ`` [A].
    psi : float
        Phase ``ψ`` of the thrust direction in the spin plane, from its node [rad].
    limit : float
        Peak-current bound ``I_max`` [A].
    wanted : float
        The thrust amplitude asked for [A] (the upper end of the search).

    Returns
    -------
    float
        ``s`` [A].

    Examples
    --------
    >>> largest_thrust(0.2, 0.0, 0.0, 0.0, 1.0, 1.0)   # |I0| + s <= 1
    0.8
    >>> round(largest_thrust(0.0, 0.5, 0.0, 0.0, 1.0, 1.0), 6)
    0.5
    """
    if C == 0.0 and D == 0.0:
        return float(min(wanted, max(0.0, limit - abs(I0))))

    def peak(s):
        return harmonic_peak(I0, s * math.cos(psi), s * math.sin(psi), C, D)

    if peak(0.0) >= limit:
        return 0.0
    if peak(wanted) <= limit:
        return float(wanted)
    lo, hi = 0.0, float(wanted)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if peak(mid) <= limit else (lo, mid)
    return lo


def _cross(a, b) -> np.ndarray:
    """a × b of two 3-vectors (numpy's cross costs microseconds of overhead per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _rotate_z(vectors: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return vectors @ R.T


def _node_frame(k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The spin plane's node e1 = k_I x k/|.| (i_I at the pole) and e2 = k x e1: the models'
    reference of the spin phase."""
    e1 = np.array([-k[1], k[0], 0.0])
    n = np.linalg.norm(e1)
    e1 = e1 / n if n > 1e-12 else np.array([1.0, 0.0, 0.0])
    return e1, _cross(k, e1)


def _thrust_direction(w: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Unit ``P⊥(k) w`` (zero when w is along k)."""
    p = w - k * (k @ w)
    n = np.linalg.norm(p)
    return p / n if n > 1e-300 else np.zeros(3)


class _DesignOrbit:
    """``w = B × g_q`` along the design orbit (node on ``i_I``) as a function of the
    argument of latitude, from :func:`~spintether_fmu.cosim.maneuvering.sample_orbit`."""

    def __init__(self, orbit: OrbitSamples, element: str):
        h = orbit.orbit_normal[0]
        node = np.array([-h[1], h[0], 0.0])
        node = node / np.linalg.norm(node) if np.linalg.norm(node) > 1e-12 else \
            np.array([1.0, 0.0, 0.0])
        u = orbit.zenith
        lat = np.unwrap(np.arctan2(u @ np.cross(h, node), u @ node))
        order = np.argsort(lat % TWO_PI)
        self.lat = (lat % TWO_PI)[order]
        self.w = np.cross(orbit.field, orbit.gauss(element))[order]

    def __call__(self, nu: float) -> np.ndarray:
        x = nu % TWO_PI
        lat = np.r_[self.lat[-1] - TWO_PI, self.lat, self.lat[0] + TWO_PI]
        w = np.vstack([self.w[-1:], self.w, self.w[:1]])
        return np.array([np.interp(x, lat, w[:, j]) for j in range(3)])


class ManeuverMPC(CurrentMPC):
    """:class:`~spintether_fmu.controllers.mpc.CurrentMPC` that also plans the thrust
    amplitude ``s`` and allocates the peak bound between it and the attitude harmonics
    (module docstring). The inputs are the controlled harmonics followed by ``s``; all
    three harmonics of :data:`~spintether_fmu.controllers.spin.SPIN_INPUTS` must be among
    ``inputs``.

    Parameters
    ----------
    thrust_orbit : callable
        ``ν ↦ w = B × g_q`` on the design orbit (inertial, design frame; the unit of ``w``
        does not matter, only its direction).
    thrust_sign : {+1, -1}
        Raise or lower the element.
    thrust_scale : float, optional
        Bryson scale [A] of the pull ``(s − I_max)²/thrust_scale²`` toward full thrust
        (default the current limit).
    phases : int
        Spin phases at which the peak bound is imposed (2 rows each; 3 … 720).
    **options
        The keywords of :class:`~spintether_fmu.controllers.mpc.CurrentMPC` (and so of
        :class:`~spintether_fmu.controllers.spin.SpinController`).

    Raises
    ------
    TypeError
        When ``thrust_orbit`` is not callable.
    ValueError
        When ``thrust_sign`` is 0 or another argument is out of range (the message names
        it), or the attitude design fails.

    Notes
    -----
    No example here: the design builds and linearizes the ``SpinPlaneAveraged`` FMU;
    :class:`SpinningManeuver` with ``hold="mpc"`` builds one (``tests/test_orbit_maneuvering.py``).
    """

    def __init__(self, *, thrust_orbit: Callable[[float], np.ndarray], thrust_sign: float = -1.0,
                 thrust_scale: float | None = None, phases: int = 12, **options):
        if not callable(thrust_orbit):
            raise TypeError(f"thrust_orbit = {describe_value(thrust_orbit)} must be a callable "
                            "nu -> B x g_q")
        thrust_sign = number("thrust_sign", thrust_sign)
        if thrust_sign == 0:
            raise ValueError("thrust_sign = 0: use +1 (raise the element) or -1 (lower it)")
        phases = count("phases", phases, minimum=3, maximum=720)
        thrust_scale = optional_number("thrust_scale [A]", thrust_scale, positive=True)
        super().__init__(**options)
        self.thrust_orbit = thrust_orbit
        self.thrust_sign = 1.0 if thrust_sign > 0 else -1.0
        self.phases = TWO_PI * np.arange(phases) / phases
        ts = self.current_limit if thrust_scale is None else thrust_scale
        m = len(self.inputs) + 1
        R = np.zeros((m, m))
        R[:-1, :-1] = self.R
        R[-1, -1] = bryson_weight("thrust_scale [A]" if thrust_scale is not None else
                                  "current_limit [A] (the default thrust_scale)", ts)
        self.R4 = R
        self.u_ref = np.r_[self.nominal, self.current_limit]
        G = np.zeros((2 * len(self.phases), m))
        g = np.full(len(G), self.current_limit)
        self.qp = LTVQP(4, m, self.horizon, self.Q, R, G, g, None,
                        x_scale=self.qp.x_scale, u_scale=self.current_limit,
                        **self.qp_settings({"eps_abs": 1e-4, "eps_rel": 1e-4}))
        self._context = None
        lqr_command = self.lqr.lqr_command     # the fallback commands no thrust
        self.lqr.lqr_command = lambda nu, x: np.r_[lqr_command(nu, x), 0.0]

    def reset(self, t0: float) -> None:
        """Start a run: as :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.reset`, with
        no thrust held before the first update.

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units; not used).
        """
        super().reset(t0)
        self._u = np.r_[self.nominal, 0.0]

    def full_input(self, u: Sequence[float] | np.ndarray) -> np.ndarray:
        """The averaged model's three inputs for the planned inputs (the thrust ``s``
        dropped: it has no mean torque).

        Parameters
        ----------
        u : sequence of float
            Controlled harmonics then ``s`` [A] (or the harmonics alone).

        Returns
        -------
        numpy.ndarray (3,)
            ``(I0, I_c, I_s)`` [A].
        """
        return super().full_input(np.asarray(u)[: len(self.inputs)])

    def thrust_phase(self, nu: float, k: np.ndarray) -> float:
        """The phase ψ of the thrust direction ``±P⊥w`` in the spin plane of ``k``, from
        the plane's node.

        Parameters
        ----------
        nu : float
            True anomaly on the design orbit [rad] (where ``w`` is taken).
        k : numpy.ndarray (3,)
            Unit spin-plane normal (design frame).

        Returns
        -------
        float
            ψ in ``(−π, π]`` [rad].
        """
        d = self.thrust_sign * _thrust_direction(self.thrust_orbit(nu), k)
        e1, e2 = _node_frame(k)
        return math.atan2(d @ e2, d @ e1)

    def prediction_model(self, nu: float, x_bar: np.ndarray, u_bar: np.ndarray
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.prediction_model`, with a
        zero column for ``s`` (no mean torque); the trajectory is kept for
        :meth:`polygons`.

        Parameters
        ----------
        nu, x_bar
            As in :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.prediction_model`.
        u_bar : numpy.ndarray (N, m+1)
            Planned harmonics and thrust [A].

        Returns
        -------
        Phi : numpy.ndarray (N, 4, 4)
        Gam : numpy.ndarray (N, 4, m+1)
        d : numpy.ndarray (N, 4)
        """
        Phi, Gam, d = super().prediction_model(nu, x_bar, np.asarray(u_bar)[:, :-1])
        self._context = (nu, np.asarray(x_bar))
        return Phi, np.concatenate([Gam, np.zeros((len(Gam), 4, 1))], axis=2), d

    def polygons(self, u_bar: np.ndarray) -> np.ndarray:
        """The exact peak bound at the sampled spin phases, stage by stage:
        ``±(I0 + s cos(φ_k − ψ_j) + I_c cos 2φ_k + I_s sin 2φ_k) ≤ I_max``, with ``ψ_j``
        from the trajectory of the last :meth:`prediction_model`.

        Parameters
        ----------
        u_bar : numpy.ndarray (N, m+1)
            Planned inputs (not used: the rows depend on the predicted attitude only).

        Returns
        -------
        numpy.ndarray (N, 2 phases, m+1)
            The constraint rows per stage (bound ``I_max``).
        """
        nu, x_bar = self._context
        ic, js = self.inputs.index("current_cos2phi"), self.inputs.index("current_sin2phi")
        i0 = self.inputs.index("current")
        out = np.zeros((self.horizon, 2 * len(self.phases), len(self.inputs) + 1))
        for j in range(self.horizon):
            k = 0.5 * (x_bar[j, :3] + x_bar[j + 1, :3])
            k /= np.linalg.norm(k)
            psi = self.thrust_phase(nu + (j + 0.5) * self.h, k)
            row = np.zeros((len(self.phases), len(self.inputs) + 1))
            row[:, i0] = 1.0
            row[:, ic] = np.cos(2 * self.phases)
            row[:, js] = np.sin(2 * self.phases)
            row[:, -1] = np.cos(self.phases - psi)
            out[j] = np.vstack([row, -row])
        return out

    def plan(self, nu: float, x0: np.ndarray, u_prev: np.ndarray, iterations: int = 1,
             first_slew: Sequence[float] | np.ndarray | None = None):
        """As :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.plan`, with full thrust
        ``s = I_max`` as the input reference of the QP.

        Parameters
        ----------
        nu, x0, iterations, first_slew
            As in :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.plan` (``x0`` in the design frame).
        u_prev : numpy.ndarray (m+1,)
            Harmonics and thrust applied now [A].

        Returns
        -------
        QPSolution
            The last solve (:class:`~spintether_fmu.controllers.mpc.QPSolution`).
        """
        nominal = self.nominal
        self.nominal = self.u_ref          # the QP's input reference: full thrust
        try:
            return super().plan(nu, x0, u_prev, iterations, first_slew)
        finally:
            self.nominal = nominal

    def _bounded(self, nu: float, u) -> np.ndarray:
        """The attitude harmonics as planned (clipped to the bound alone), the thrust cut to
        what the bound leaves at this phase of the thrust direction."""
        u = np.array(u, float)
        if len(u) == len(self.inputs):                      # the LQR fallback: no thrust
            u = np.r_[u, 0.0]
        names = self.inputs
        I0, C, D = (u[names.index(n)] for n in SPIN_INPUTS)
        att = harmonic_peak(I0, 0.0, 0.0, C, D)
        if att > self.current_limit:
            u[:-1] *= self.current_limit / att
            I0, C, D = (u[names.index(n)] for n in SPIN_INPUTS)
        psi = self.thrust_phase(nu, self._measured_k)
        u[-1] = largest_thrust(I0, C, D, psi, self.current_limit, max(0.0, u[-1]))
        return u

    def update(self, nu: float, x: np.ndarray) -> np.ndarray:
        """The inputs sent at an update: as
        :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.update`, then the attitude
        harmonics clipped to the bound alone and the thrust cut to what the bound leaves
        (:func:`largest_thrust`) at the measured plane.

        Parameters
        ----------
        nu, x
            As in :meth:`~spintether_fmu.controllers.mpc.CurrentMPC.update` (``x`` in the design frame).

        Returns
        -------
        numpy.ndarray (m+1,)
            Controlled harmonics and ``s`` [A].
        """
        self._measured_k = np.asarray(x[:3], float) / np.linalg.norm(x[:3])
        return super().update(nu, x)


class SpinningManeuver:
    """Optimal-current maneuver of ``SpinningTetherOrbit`` (module docstring).

    Parameters
    ----------
    element : "a", "i" or "raan"
        The element to change.
    sign : {-1, +1}
        Lower (deorbit, ``a``) or raise it.
    current_limit : float
        Peak-current bound ``I_max`` [A] shared by all harmonics.
    hold : None, "lqr" or "mpc"
        Spin plane left free, or held at ``normal`` by that attitude controller.
    normal : "optimal", "neutral" or 3-vector, optional
        The target spin plane (held, or where a free plane is meant to start), normal in the
        design frame (node of the initial orbit on ``i_I``): ``"optimal"`` = ``k*`` of
        :func:`~spintether_fmu.cosim.maneuvering.optimal_spin_plane` on the design orbit,
        ``"neutral"`` = the best plane containing the orbit normal
        (:func:`~spintether_fmu.cosim.maneuvering.neutral_spin_plane`).
    orbit : dict
        ``SpinningTetherOrbit`` parameters of the maneuver (the design orbit: its RAAN is
        taken as 0; circular orbits).
    spin_rate : float
        Design spin rate Ω of the attitude controller.
    period : float
        Sampling period [τ] of the thrust law (default 2π/128).
    attitude_share : float
        With ``hold="lqr"``: the fraction of ``I_max`` the LQR may use (its saturation
        bound); the thrust takes what the peak bound leaves. (The MPC allocates itself.)
    attitude : dict
        Further options of the attitude controller (weights, horizon, updates per orbit).
    samples : int
        Samples of the design orbit (:func:`~spintether_fmu.cosim.maneuvering.sample_orbit`,
        at least 16).

    Attributes
    ----------
    log : list of dict
        Per sample: τ, the thrust ``s`` sent, the planned one, the peak current, and three
        rates of the element [unit/s] on the actual trajectory: the law's own
        ``s (L/2m)|k_B × w|``, the optimal plane's ``I_max (L/2m)|k* × w|`` and the hanging
        tether's ``I_max (L/m)|(u_r × B)·g_q|``.
    optimum : SpinPlaneOptimum
        The optimal spin plane of the design orbit
        (:func:`~spintether_fmu.cosim.maneuvering.optimal_spin_plane`, a
        :class:`~spintether_fmu.cosim.maneuvering.SpinPlaneOptimum`).
    attitude : SpinAxisLQR or ManeuverMPC or None
        The attitude controller (None with a free plane).

    Raises
    ------
    ValueError
        When an argument is out of range or not one of its options (the message names
        it), ``sign``, ``spin_rate`` or ``normal`` is zero, or the design orbit or the
        attitude design fails.
    TypeError
        When ``attitude`` is not a mapping.

    Notes
    -----
    No example here: the design runs ``SpinningTetherOrbit`` over one orbit (and, with a
    held plane, designs on ``SpinPlaneAveraged``), seconds on a first build;
    ``tests/test_orbit_maneuvering.py`` and ``spintether maneuver`` use it.
    """

    def __init__(self, *, element: str = "a", sign: float = -1.0, current_limit: float = 1.0,
                 hold: str | None = None, normal: str | Sequence[float] = "optimal",
                 orbit: Mapping[str, float] | None = None, spin_rate: float = 20.0,
                 period: float = TWO_PI / 128, attitude_share: float = 0.3,
                 attitude: Mapping | None = None, samples: int = 360):
        if hold is not None:
            choice("hold (None: free spin plane)", hold, ("none", "lqr", "mpc"))
        element = choice("element", element, ("a", "i", "raan"))
        sign = number("sign", sign)
        if sign == 0:
            raise ValueError("sign = 0: use +1 (raise the element) or -1 (lower it)")
        self.current_limit = number("current_limit [A]", current_limit, positive=True)
        self.period = number("period [tau]", period, positive=True)
        spin_rate = number("spin_rate", spin_rate)
        if spin_rate == 0:
            raise ValueError("spin_rate = 0: the attitude controller needs a spinning tether")
        attitude_share = number("attitude_share", attitude_share, positive=True, high=1.0)
        samples = count("samples", samples, minimum=8, maximum=100_000)
        if orbit is not None:
            numbers_by_name("orbit", orbit)
        if attitude is not None and not isinstance(attitude, Mapping):
            raise TypeError(f"attitude = {describe_value(attitude)} must be a mapping of "
                            "options of the attitude controller")
        if not isinstance(normal, str):
            normal = vector("normal", normal, 3)
            if not np.linalg.norm(normal) > 0:
                raise ValueError("normal = [0, 0, 0]: the spin-plane normal must be nonzero")
        else:
            choice("normal (or a 3-vector)", normal, ("optimal", "neutral"))
        self.element, self.sign = element, (1.0 if sign > 0 else -1.0)
        self.orbit_parameters = dict(orbit or {})
        design = dict(self.orbit_parameters, raan0=0.0)
        samples_ = sample_orbit(design, samples)
        self.optimum = optimal_spin_plane(samples_, element, self.current_limit)
        self._force_per_ampere = samples_.length / samples_.mass     # L/m [m/kg]
        self._seconds_per_tau = samples_.period / TWO_PI
        if isinstance(normal, str):
            self.normal = (self.optimum.normal if normal == "optimal"
                           else self.optimum.neutral_normal).copy()
        else:
            self.normal = np.asarray(normal, float) / np.linalg.norm(normal)
        self.hold = None if hold in (None, "none") else hold
        self.attitude = None
        if self.hold is not None:
            opts = dict(inclination=design.get("inclination0", math.radians(60.0)),
                        eccentricity=0.0, spin_rate=float(spin_rate), normal=self.normal,
                        current_limit=self.current_limit, plant="averaged",
                        parameters={k: design[k] for k in ("mass_S", "mass_B", "mass_tether",
                                                           "current_gradient",
                                                           "dipole_moment") if k in design})
            opts.update(attitude or {})
            if self.hold == "lqr":
                opts["current_limit"] = attitude_share * self.current_limit
                self.attitude = SpinAxisLQR(**opts)
            else:
                self.attitude = ManeuverMPC(thrust_orbit=_DesignOrbit(samples_, element),
                                            thrust_sign=self.sign, **opts)
        self.reset(0.0)

    def reset(self, t0: float) -> None:
        """Start a run: the log and the unwrapped latitude are cleared, and the attitude
        controller is reset.

        Parameters
        ----------
        t0 : float
            Start time of the run [τ].
        """
        self._nu = None
        self.log: list[dict] = []
        if self.attitude is not None:
            self.attitude.reset(t0)

    def _latitude(self, u: float) -> float:
        """The measured argument of latitude, unwrapped (the design's accumulated ν)."""
        if self._nu is None:
            self._nu = u
        else:
            self._nu += (u - self._nu + math.pi) % TWO_PI - math.pi
        return self._nu

    def step(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        """One sample of the law: the attitude harmonics (of the attitude controller, in
        the design frame), then the largest thrust along ``±P⊥(B × g_q)`` the peak bound
        leaves; the sample is appended to ``log``.

        Parameters
        ----------
        t : float
            Sample time [τ].
        y : mapping of str to float
            The FMU outputs of :data:`MEASUREMENTS`.

        Returns
        -------
        dict of str to float
            The inputs of :data:`COMMANDS` [A] (the thrust as ``current_c_x/y/z``, the
            first harmonic's inertial vector).

        Raises
        ------
        KeyError
            When a measurement is missing.
        """
        B = np.array([y[f"field_{a}"] for a in _XYZ])
        g = np.array([y[f"gauss_{self.element}_{a}"] for a in _XYZ])
        k = np.array([y[f"kB_{a}"] for a in _XYZ])
        w = _cross(B, g)
        d = self.sign * _thrust_direction(w, k)
        I0 = C = D = 0.0
        wanted = self.current_limit
        if self.attitude is not None:
            nu = self._latitude(y["argument_of_latitude"])
            kd = _rotate_z(k, -y["raan"])
            out = self.attitude.step(nu, {"kB_x": kd[0], "kB_y": kd[1], "kB_z": kd[2],
                                          "spin_rate": y["spin_rate"]})
            I0, C, D = out["current"], out["current_cos2phi"], out["current_sin2phi"]
            if isinstance(self.attitude, ManeuverMPC):
                wanted = float(self.attitude._u[-1])
        e1, e2 = _node_frame(k)
        psi = math.atan2(d @ e2, d @ e1)
        s = largest_thrust(I0, C, D, psi, self.current_limit, wanted)
        c = s * d
        u = np.array([y[f"r_{a}"] for a in _XYZ])
        u /= np.linalg.norm(u)
        k_opt = _rotate_z(self.optimum.normal, y["raan"])    # k* of the design frame
        half = 0.5 * self._force_per_ampere
        self.log.append(dict(
            tau=t, thrust=s, planned=wanted,
            peak=(abs(I0) + s if C == 0.0 and D == 0.0 else
                  harmonic_peak(I0, s * math.cos(psi), s * math.sin(psi), C, D)),
            rate=self.sign * s * half * math.sqrt(max(0.0, w @ w - (k @ w) ** 2)),
            rate_optimal=self.sign * self.current_limit * half * math.sqrt(
                max(0.0, w @ w - (k_opt @ w) ** 2)),
            rate_hanging=self.sign * self.current_limit * 2 * half * abs(_cross(u, B) @ g)))
        return {"current": I0, "current_c_x": float(c[0]), "current_c_y": float(c[1]),
                "current_c_z": float(c[2]), "current_cos2phi": C, "current_sin2phi": D}

    def wiring(self, fmu: str) -> tuple[dict[str, str], dict[str, str]]:
        """How to connect the law to its ``SpinningTetherOrbit`` in the master.

        Parameters
        ----------
        fmu : str
            The name of the FMU in the master.

        Returns
        -------
        measurements : dict of str to str
            :data:`MEASUREMENTS` -> ``"<fmu>.<name>"``.
        commands : dict of str to str
            :data:`COMMANDS` -> ``"<fmu>.<name>"``; the pair goes to
            :meth:`spintether_fmu.cosim.master.Master.add_controller`.
        """
        return ({n: f"{fmu}.{n}" for n in MEASUREMENTS}, {n: f"{fmu}.{n}" for n in COMMANDS})

    def thrust_use(self) -> dict[str, float]:
        """The mean thrust amplitude and the largest peak current of the run, as fractions
        of ``I_max``.

        Returns
        -------
        dict of str to float
            ``"mean_thrust"`` and ``"max_peak"`` (NaN before the first sample).
        """
        s = np.array([e["thrust"] for e in self.log])
        p = np.array([e["peak"] for e in self.log])
        return {"mean_thrust": float(s.mean() / self.current_limit) if len(s) else math.nan,
                "max_peak": float(p.max() / self.current_limit) if len(p) else math.nan}

    def predicted_changes(self) -> dict[str, float]:
        """The element's change over the run predicted on the actual trajectory (the rates of
        ``log`` integrated over the samples): ``"law"`` (the law with the measured spin
        plane), ``"optimal"`` (the plane held at ``k*``), ``"hanging"`` (the hanging tether
        at the same peak current).

        Returns
        -------
        dict of str to float
            The three changes [m for ``a``, rad for ``i`` and ``raan``] (0 before the
            first sample).
        """
        dt = self.period * self._seconds_per_tau
        return {key: float(sum(e[name] for e in self.log) * dt)
                for key, name in (("law", "rate"), ("optimal", "rate_optimal"),
                                  ("hanging", "rate_hanging"))}

    def __repr__(self) -> str:
        return (f"SpinningManeuver(element={self.element!r}, sign={self.sign:+.0f}, "
                f"hold={self.hold!r}, current_limit={self.current_limit})")
