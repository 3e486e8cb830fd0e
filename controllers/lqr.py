"""Linear-quadratic regulators designed on the FMUs' own linearizations.

Everything here linearizes an FMU through its directional derivatives
(``fmi2GetDirectionalDerivative``, exact in our FMUs): no model equation is written again.

* :func:`lqr_gain` — the continuous-time gain of ``control.lqr`` (a frozen-time design).
* :func:`discretize` — exact zero-order-hold discretization of ``x' = A x + B u + c``.
* :func:`periodic_lqr` — the periodic discrete Riccati recursion (affine model, so a known
  periodic drift is rejected by a periodic feed-forward), iterated to its periodic
  steady state; with constant matrices it is ``control.dlqr``.
* :class:`FMULinearization` — ``f``, ``∂f/∂x``, ``∂f/∂u`` of an FMU and the discrete affine
  model over one sample, frozen at the sample's midpoint.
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

import abc
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

__all__ = ["lqr_gain", "discretize", "compose", "PeriodicGain", "periodic_lqr",
           "FMULinearization", "project_current", "bound_command", "SpinController",
           "SpinAxisLQR", "PeriodicOrbitLQR", "spin_plane_normal", "SPIN_INPUTS"]

TWO_PI = 2.0 * math.pi
#: the averaged model's inputs: constant current and its cos 2φ, sin 2φ harmonics [A]
SPIN_INPUTS = ("current", "current_cos2phi", "current_sin2phi")
#: the averaged model's states: spin-plane normal and spin rate
SPIN_STATES = ("k_x", "k_y", "k_z", "spin_rate")


# ---- linear algebra ---------------------------------------------------------------------

def lqr_gain(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time LQR ``u = -K x`` for ``x' = A x + B u``, cost ``∫ x'Qx + u'Ru``:
    ``(K, X)`` from ``control.lqr`` (``X`` the stabilizing solution of the CARE)."""
    import control

    K, X, _ = control.lqr(np.asarray(A, float), np.asarray(B, float), np.asarray(Q, float),
                          np.asarray(R, float))
    return np.asarray(K), np.asarray(X)


