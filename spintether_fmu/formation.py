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

from .constants import MU_EARTH

#: Earth's gravitational parameter (m^3/s^2), spec formation.md
#: (:data:`spintether_fmu.constants.MU_EARTH`)
MU_EARTH: float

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
    """Circular orbit rate ``omega_c = sqrt(mu/r^3)`` (rad/s).

    Parameters
    ----------
    orbit_radius : float
        Orbit radius ``r`` (m).
    mu : float
        Gravitational parameter (m^3/s^2).

    Returns
    -------
    float
        ``omega_c`` (rad/s).

    Examples
    --------
    >>> round(orbit_rate(8.0e6), 7)
    0.0008823
    """
    return math.sqrt(mu / orbit_radius**3)


def inertias(mass_sat: float, mass_end: float, length_L: float, side_D: float
             ) -> tuple[float, float]:
    """Transverse and axial moments of inertia ``(I_t, I_a)`` (kg m^2) of the rigid
    formation: ``I_t = (m_e L^2 + m_s D^2)/2``, ``I_a = m_s D^2``.

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.

    Returns
    -------
    I_t : float
        Moment of inertia about a transverse axis through the centre of mass (kg m^2).
    I_a : float
        Moment of inertia about the symmetry axis (kg m^2).

    Examples
    --------
    >>> inertias(200, 100, 80e3, 10e3)
    (330000000000.0, 20000000000.0)
    """
    return ((mass_end * length_L**2 + mass_sat * side_D**2) / 2.0,
            mass_sat * side_D**2)


def inertia_ratio(mass_sat: float, mass_end: float, length_L: float, side_D: float
                  ) -> float:
    """The inertia ratio ``k_t = (I_a - I_t)/I_t`` of the rigid formation (dimensionless;
    negative for a prolate formation).

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.

    Returns
    -------
    float
        ``k_t``, with :func:`inertias`.

    Examples
    --------
    >>> round(inertia_ratio(200, 100, 80e3, 10e3), 6)
    -0.939394
    """
    i_t, i_a = inertias(mass_sat, mass_end, length_L, side_D)
    return (i_a - i_t) / i_t


def half_cone_angle(k_t: float, spin_ratio: float) -> float:
    """Half-cone angle ``Phi`` of the Likins-Pringle equilibrium (rad):
    ``cos Phi = (1 + k_t) spin_ratio / (4 k_t)``, axis ``cos Phi c2 + sin Phi c3``.

    Parameters
    ----------
    k_t : float
        Inertia ratio ``(I_a - I_t)/I_t`` (:func:`inertia_ratio`).
    spin_ratio : float
        The spin about the symmetry axis relative to the orbit frame over ``omega_c``.

    Returns
    -------
    float
        ``Phi`` in [0, pi] (rad).

    Raises
    ------
    ValueError
        No equilibrium exists: ``|cos Phi| > 1``, or ``k_t = 0``.

    Examples
    --------
    >>> round(math.degrees(half_cone_angle(-0.9393939, -2.0)), 3)
    88.151
    """
    if k_t == 0.0:
        raise ValueError("k_t = 0 (I_a = I_t): the Likins-Pringle formula is undefined")
    c = (1.0 + k_t) * spin_ratio / (4.0 * k_t)
    if abs(c) > 1.0:
        raise ValueError(f"spin_ratio = {spin_ratio:g} has no Likins-Pringle equilibrium "
                         f"for k_t = {k_t:g}: cos Phi = {c:g}")
    return math.acos(c)


