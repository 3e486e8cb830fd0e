"""Rigid-body theory of the tethered formation about the Likins-Pringle equilibrium.

The formation (spec ``formation.md``, model ``TetheredFormation``): three satellites of mass
``m_s`` at the corners of an equilateral triangle of side ``D`` and two end bodies of mass
``m_e`` on the triangle's symmetry axis at ``-L/2`` and ``+L/2``, joined by nine tethers.
Orbit frame (Hughes): ``c1`` along-track, ``c2`` negative orbit normal, ``c3`` nadir.

Angles are in rad, frequencies in units of the orbit rate ``omega_c`` unless a name says
otherwise. Reference case of the thesis: ``m_s = 200 kg, m_e = 100 kg, L = 80 km,
D = 10 km, spin_ratio = -2``.

>>> import math
>>> round(math.degrees(half_cone_angle(inertia_ratio(200, 100, 80e3, 10e3), -2.0)), 4)
88.1514
"""

from __future__ import annotations

import functools
import math

import numpy as np

# Earth's gravitational parameter (m^3/s^2), spec formation.md (declared once, in
# fmu_src/common/constants.toml)
from .constants import MU_EARTH

__all__ = [
    "MU_EARTH", "BODIES", "TETHERS", "orbit_rate", "inertias", "inertia_ratio",
    "half_cone_angle", "stability_coefficients", "is_linearly_stable", "modal_frequencies",
    "body_positions", "rest_lengths", "lp_axis", "lp_static_tensions",
    "minimum_tension", "taut_spin_range", "minimum_spin_ratio", "approximate_minimum_spin_ratio",
    "tether_mode_frequencies", "THESIS_CASES", "simulate",
]

#: body order of the FMU's states
BODIES = ("e1", "e2", "s1", "s2", "s3")
#: tether order of the FMU's tension outputs (pairs of indices into BODIES)
TETHERS = ((2, 3), (3, 4), (4, 2), (0, 2), (0, 3), (0, 4), (1, 2), (1, 3), (1, 4))


def orbit_rate(orbit_radius: float, mu: float = MU_EARTH) -> float:
    """Circular orbit rate ``omega_c = sqrt(mu/r^3)`` (rad/s)."""
    return math.sqrt(mu / orbit_radius**3)


def inertias(mass_sat: float, mass_end: float, length_L: float, side_D: float
             ) -> tuple[float, float]:
    """Transverse and axial moments of inertia ``(I_t, I_a)`` (kg m^2) of the rigid
    formation: ``I_t = (m_e L^2 + m_s D^2)/2``, ``I_a = m_s D^2``."""
    return ((mass_end * length_L**2 + mass_sat * side_D**2) / 2.0,
            mass_sat * side_D**2)


def inertia_ratio(mass_sat: float, mass_end: float, length_L: float, side_D: float
                  ) -> float:
    """``k_t = (I_a - I_t)/I_t``."""
    i_t, i_a = inertias(mass_sat, mass_end, length_L, side_D)
    return (i_a - i_t) / i_t


def half_cone_angle(k_t: float, spin_ratio: float) -> float:
    """Half-cone angle ``Phi`` of the Likins-Pringle equilibrium (rad):
    ``cos Phi = (1 + k_t) spin_ratio / (4 k_t)``, axis ``cos Phi c2 + sin Phi c3``.

    ``spin_ratio`` is the spin about the symmetry axis relative to the orbit frame over
    ``omega_c``. Raises ValueError when no equilibrium exists (|cos Phi| > 1 or k_t = 0).
    """
    if k_t == 0.0:
        raise ValueError("k_t = 0 (I_a = I_t): the Likins-Pringle formula is undefined")
    c = (1.0 + k_t) * spin_ratio / (4.0 * k_t)
    if abs(c) > 1.0:
        raise ValueError(f"spin_ratio = {spin_ratio:g} has no Likins-Pringle equilibrium "
                         f"for k_t = {k_t:g}: cos Phi = {c:g}")
    return math.acos(c)


def stability_coefficients(k_t: float, phi: float) -> tuple[float, float]:
    """``(b1, b2)`` of the rigid-body characteristic polynomial
    ``(s/omega_c)^4 + b1 (s/omega_c)^2 + b2 = 0`` of the axis (pitch/yaw) motion."""
    s2 = math.sin(phi) ** 2
    b1 = 1.0 + 3.0 * k_t + 9.0 * k_t**2 - 9.0 * k_t * (1.0 + k_t) * s2
    b2 = -3.0 * k_t * (1.0 - 3.0 * k_t) * s2
    return b1, b2