def discretize(A, B, c, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization of ``x' = A x + B u + c`` (frozen) over ``h``:
    ``x(h) = Φ x(0) + Γ u + d``."""
    A, B, c = np.asarray(A, float), np.asarray(B, float), np.asarray(c, float)
    n, m = B.shape
    M = np.zeros((n + m + 1, n + m + 1))
    M[:n, :n], M[:n, n:n + m], M[:n, -1] = A, B, c
    E = scipy.linalg.expm(M * h)
    return E[:n, :n], E[:n, n:n + m], E[:n, -1]


def compose(first, second):
    """The affine map ``second ∘ first`` of two ``(Φ, Γ, d)`` with the same held input."""
    P1, G1, d1 = first
    P2, G2, d2 = second
    return P2 @ P1, P2 @ G1 + G2, P2 @ d1 + d2


@dataclass
class PeriodicGain:
    """Periodic LQR ``u_j = u_ref_j - K_j (x - x_ref_j) - v_j`` on a grid ``t0 + j h``
    (``j`` taken modulo ``N``), with the cost-to-go ``V_j(δx) = δx'P_j δx + 2 s_j'δx``."""

    K: np.ndarray            # (N, m, n)
    v: np.ndarray            # (N, m)
    P: np.ndarray            # (N, n, n)
    s: np.ndarray            # (N, n)
    t0: float
    h: float
    x_ref: np.ndarray        # (N, n)
    u_ref: np.ndarray        # (N, m)
    sweeps: int
    change: float            # relative change of P over the last sweep
    closed_loop_multipliers: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def N(self) -> int:
        return len(self.K)

    def index(self, t: float) -> int:
        """The grid point nearest to ``t`` (modulo the period)."""
        return int(math.floor((t - self.t0) / self.h + 0.5)) % self.N

    def control(self, t: float, x) -> np.ndarray:
        j = self.index(t)
        return self.u_ref[j] - self.K[j] @ (np.asarray(x, float) - self.x_ref[j]) - self.v[j]

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.closed_loop_multipliers) < 1.0))


def periodic_lqr(Phi, Gam, Q, R, d=None, *, tol: float = 1e-10, max_sweeps: int = 500
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int, float]:
    """The periodic discrete LQR of ``δx_{j+1} = Φ_j δx_j + Γ_j δu_j + d_j`` (period ``N``),
    cost ``Σ δx'Qδx + δu'Rδu``.

    The Riccati recursion ``P_j = Q + Φ'P_{j+1}(Φ - ΓK_j)``,
    ``K_j = (R + Γ'P_{j+1}Γ)⁻¹Γ'P_{j+1}Φ`` and its affine part
    ``s_j = (Φ - ΓK_j)'(P_{j+1}d_j + s_{j+1})``,
    ``v_j = (R + Γ'P_{j+1}Γ)⁻¹Γ'(P_{j+1}d_j + s_{j+1})``
    run backward over whole periods from ``P = Q, s = 0`` until ``P`` and ``s`` repeat (the
    periodic solution; it exists when the periodic system is stabilizable and detectable).

    Returns ``K (N,m,n), v (N,m), P (N,n,n), s (N,n), sweeps, change``.
    """
    Phi, Gam = np.asarray(Phi, float), np.asarray(Gam, float)
    N, n, m = Gam.shape
    d = np.zeros((N, n)) if d is None else np.asarray(d, float)
    Q, R = np.asarray(Q, float), np.asarray(R, float)
    K, v = np.zeros((N, m, n)), np.zeros((N, m))
    Ps, ss = np.zeros((N, n, n)), np.zeros((N, n))
    P, s = Q.copy(), np.zeros(n)
    change = math.inf
    for sweep in range(1, max_sweeps + 1):
        P_start, s_start = P.copy(), s.copy()
        for j in range(N - 1, -1, -1):
            F, G = Phi[j], Gam[j]
            PG = P @ G
            S = R + G.T @ PG
            rhs = np.column_stack([PG.T @ F, G.T @ (P @ d[j] + s)])
            sol = np.linalg.solve(S, rhs)
            K[j], v[j] = sol[:, :n], sol[:, n]
            Fc = F - G @ K[j]
            s = Fc.T @ (P @ d[j] + s)
            P = Q + F.T @ P @ Fc
            P = 0.5 * (P + P.T)
            Ps[j], ss[j] = P, s
        scale = max(1.0, float(np.max(np.abs(P))))
        change = max(float(np.max(np.abs(P - P_start))) / scale,
                     float(np.max(np.abs(s - s_start))) / max(scale, float(np.max(np.abs(s)))))
        if change < tol:
            break
    return K, v, Ps, ss, sweep, change


def _closed_loop_monodromy(Phi, Gam, K) -> np.ndarray:
    n = Phi.shape[1]
    M = np.eye(n)
    for F, G, k in zip(Phi, Gam, K):
        M = (F - G @ k) @ M
    return np.linalg.eigvals(M)


# ---- the FMU's linearization ------------------------------------------------------------

class FMULinearization:
    """Right-hand side and exact Jacobians of an FMU (one Model Exchange instance), and its
    discrete affine model over a sample.

    Parameters
    ----------
    fmu : model identifier, ``.fmu`` path or ExtractedFMU
    parameters : dict
        Parameters (and start values) of the instance.
    inputs : names
        The inputs ``u`` (columns of ``B``).
    """

    def __init__(self, fmu, parameters: Mapping[str, float] | None = None,
                 inputs: Sequence[str] = (), start_time: float = 0.0):
        from ..cosim.stability import ModelView

        self.view = ModelView(fmu, parameters, start_time=start_time)
        self.states = list(self.view.states)
        self.derivatives = list(self.view.derivatives)
        self.inputs = list(inputs)
        self.n, self.m = len(self.states), len(self.inputs)
        self.evaluations = 0

    def initial_state(self) -> np.ndarray:
        return self.view.inst.states()

    def evaluate(self, t: float, x, u) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``f(t, x, u)``, ``∂f/∂x``, ``∂f/∂u`` (directional derivatives)."""
        self.view.set(t, np.asarray(x, float), dict(zip(self.inputs, map(float, u))))
        inst = self.view.inst
        f = inst.derivatives()
        A = inst.jacobian(self.derivatives, self.states)
        B = inst.jacobian(self.derivatives, self.inputs) if self.m else np.zeros((self.n, 0))
        self.evaluations += 1
        return f, A, B

    def affine(self, t: float, h: float, x_ref, u_ref, substeps: int = 1):
        """``x(t + h) ≈ Φ x(t) + Γ u + d`` (absolute coordinates) with ``u`` held: the model
        linearized at the state ``x_ref`` and input ``u_ref`` at the midpoint time of each of
        ``substeps`` equal substeps, each discretized exactly, composed."""
        hs = h / substeps
        xm = np.asarray(x_ref, float)
        out = None
        for k in range(substeps):
            tm = t + (k + 0.5) * hs
            f, A, B = self.evaluate(tm, xm, u_ref)
            step = discretize(A, B, f - A @ xm - B @ np.asarray(u_ref, float), hs)
            out = step if out is None else compose(out, step)
        return out

    def close(self) -> None:
        self.view.close()


# ---- the spinning tether ----------------------------------------------------------------

def spin_plane_normal(theta: float, beta: float) -> np.ndarray:
    """``k_B = (sin θ sin β, −cos θ sin β, cos β)`` of the 3-1-3 angles (the models'
    convention)."""
    return np.array([math.sin(theta) * math.sin(beta), -math.cos(theta) * math.sin(beta),
                     math.cos(beta)])


def project_current(u, limit: float, inputs: Sequence[str] = SPIN_INPUTS) -> np.ndarray:
    """Scale the harmonic amplitudes ``u`` (of ``inputs``) so that the peak current over a
    spin, ``|I0| + sqrt(I_c² + I_s²)``, is at most ``limit`` (direction kept: the torque
    keeps its direction, only its size is cut)."""
    u = np.asarray(u, float)
    peak = _peak_current(u, inputs)
    return u * (limit / peak) if peak > limit else u.copy()


def bound_command(u, u_prev, limit: float, step: float | None,
                  inputs: Sequence[str] = SPIN_INPUTS) -> np.ndarray:
    """The command sent: ``u`` scaled to the peak-current bound, then, with a slew bound
    ``step`` (largest change of each amplitude per update) and the previous amplitudes
    ``u_prev``, moved from ``u_prev`` toward it only as far as the slew bound allows. Both
    bounds then hold exactly (the segment between two points within the magnitude bound
    stays within it); when ``u_prev`` itself exceeds the magnitude bound (a limit lowered
    at run time) the magnitude bound wins."""
    c = project_current(u, limit, inputs)
    if step is None or u_prev is None:
        return c
    u_prev = np.asarray(u_prev, float)
    if _peak_current(u_prev, inputs) > limit * (1 + 1e-12):
        return c
    change = float(np.max(np.abs(c - u_prev))) if len(c) else 0.0
    if change <= step:
        return c
    return u_prev + (step / change) * (c - u_prev)


def _peak_current(u, inputs) -> float:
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
    """

    def __init__(self, *, inclination: float, eccentricity: float, spin_rate: float,
                 normal: Sequence[float] | None = None, theta_ref: float | None = None,
                 beta_ref: float | None = None, spin_rate_ref: float | None = None,
                 nominal_current: float = 0.0, current_limit: float = 10.0,
                 inputs: Sequence[str] = SPIN_INPUTS, updates_per_orbit: int = 32,
                 samples_per_spin: int = 32, plant: str = "full",
                 parameters: Mapping[str, float] | None = None, period: float | None = None):
        if plant not in ("full", "averaged"):
            raise ValueError(f"plant = {plant!r}: use 'full' (SpinningTether) or 'averaged' "
                             "(SpinPlaneAveraged)")
        if not current_limit > 0:
            raise ValueError(f"current_limit = {current_limit!r} A must be > 0")
        if not spin_rate:
            raise ValueError("spin_rate = 0: the averaged model needs a spinning tether")
        unknown = set(inputs) - set(SPIN_INPUTS)
        if unknown or not inputs:
            raise ValueError(f"inputs {sorted(unknown) or '[]'}: choose from {SPIN_INPUTS}")
        self.parameters = dict(parameters or {})
        if self.parameters.get("dipole_tilt", 0.0):
            raise ValueError("dipole_tilt != 0 makes the field aperiodic in the orbit; the "
                             "periodic design needs the non-tilted dipole")
        self.parameters.update(inclination=float(inclination),
                               eccentricity=float(eccentricity))
        if normal is not None:
            k = np.asarray(normal, float)
        elif theta_ref is not None and beta_ref is not None:
            k = spin_plane_normal(theta_ref, beta_ref)
        else:
            raise ValueError("give the commanded spin-plane normal: normal = [x, y, z] or "
                             "theta_ref and beta_ref [rad]")
        if k.shape != (3,) or not np.linalg.norm(k) > 0:
            raise ValueError(f"normal = {normal!r} must be a nonzero 3-vector")
        self.normal = k / np.linalg.norm(k)
        self.spin_rate = float(spin_rate)
        self.spin_rate_ref = float(spin_rate if spin_rate_ref is None else spin_rate_ref)
        self.inputs = list(inputs)
        self.current_limit = float(current_limit)
        self.nominal = np.array([float(nominal_current) if n == "current" else 0.0
                                 for n in self.inputs])
        if "current" not in self.inputs and nominal_current:
            self._fixed_current = float(nominal_current)      # a program, not controlled
        else:
            self._fixed_current = 0.0
        self.updates_per_orbit = int(updates_per_orbit)
        self.h = TWO_PI / self.updates_per_orbit
        self.samples_per_spin = int(samples_per_spin)
        self.plant = plant
        if period is not None:
            self.period = float(period)
        elif plant == "full":
            self.period = TWO_PI / (abs(self.spin_rate_ref) * self.samples_per_spin)
        else:
            self.period = self.h
        self.x_ref = np.concatenate([self.normal, [self.spin_rate_ref]])
        self.slew_rate_limit: float | None = None
        self.updates: list[tuple[float, np.ndarray]] = []    # (ν, u) at every update
        self.reset(0.0)

    # -- the model the designs use ---------------------------------------------------------

    def averaged_model(self) -> FMULinearization:
        p = dict(self.parameters, spin_rate0=self.x_ref[3])
        return FMULinearization("SpinPlaneAveraged", p, SPIN_INPUTS)

    def full_input(self, u) -> np.ndarray:
        """All three averaged-model inputs for the controlled ``u`` (plus a fixed program
        current when ``current`` is not controlled)."""
        out = np.array([self._fixed_current, 0.0, 0.0])
        for k, name in enumerate(self.inputs):
            out[SPIN_INPUTS.index(name)] = u[k]
        return out

    # -- run time -------------------------------------------------------------------------

    def reset(self, t0: float) -> None:
        self._u = self.nominal.copy()
        self._next_nu = -math.inf
        self.updates = []

    def measured_state(self, y: Mapping[str, float]) -> np.ndarray:
        return np.array([y["kB_x"], y["kB_y"], y["kB_z"], y["spin_rate"]])

    @abc.abstractmethod
    def update(self, nu: float, x: np.ndarray) -> np.ndarray:
        """The harmonic amplitudes ``u`` for the measured state ``x`` at true anomaly ``nu``
        (each controller's own law: LQR, MPC)."""

    def slew_step(self, nu: float) -> float | None:
        """Largest change of an amplitude allowed at this update: the slew-rate limit
        [A per rad of ν] times the true anomaly since the last update (one update interval
        ``h`` at the first, from the input held before the run); None: no limit."""
        if self.slew_rate_limit is None:
            return None
        if not self.updates:
            return self.slew_rate_limit * self.h
        return self.slew_rate_limit * max(0.0, nu - self.updates[-1][0])

    def step(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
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
        """``(measurements, commands)`` for :meth:`spintether_fmu.cosim.master.Master.add_controller`, for
        the FMU named ``fmu`` in the master."""
        names = ["kB_x", "kB_y", "kB_z", "spin_rate"]
        if self.plant == "full":
            names += ["phi", "nu"]
            commands = ["current"]
        else:
            commands = list(SPIN_INPUTS)
        return ({n: f"{fmu}.{n}" for n in names}, {n: f"{fmu}.{n}" for n in commands})

    # -- what a test or report asks -------------------------------------------------------

    def update_log(self) -> dict[str, np.ndarray]:
        """``nu`` and the amplitudes of every update (``{input name: array}``)."""
        nu = np.array([t for t, _ in self.updates])
        u = np.array([a for _, a in self.updates]).reshape(len(nu), len(self.inputs))
        return {"nu": nu, **{name: u[:, k] for k, name in enumerate(self.inputs)}}

    def slew_rates(self) -> np.ndarray:
        """Largest change of any amplitude between consecutive updates, per rad of ν
        [A/rad]."""
        log = self.update_log()
        if len(log["nu"]) < 2:
            return np.zeros(0)
        u = np.column_stack([log[n] for n in self.inputs])
        dnu = np.diff(log["nu"])
        return np.max(np.abs(np.diff(u, axis=0)), axis=1) / np.maximum(dnu, 1e-12)

    def peak_currents(self) -> np.ndarray:
        """Peak current over a spin of every update, ``|I0| + sqrt(I_c² + I_s²)`` [A]."""
        return np.array([_peak_current(self.full_input(u), SPIN_INPUTS)
                         for _, u in self.updates])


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
    inclination, eccentricity : float
        The orbit [rad], [-].
    spin_rate : float
        Design spin rate Ω (per unit τ), also the reference unless ``spin_rate_ref``.
    normal or theta_ref, beta_ref :
        Commanded spin-plane normal (inertial unit vector, or 3-1-3 angles [rad]).
    nominal_current : float
        Current program the controller deviates from [A] (e.g. a deorbit current); the
        cost is on the deviation.
    pointing_scale, spin_rate_scale, current_scale : float
        Bryson weights: ``Q = diag(1/pointing_scale² (k, 3×), 1/spin_rate_scale²)``,
        ``R = 1/current_scale² I`` (``pointing_scale`` in rad; ``spin_rate_scale = 0``
        leaves Ω unweighted; default current scale: the limit).
    charge_scale : float, optional
        Weight ``1/charge_scale²`` [A rad] on the charge deficit ``∫(I0 − I_nom)dν`` (an
        integrator state of the controller): keeps the orbit-mean current at the program's
        while Ω is regulated.
    design : "periodic" | "frozen"
        Periodic Riccati solution, or ``control.lqr`` of the frozen model at each grid point.
    inputs : names
        Which harmonics the controller uses (default all three).
    parameters : dict
        Further model parameters (masses, current profile, ...), shared by both FMUs.
    """

    def __init__(self, *, pointing_scale: float = math.radians(1.0),
                 spin_rate_scale: float = 0.0, current_scale: float | None = None,
                 charge_scale: float | None = None, design: str = "periodic",
                 substeps: int = 2, slew_rate_limit: float | None = None, **options):
        super().__init__(**options)
        if design not in ("periodic", "frozen"):
            raise ValueError(f"design = {design!r}: use 'periodic' or 'frozen'")
        if not pointing_scale > 0:
            raise ValueError(f"pointing_scale = {pointing_scale!r} rad must be > 0")
        self.design = design
        self.slew_rate_limit = slew_rate_limit
        q_omega = 0.0 if not spin_rate_scale else 1.0 / spin_rate_scale ** 2
        if "current" not in self.inputs:
            q_omega = 0.0        # Ω cannot be steered without a constant current
        # without a constant current Ω is neither steerable nor changed (averaged model):
        # the design then has the normal k only, at the design Ω
        self.n_design = 4 if "current" in self.inputs else 3
        weights = [1.0 / pointing_scale ** 2] * 3 + [q_omega][: self.n_design - 3]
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
            weights.append(1.0 / charge_scale ** 2)
        self.Q = np.diag(weights)
        cs = self.current_limit if current_scale is None else float(current_scale)
        self.R = np.eye(len(self.inputs)) / cs ** 2
        self.gain = self._design(substeps)
        self.reset(0.0)

    def reset(self, t0: float) -> None:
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
                    F, G, c = lin.affine(j * h, h, x0, u_full, substeps)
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
                mult = _closed_loop_monodromy(Phi, Gam, K)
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

    def lqr_command(self, nu: float, x) -> np.ndarray:
        """The unconstrained LQR amplitudes at ``ν`` for the measured ``x = (k, Ω)`` (the
        charge deficit is the controller's own)."""
        x = np.asarray(x, float)[: self.n_design]
        if self.charge:
            x = np.append(x, self.charge_deficit)
        return self.gain.control(nu, x)

    def update(self, nu: float, x: np.ndarray) -> np.ndarray:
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
    model : str
        FMU (model identifier or path).
    parameters : dict
        Its parameters.
    nominal : dict
        Nominal (mean) values of the controlled inputs, e.g. ``{"eps1": 0.5}``.
    bounds : dict
        ``{input: [low, high]}``.
    period : float
        Forcing period in FMU time (2π: one orbit).
    samples : int
        Samples per period.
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
    """

    def __init__(self, model: str, parameters: Mapping[str, float] | None = None, *,
                 nominal: Mapping[str, float], bounds: Mapping[str, Sequence[float]],
                 period: float = TWO_PI, samples: int = 128,
                 state_scales: Mapping[str, float] | float | None = None,
                 input_scales: Mapping[str, float] | float | None = None,
                 symmetry: Sequence[float] | None = None,
                 fixed_inputs: Mapping[str, float] | None = None, substeps: int = 4,
                 orbit_step: float | None = None):
        from ..cosim.stability import Flow, open_fmu, periodic_orbit, state_names

        self.model = model
        self.parameters = dict(parameters or {})
        self.inputs = list(nominal)
        self.nominal = np.array([float(nominal[k]) for k in self.inputs])
        missing = set(self.inputs) - set(bounds)
        if missing:
            raise ValueError(f"bounds missing for {sorted(missing)}")
        self.low = np.array([float(bounds[k][0]) for k in self.inputs])
        self.high = np.array([float(bounds[k][1]) for k in self.inputs])
        if np.any(self.low > self.nominal) or np.any(self.high < self.nominal):
            raise ValueError("the nominal inputs must lie within their bounds")
        self.fixed_inputs = dict(fixed_inputs or {})
        self.period_length = float(period)
        self.samples = int(samples)
        self.h = self.period_length / self.samples
        self.period = self.h
        fmu = open_fmu(model)
        self.states = state_names(fmu)
        n, m = len(self.states), len(self.inputs)
        u_all = {**self.fixed_inputs, **dict(zip(self.inputs, self.nominal))}
        step = orbit_step or self.h / substeps
        flow = Flow(fmu, self.parameters, u_all, fixed_step=step)
        try:
            self.orbit = periodic_orbit(flow, self.period_length, np.zeros(n),
                                        symmetry=symmetry)
            # the grid points and every substep midpoint, over one period
            times = np.arange(2 * self.samples * substeps + 1) * (self.h / (2 * substeps))
            path = flow.trajectory(self.orbit.x0, times)
        finally:
            flow.close()
        self.x_orbit = path[0:-1:2 * substeps]                     # at the grid points
        scales = self._scales(fmu, state_scales)
        self.Q = np.diag(1.0 / scales ** 2)
        if input_scales is None:
            iscale = 0.5 * (self.high - self.low)
        elif isinstance(input_scales, Mapping):
            iscale = np.array([float(input_scales[k]) for k in self.inputs])
        else:
            iscale = np.full(m, float(input_scales))
        self.R = np.diag(1.0 / iscale ** 2)
        lin = FMULinearization(fmu, {**self.parameters, **self.fixed_inputs}, self.inputs)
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
                                 _closed_loop_monodromy(Phi, Gam, K))
        self.open_loop_multipliers = self.orbit.multipliers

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
        pass

    def step(self, t: float, y: Mapping[str, float]) -> dict[str, float]:
        x = np.array([y[name] for name in self.states])
        u = np.clip(self.gain.control(t, x), self.low, self.high)
        return {name: float(u[k]) for k, name in enumerate(self.inputs)}

    def __repr__(self) -> str:
        return (f"PeriodicOrbitLQR({self.model}, nominal={dict(zip(self.inputs, self.nominal))}"
                f", samples={self.samples})")