def stability_coefficients(k_t: float, phi: float) -> tuple[float, float]:
    """The coefficients ``(b1, b2)`` of the rigid-body characteristic polynomial
    ``(s/omega_c)^4 + b1 (s/omega_c)^2 + b2 = 0`` of the axis (pitch/yaw) motion about the
    equilibrium.

    Parameters
    ----------
    k_t : float
        Inertia ratio ``(I_a - I_t)/I_t`` (:func:`inertia_ratio`).
    phi : float
        Half-cone angle ``Phi`` (rad) of the equilibrium (:func:`half_cone_angle`).

    Returns
    -------
    b1, b2 : float
        ``b1 = 1 + 3 k_t + 9 k_t^2 - 9 k_t (1 + k_t) sin^2 Phi``,
        ``b2 = -3 k_t (1 - 3 k_t) sin^2 Phi`` (dimensionless).

    Examples
    --------
    >>> k_t = inertia_ratio(200, 100, 80e3, 10e3)         # the reference case
    >>> phi = half_cone_angle(k_t, -2.0)
    >>> [round(b, 4) for b in stability_coefficients(k_t, phi)]
    [6.6358, 10.7491]
    """
    s2 = math.sin(phi) ** 2
    b1 = 1.0 + 3.0 * k_t + 9.0 * k_t**2 - 9.0 * k_t * (1.0 + k_t) * s2
    b2 = -3.0 * k_t * (1.0 - 3.0 * k_t) * s2
    return b1, b2


def is_linearly_stable(k_t: float, phi: float) -> bool:
    """Whether the rigid Likins-Pringle equilibrium is linearly stable: ``b1 > 0``,
    ``b2 > 0`` and ``b1^2 - 4 b2 > 0`` (:func:`stability_coefficients`).

    Parameters
    ----------
    k_t : float
        Inertia ratio ``(I_a - I_t)/I_t`` (:func:`inertia_ratio`).
    phi : float
        Half-cone angle ``Phi`` (rad) of the equilibrium (:func:`half_cone_angle`).

    Returns
    -------
    bool
        True when both modes are oscillations.

    Examples
    --------
    >>> k_t = inertia_ratio(200, 100, 80e3, 10e3)         # the reference case
    >>> phi = half_cone_angle(k_t, -2.0)
    >>> is_linearly_stable(k_t, phi)
    True
    """
    b1, b2 = stability_coefficients(k_t, phi)
    return b1 > 0.0 and b2 > 0.0 and b1 * b1 - 4.0 * b2 > 0.0


def modal_frequencies(k_t: float, phi: float) -> tuple[float, float]:
    """The two modal frequencies of the axis about the equilibrium, ``(low, high)`` over
    ``omega_c``, as seen in the orbit frame.

    Parameters
    ----------
    k_t : float
        Inertia ratio ``(I_a - I_t)/I_t`` (:func:`inertia_ratio`).
    phi : float
        Half-cone angle ``Phi`` (rad) of the equilibrium (:func:`half_cone_angle`).

    Returns
    -------
    low, high : float
        ``sqrt((b1 -+ sqrt(b1^2 - 4 b2))/2)`` (dimensionless, units of ``omega_c``).

    Raises
    ------
    ValueError
        The equilibrium is not linearly stable (:func:`is_linearly_stable`).

    Examples
    --------
    >>> k_t = inertia_ratio(200, 100, 80e3, 10e3)         # the reference case
    >>> phi = half_cone_angle(k_t, -2.0)
    >>> [round(w, 4) for w in modal_frequencies(k_t, phi)]
    [1.6759, 1.9563]
    """
    if not is_linearly_stable(k_t, phi):
        raise ValueError(f"the rigid equilibrium (k_t = {k_t:g}, Phi = {phi:g} rad) is not "
                         "linearly stable: its modes are not oscillations")
    b1, b2 = stability_coefficients(k_t, phi)
    root = math.sqrt(b1 * b1 - 4.0 * b2)
    return math.sqrt((b1 - root) / 2.0), math.sqrt((b1 + root) / 2.0)


def body_positions(length_L: float, side_D: float) -> np.ndarray:
    """Body-frame positions (m) of e1, e2, s1, s2, s3 (rows): ``b2`` from e1 toward e2, the
    triangle in the plane ``b2 = 0``, the origin at the centre of mass.

    Parameters
    ----------
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.

    Returns
    -------
    numpy.ndarray, shape (5, 3)
        One row per body of :data:`BODIES`.

    Examples
    --------
    >>> body_positions(80e3, 10e3)[:2]
    array([[     0., -40000.,      0.],
           [     0.,  40000.,      0.]])
    """
    s3 = math.sqrt(3.0)
    L, D = length_L, side_D
    return np.array([[0.0, -L / 2, 0.0], [0.0, L / 2, 0.0], [-D / 2, 0.0, D / (2 * s3)],
                     [0.0, 0.0, -D / s3], [D / 2, 0.0, D / (2 * s3)]])