def is_linearly_stable(k_t: float, phi: float) -> bool:
    """``b1 > 0``, ``b2 > 0`` and ``b1^2 - 4 b2 > 0``."""
    b1, b2 = stability_coefficients(k_t, phi)
    return b1 > 0.0 and b2 > 0.0 and b1 * b1 - 4.0 * b2 > 0.0


def modal_frequencies(k_t: float, phi: float) -> tuple[float, float]:
    """The two modal frequencies of the axis about the equilibrium, ``(low, high)`` over
    ``omega_c``, as seen in the orbit frame. Raises ValueError when not linearly stable."""
    if not is_linearly_stable(k_t, phi):
        raise ValueError(f"the rigid equilibrium (k_t = {k_t:g}, Phi = {phi:g} rad) is not "
                         "linearly stable: its modes are not oscillations")
    b1, b2 = stability_coefficients(k_t, phi)
    root = math.sqrt(b1 * b1 - 4.0 * b2)
    return math.sqrt((b1 - root) / 2.0), math.sqrt((b1 + root) / 2.0)


def body_positions(length_L: float, side_D: float) -> np.ndarray:
    """Body-frame positions (m) of e1, e2, s1, s2, s3 (rows); ``b2`` from e1 toward e2."""
    s3 = math.sqrt(3.0)
    L, D = length_L, side_D
    return np.array([[0.0, -L / 2, 0.0], [0.0, L / 2, 0.0], [-D / 2, 0.0, D / (2 * s3)],
                     [0.0, 0.0, -D / s3], [D / 2, 0.0, D / (2 * s3)]])


def rest_lengths(length_L: float, side_D: float) -> np.ndarray:
    """Unstretched tether lengths (m), in TETHERS order: the nominal distances."""
    b = body_positions(length_L, side_D)
    return np.array([np.linalg.norm(b[j] - b[i]) for i, j in TETHERS])


def lp_axis(phi: float) -> np.ndarray:
    """The equilibrium spin axis ``cos Phi c2 + sin Phi c3`` in orbit-frame components."""
    return np.array([0.0, math.cos(phi), math.sin(phi)])


def _equilibrium_matrix(positions: np.ndarray) -> np.ndarray:
    """15 x 9: column k is the force on every body per unit tension of tether k."""
    A = np.zeros((15, 9))
    for k, (i, j) in enumerate(TETHERS):
        e = positions[j] - positions[i]
        e /= np.linalg.norm(e)
        A[3 * i:3 * i + 3, k] = e
        A[3 * j:3 * j + 3, k] = -e
    return A


def _masses(mass_sat: float, mass_end: float) -> np.ndarray:
    return np.array([mass_end, mass_end, mass_sat, mass_sat, mass_sat])


def lp_static_tensions(mass_sat: float, mass_end: float, length_L: float, side_D: float,
                       spin_ratio: float, spin_phase: float | np.ndarray = 0.0,
                       orbit_radius: float = 8.0e6) -> np.ndarray:
    """Tensions (N) of the rigid formation in the rotating Likins-Pringle equilibrium.

    In the orbit frame (rate ``omega_c`` about ``-c2``) each body moves on a circle about
    the fixed axis ``s2``; its acceleration relative to the frame is centripetal,
    ``nu^2 s2 x (s2 x rho)``. The tethers supply what the linearized (gravity-gradient)
    field, the centrifugal and the Coriolis forces do not:
    ``F_i = m_i [rho'' + 2 Omega x rho' + Omega x (Omega x rho) - omega_c^2 (3 rho_3 c3 - rho)]``.
    The 5-node, 9-tether bipyramid is statically determinate (15 equations, 6 of them the
    rigid-body balance that the equilibrium satisfies), so ``A T = F`` has one solution.

    Parameters
    ----------
    spin_phase : float or array
        Rotation angle (rad) of the formation about its axis from the layout of
        :func:`body_positions` with ``b1 = c1``; tensions vary with it.

    Returns
    -------
    ndarray, shape (..., 9)
        Tensions in TETHERS order; negative values are the compression a rigid rod would
        need (a tether would go slack).
    """
    wc = orbit_rate(orbit_radius)
    phi = half_cone_angle(inertia_ratio(mass_sat, mass_end, length_L, side_D), spin_ratio)
    nu = spin_ratio * wc
    s2 = lp_axis(phi)
    c1 = np.array([1.0, 0.0, 0.0])
    b3 = np.cross(c1, s2)
    omega = np.array([0.0, -wc, 0.0])
    nadir = np.array([0.0, 0.0, 1.0])
    m = _masses(mass_sat, mass_end)[None, :, None]
    b = body_positions(length_L, side_D)
    theta = np.atleast_1d(np.asarray(spin_phase, dtype=float))[:, None]
    # body axes in the orbit frame after turning by theta about s2 (columns of C)
    e1 = np.cos(theta) * c1 + np.sin(theta) * np.cross(s2, c1)
    e3 = np.cos(theta) * b3 + np.sin(theta) * np.cross(s2, b3)
    C = np.stack([e1, np.broadcast_to(s2, e1.shape), e3], axis=-1)     # (n, 3, 3)
    rho = np.einsum("nij,kj->nki", C, b)                               # (n, 5, 3)
    vel = nu * np.cross(s2, rho)
    acc = nu * np.cross(s2, vel)
    field = wc**2 * (3.0 * rho[..., 2:3] * nadir - rho)
    need = m * (acc + 2.0 * np.cross(omega, vel)
                + np.cross(omega, np.cross(omega, rho)) - field)
    # solve in the body frame, where the tether directions are fixed
    need_body = np.einsum("nji,nkj->nki", C, need).reshape(theta.shape[0], 15)
    T = need_body @ np.linalg.pinv(_equilibrium_matrix(b)).T
    return T if np.ndim(spin_phase) else T[0]


def minimum_tension(mass_sat: float, mass_end: float, length_L: float, side_D: float,
                    spin_ratio: float, n_phase: int = 3600) -> float:
    """Smallest static tension (N) over all tethers and one turn of spin phase.

    The loads are quadratic in the attitude matrix, so each tension is a trigonometric
    polynomial of degree 2 in the spin phase: 8 samples give it exactly (discrete Fourier
    transform), and it is then evaluated on ``n_phase`` points.
    """
    sample = np.arange(8) * (2.0 * math.pi / 8)
    coef = np.fft.rfft(lp_static_tensions(mass_sat, mass_end, length_L, side_D, spin_ratio,
                                          sample), axis=0)
    dense = np.zeros((n_phase // 2 + 1, coef.shape[1]), dtype=complex)
    dense[:4] = coef[:4] * (n_phase / 8.0)       # harmonics 0..3, exact from 8 samples
    T = np.fft.irfft(dense, n=n_phase, axis=0)
    return float(T.min())


@functools.lru_cache(maxsize=64)
def taut_spin_range(mass_sat: float, mass_end: float, length_L: float, side_D: float,
                    sign: float = -1.0, n_phase: int = 3600, grid_step: float = 0.1
                    ) -> tuple[float, float]:
    """The range ``(min, max)`` of ``spin_ratio`` (with the given sign, ordered by
    magnitude) over which every tether stays taut in the rotating Likins-Pringle
    equilibrium, from the full five-body statics of :func:`lp_static_tensions`.

    Too slow a spin leaves the triangle's sides slack (the centripetal pull no longer
    beats the end bodies' pull and the gravity gradient); too fast a spin tilts the axis so
    far from nadir that the transverse gravity gradient on the end bodies, resisted by
    their nearly axial tethers, unloads one of them. Independent of the orbit radius: every
    force scales with ``omega_c^2``. Raises ValueError when no spin keeps all taut.
    """
    from scipy.optimize import brentq

    k_t = inertia_ratio(mass_sat, mass_end, length_L, side_D)
    limit = 4.0 * abs(k_t) / abs(1.0 + k_t) if k_t != -1.0 else 1e3
    f = lambda x: minimum_tension(mass_sat, mass_end, length_L, side_D,  # noqa: E731
                                  math.copysign(x, sign), n_phase)
    grid = np.arange(grid_step, 0.999 * limit, grid_step)
    values = np.array([f(x) for x in grid])
    taut = np.flatnonzero(values > 0.0)
    if taut.size == 0:
        raise ValueError("no spin ratio with an equilibrium keeps every tether taut")
    first, last = taut[0], taut[-1]
    if not np.all(values[first:last + 1] > 0.0):
        raise ValueError("the taut spin ratios are not one interval; refine grid_step")
    lo = 0.0 if first == 0 else brentq(f, grid[first - 1], grid[first], xtol=1e-12)
    hi = (0.999 * limit if last == grid.size - 1
          else brentq(f, grid[last], grid[last + 1], xtol=1e-12))
    return math.copysign(lo, sign), math.copysign(hi, sign)


def minimum_spin_ratio(mass_sat: float, mass_end: float, length_L: float, side_D: float,
                       sign: float = -1.0, n_phase: int = 3600) -> float:
    """Smallest ``|spin_ratio|`` (with the given sign) at which every tether stays taut in
    the rotating Likins-Pringle equilibrium: the lower end of :func:`taut_spin_range`,
    where the smallest static tension over tethers and spin phase reaches zero."""
    return taut_spin_range(mass_sat, mass_end, length_L, side_D, sign, n_phase)[0]


def approximate_minimum_spin_ratio(mass_sat: float, mass_end: float) -> float:
    """Thesis section 4.2 estimate ``nu_s,min / omega_c ~ sqrt(1 + 2 m_e/m_s)``."""
    return math.sqrt(1.0 + 2.0 * mass_end / mass_sat)


def tether_mode_frequencies(mass_sat: float, mass_end: float, length_L: float,
                            side_D: float, stiffness: float) -> np.ndarray:
    """The nine elastic mode frequencies (rad/s) of the taut formation, ascending: the
    eigenvalues of ``M^-1 K`` with ``K = E A A^T`` (the six rigid-body zeros dropped).
    They set the stiffness of the equations of motion."""
    A = _equilibrium_matrix(body_positions(length_L, side_D))
    m = np.repeat(_masses(mass_sat, mass_end), 3)
    K = stiffness * A @ A.T
    Ms = 1.0 / np.sqrt(m)
    w2 = np.linalg.eigvalsh(Ms[:, None] * K * Ms[None, :])
    return np.sqrt(np.clip(np.sort(w2)[6:], 0.0, None))


#: the thesis's four simulated cases (L3143-3417): FMU parameters
THESIS_CASES = {
    "reference": dict(mass_sat=200.0, mass_end=100.0, length_L=80e3, side_D=10e3,
                      spin_ratio=-2.0),
    "spin -3": dict(mass_sat=200.0, mass_end=100.0, length_L=80e3, side_D=10e3,
                    spin_ratio=-3.0),
    "m_s/m_e = 3": dict(mass_sat=300.0, mass_end=100.0, length_L=80e3, side_D=10e3,
                        spin_ratio=-2.0),
    "L/D = 9": dict(mass_sat=200.0, mass_end=100.0, length_L=90e3, side_D=10e3,
                    spin_ratio=-2.0),
}


def simulate(parameters: dict, stop_time: float, output_interval: float,
             outputs: list[str], tolerance: float = 1e-8, stop_when=None,
             fmu: str | None = None) -> dict[str, np.ndarray]:
    """Run the ``TetheredFormation`` FMU in Co-Simulation with large communication steps
    (the FMU-internal integrator does the stiff work in C).

    Parameters
    ----------
    parameters : dict
        FMU parameters by name (``cs_tolerance`` is set from ``tolerance``).
    stop_time, output_interval : float
        Seconds.
    outputs : list of str
        Real or Integer variables to record at every communication point.
    stop_when : callable, optional
        ``stop_when(row: dict) -> bool``; ends the run early at the first point where true.

    Returns
    -------
    dict
        ``"time"`` and one array per output, plus ``"cpu_seconds"`` (wall time of the
        stepping).
    """
    import time as _time

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from .registry import fmu_path

    path = str(fmu or fmu_path("TetheredFormation"))
    md = read_model_description(path)
    var = {v.name: v for v in md.modelVariables}
    unzipped = extract(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                      modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="formation")
    real = [o for o in outputs if var[o].type == "Real"]
    integer = [o for o in outputs if var[o].type == "Integer"]
    n = int(round(stop_time / output_interval))
    rows = []
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=n * output_interval)
        slave.enterInitializationMode()
        values = {**parameters, "cs_tolerance": tolerance}
        slave.setReal([var[k].valueReference for k in values], list(values.values()))
        slave.exitInitializationMode()
        rvr = [var[o].valueReference for o in real]
        ivr = [var[o].valueReference for o in integer]

        def sample(t):
            row = dict(zip(real, slave.getReal(rvr)), time=t)
            if ivr:
                row.update(zip(integer, slave.getInteger(ivr)))
            return row

        rows.append(sample(0.0))
        start = _time.perf_counter()
        for k in range(n):
            slave.doStep(k * output_interval, output_interval)
            rows.append(sample((k + 1) * output_interval))
            if stop_when is not None and stop_when(rows[-1]):
                break
        elapsed = _time.perf_counter() - start
        slave.terminate()
    finally:
        slave.freeInstance()
    result = {key: np.array([r[key] for r in rows]) for key in ["time", *outputs]}
    result["cpu_seconds"] = elapsed
    return result