def rest_lengths(length_L: float, side_D: float) -> np.ndarray:
    """Unstretched tether lengths (m), in :data:`TETHERS` order: the nominal distances of
    :func:`body_positions`.

    Parameters
    ----------
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.

    Returns
    -------
    numpy.ndarray, shape (9,)
        ``D`` for the triangle's sides, ``sqrt(L^2/4 + D^2/3)`` for the tethers to the end
        bodies (m).

    Examples
    --------
    >>> rest_lengths(80e3, 10e3)[:4].round(2)
    array([10000.  , 10000.  , 10000.  , 40414.52])
    """
    b = body_positions(length_L, side_D)
    return np.array([np.linalg.norm(b[j] - b[i]) for i, j in TETHERS])


def lp_axis(phi: float) -> np.ndarray:
    """The equilibrium spin axis ``cos Phi c2 + sin Phi c3`` in orbit-frame components.

    Parameters
    ----------
    phi : float
        Half-cone angle ``Phi`` (rad) (:func:`half_cone_angle`).

    Returns
    -------
    numpy.ndarray, shape (3,)
        The unit axis ``s2``.

    Examples
    --------
    >>> lp_axis(0.0)
    array([0., 1., 0.])
    """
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
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.
    spin_ratio : float
        Spin about the symmetry axis relative to the orbit frame over ``omega_c``.
    spin_phase : float or array
        Rotation angle (rad) of the formation about its axis from the layout of
        :func:`body_positions` with ``b1 = c1``; tensions vary with it.
    orbit_radius : float
        Circular orbit radius (m); the tensions scale with ``omega_c^2``.

    Returns
    -------
    ndarray, shape (..., 9)
        Tensions in TETHERS order; negative values are the compression a rigid rod would
        need (a tether would go slack).

    Raises
    ------
    ValueError
        No Likins-Pringle equilibrium exists for ``spin_ratio`` (:func:`half_cone_angle`).

    Examples
    --------
    >>> T = lp_static_tensions(200.0, 100.0, 80e3, 10e3, -2.0)
    >>> T.shape, round(float(T.min()), 3)
    ((9,), 1.108)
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

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.
    spin_ratio : float
        Spin about the symmetry axis relative to the orbit frame over ``omega_c``.
    n_phase : int
        Number of spin phases evaluated over one turn.

    Returns
    -------
    float
        The minimum tension (N) at the default orbit radius of :func:`lp_static_tensions`;
        negative when some tether would go slack.

    Raises
    ------
    ValueError
        No Likins-Pringle equilibrium exists for ``spin_ratio``.

    Examples
    --------
    >>> round(minimum_tension(200.0, 100.0, 80e3, 10e3, -2.0), 4)
    0.8494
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
    force scales with ``omega_c^2``. Results are cached (64 argument sets).

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.
    sign : float
        The sign of the spin ratios searched (-1 or +1).
    n_phase : int
        Number of spin phases of :func:`minimum_tension`.
    grid_step : float
        Step of the ``|spin_ratio|`` grid that brackets the ends before root finding.

    Returns
    -------
    tuple of float
        The ends of the taut range of ``spin_ratio`` (dimensionless, units of
        ``omega_c``), each to 1e-12.

    Raises
    ------
    ValueError
        No spin keeps every tether taut, or the taut spins are not one interval on the
        grid.

    Notes
    -----
    No example: it takes about 2 s (about a hundred grid points of the statics); the
    reference case gives about ``(-1.555, -3.348)`` (``tests/test_formation.py``).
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
    where the smallest static tension over tethers and spin phase reaches zero.

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.
    sign : float
        The sign of the spin ratio (-1 or +1).
    n_phase : int
        Number of spin phases of :func:`minimum_tension`.

    Returns
    -------
    float
        The spin ratio (dimensionless, units of ``omega_c``, signed).

    Raises
    ------
    ValueError
        As :func:`taut_spin_range`.

    Notes
    -----
    No example: it costs a :func:`taut_spin_range` search (about 1-2 s); the reference
    case gives about -1.555.
    """
    return taut_spin_range(mass_sat, mass_end, length_L, side_D, sign, n_phase)[0]


def approximate_minimum_spin_ratio(mass_sat: float, mass_end: float) -> float:
    """Thesis section 4.2 estimate of the smallest spin that keeps the tethers taut,
    ``nu_s,min / omega_c ~ sqrt(1 + 2 m_e/m_s)``.

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.

    Returns
    -------
    float
        The estimate of ``|spin_ratio|`` (dimensionless, units of ``omega_c``).

    Examples
    --------
    >>> round(approximate_minimum_spin_ratio(200.0, 100.0), 4)
    1.4142
    """
    return math.sqrt(1.0 + 2.0 * mass_end / mass_sat)


def tether_mode_frequencies(mass_sat: float, mass_end: float, length_L: float,
                            side_D: float, stiffness: float) -> np.ndarray:
    """The nine elastic mode frequencies (rad/s) of the taut formation, ascending: the
    square roots of the eigenvalues of ``M^-1 K`` with ``K = E A A^T`` (the six rigid-body
    zeros dropped). They set the stiffness of the equations of motion.

    Parameters
    ----------
    mass_sat, mass_end : float
        Masses (kg) of each satellite ``m_s`` and each end body ``m_e``.
    length_L, side_D : float
        Distance ``L`` (m) between the end bodies and side ``D`` (m) of the triangle.
    stiffness : float
        Spring constant ``E`` of every tether (N/m), as the FMU's ``stiffness``.

    Returns
    -------
    numpy.ndarray, shape (9,)
        The frequencies (rad/s).

    Examples
    --------
    >>> tether_mode_frequencies(200.0, 100.0, 80e3, 10e3, 1e5)[[0, -1]].round(2)
    array([ 6.34, 62.6 ])
    """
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
        Seconds; the run has ``round(stop_time/output_interval)`` communication steps.
    outputs : list of str
        Real or Integer variables to record at every communication point.
    tolerance : float
        The FMU's ``cs_tolerance``, the relative tolerance of its internal integrator.
    stop_when : callable, optional
        ``stop_when(row: dict) -> bool``; ends the run early at the first point where true.
    fmu : str, optional
        Path of the FMU (default: the built ``TetheredFormation`` of
        :func:`spintether_fmu.registry.fmu_path`).

    Returns
    -------
    dict
        ``"time"`` and one array per output, plus ``"cpu_seconds"`` (wall time of the
        stepping).

    Raises
    ------
    KeyError
        A name of ``parameters`` or ``outputs`` is not a variable of the FMU.
    spintether_fmu.fmi.FMIError
        An FMI call of the run fails (e.g. a parameter out of its range); the message is
        the FMU's reason.

    Notes
    -----
    No example: a run of the stiff five-body model takes seconds (see
    ``examples/`` and ``tests/test_formation.py``).
    """
    import time as _time

    from .fmi import open_fmu
    from .registry import fmu_path

    handle = open_fmu(fmu or fmu_path("TetheredFormation"))
    kinds = {o: handle.variable(o).type for o in outputs}        # KeyError names the output
    real = [o for o in outputs if kinds[o] == "Real"]
    integer = [o for o in outputs if kinds[o] == "Integer"]
    n = int(round(stop_time / output_interval))
    rows = []
    with handle.instantiate("CoSimulation", name="formation") as inst:
        inst.initialize({**parameters, "cs_tolerance": tolerance}, 0.0, n * output_interval)
        read_real = inst.real_reader(real) if real else (lambda: ())
        integer_vr = inst.vr(integer)

        def sample(t):
            row = dict(zip(real, read_real()), time=t)
            if integer_vr:
                row.update(zip(integer, inst.getInteger(integer_vr)))
            return row

        rows.append(sample(0.0))
        start = _time.perf_counter()
        for k in range(n):
            inst.do_step(k * output_interval, output_interval)
            rows.append(sample((k + 1) * output_interval))
            if stop_when is not None and stop_when(rows[-1]):
                break
        elapsed = _time.perf_counter() - start
        inst.terminate()
    result = {key: np.array([r[key] for r in rows]) for key in ["time", *outputs]}
    result["cpu_seconds"] = elapsed
    return result
