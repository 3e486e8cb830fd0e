"""Physical-parameter constructors for the spinning electrodynamic tether models
(``SpinningTether``, ``SpinPlaneAveraged``; spec: ``spinning_tether.md``).

The FMUs take masses, length, orbit and current in SI units and compute the dimensionless
groups themselves (their calculated parameters ``eps_per_ampere``, ``inertia_c``,
``mean_motion``, ``torque_scale``); the functions here compute the same quantities in
Python, to choose parameters, to convert spin rates and torques, and to explain a result.

>>> round(eps_per_ampere(100.0, 20.0, 10.0), 4)     # the spec's example, any length
0.3333
"""

from __future__ import annotations

import math

from .constants import DIPOLE_MOMENT_EARTH, EARTH_RADIUS, EARTH_ROTATION_RATE, MU_EARTH

#: Earth's gravitational parameter mu [m^3/s^2], the spec's value
#: (:data:`spintether_fmu.constants.MU_EARTH`)
MU_EARTH: float
#: geomagnetic dipole strength mu_m [T m^3]: B = (mu_m/r^3)(u_m - 3 (u_m . u_r) u_r)
#: (:data:`spintether_fmu.constants.DIPOLE_MOMENT_EARTH`)
DIPOLE_MOMENT_EARTH: float
#: Earth's sidereal rotation rate [rad/s]
#: (:data:`spintether_fmu.constants.EARTH_ROTATION_RATE`)
EARTH_ROTATION_RATE: float
#: Earth's equatorial radius [m] (:data:`spintether_fmu.constants.EARTH_RADIUS`)
EARTH_RADIUS: float

__all__ = ["MU_EARTH", "DIPOLE_MOMENT_EARTH", "EARTH_ROTATION_RATE", "EARTH_RADIUS",
           "center_of_mass_fraction", "inertia_c", "current_moment", "eps_per_ampere",
           "mean_motion", "torque_scale", "spin_rate_dimensionless", "spin_rate_rad_s",
           "orbit_from_altitudes", "gravity_gradient_factor", "fast_spin_ratio_at_perigee",
           "spin_rate_change_per_orbit", "spinning_tether_parameters"]


def _total_mass(mass_S: float, mass_B: float, mass_tether: float) -> float:
    if min(mass_S, mass_B, mass_tether) < 0.0:
        raise ValueError(f"masses must be >= 0 (mass_S = {mass_S}, mass_B = {mass_B}, "
                         f"mass_tether = {mass_tether} kg)")
    m = mass_S + mass_B + mass_tether
    if not m > 0.0:
        raise ValueError("the total mass mass_S + mass_B + mass_tether must be > 0")
    return m


def center_of_mass_fraction(mass_S: float, mass_B: float, mass_tether: float) -> float:
    """Position of the centre of mass along the tether, ``s_G/L``, measured from S.

    Parameters
    ----------
    mass_S, mass_B : float
        End masses [kg] at ``s = 0`` (S) and ``s = L`` (B).
    mass_tether : float
        Tether mass [kg], uniform along the length.

    Returns
    -------
    float
        ``x_G = (m_B + m_t/2)/m``, ``m = m_S + m_B + m_t`` (dimensionless, in [0, 1]).
    """
    m = _total_mass(mass_S, mass_B, mass_tether)
    return (mass_B + 0.5 * mass_tether) / m


def inertia_c(mass_S: float, mass_B: float, mass_tether: float, length: float) -> float:
    """Moment of inertia ``I_c`` about a line perpendicular to the tether through the
    centre of mass.

    Parameters
    ----------
    mass_S, mass_B, mass_tether : float
        End masses and tether mass [kg].
    length : float
        Tether length ``L`` [m].

    Returns
    -------
    float
        ``I_c = L^2 (m_S x_G^2 + m_B (1 - x_G)^2 + m_t (1/12 + (1/2 - x_G)^2))`` [kg m^2]
        (equal to ``L^2 ((m_S + m_t/2)(m_B + m_t/2)/m - m_t/6)``).
    """
    if not length > 0.0:
        raise ValueError(f"length = {length} m: must be > 0")
    xg = center_of_mass_fraction(mass_S, mass_B, mass_tether)
    return length ** 2 * (mass_S * xg ** 2 + mass_B * (1.0 - xg) ** 2
                          + mass_tether * (1.0 / 12.0 + (0.5 - xg) ** 2))


def current_moment(mass_S: float, mass_B: float, mass_tether: float, length: float,
                   current: float = 1.0, current_gradient: float = 0.0) -> float:
    """First moment of the current about the centre of mass, ``C_I = int_0^L (s - s_G) I(s) ds``.

    The electrodynamic torque on the straight tether is ``M_e = C_I i_B x (i_B x B)``.

    Parameters
    ----------
    mass_S, mass_B, mass_tether : float
        End masses and tether mass [kg].
    length : float
        Tether length [m].
    current : float
        Mean current ``I`` along the tether [A], positive from S to B.
    current_gradient : float
        ``kappa`` of the linear profile ``I(s) = I (1 + kappa (s/L - 1/2))``, in [-2, 2]:
        0 uniform, +2 bare-tether profile rising from zero at S, -2 falling to zero at B.

    Returns
    -------
    float
        ``C_I = I L^2 ((m_S - m_B)/(2 m) + kappa/12)`` [A m^2]. Zero for equal end masses and
        a uniform current: such a tether feels no electrodynamic torque.
    """
    if not -2.0 <= current_gradient <= 2.0:
        raise ValueError(f"current_gradient = {current_gradient}: must be in [-2, 2] "
                         "(the current would change sign along the tether)")
    m = _total_mass(mass_S, mass_B, mass_tether)
    return current * length ** 2 * ((mass_S - mass_B) / (2.0 * m) + current_gradient / 12.0)


def eps_per_ampere(mass_S: float, mass_B: float, mass_tether: float,
                   current_gradient: float = 0.0,
                   dipole_moment: float = DIPOLE_MOMENT_EARTH, mu: float = MU_EARTH) -> float:
    """Electrodynamic torque parameter ``epsilon`` for 1 A of mean current.

    ``epsilon = C_I mu_m/(I_c mu)``; the dimensionless electrodynamic torque is
    ``epsilon (a/r)^3 ((i_B . b) i_B - b)`` and ``epsilon/3`` is its ratio to the
    gravity-gradient torque. ``C_I`` and ``I_c`` both scale with ``L^2``, so epsilon does not
    depend on the length, nor on the orbit.

    Parameters
    ----------
    mass_S, mass_B, mass_tether : float
        End masses and tether mass [kg].
    current_gradient : float
        Linear current profile parameter ``kappa`` (see :func:`current_moment`).
    dipole_moment : float
        Geomagnetic dipole strength ``mu_m`` [T m^3].
    mu : float
        Earth's gravitational parameter [m^3/s^2].

    Returns
    -------
    float
        ``epsilon`` per ampere [1/A]; 0.3333 for the spec's 100/20/10 kg example.
    """
    return (current_moment(mass_S, mass_B, mass_tether, 1.0, 1.0, current_gradient)
            * dipole_moment / (inertia_c(mass_S, mass_B, mass_tether, 1.0) * mu))


def mean_motion(semi_major_axis: float, mu: float = MU_EARTH) -> float:
    """Mean motion ``omega_O = sqrt(mu/a^3)`` [rad/s]: the FMU time is ``tau = omega_O t``.

    Parameters
    ----------
    semi_major_axis : float
        Orbit semi-major axis ``a`` [m].
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    float
        ``omega_O`` [rad/s].

    Raises
    ------
    ValueError
        ``semi_major_axis`` is not > 0.

    Examples
    --------
    >>> round(2 * math.pi / mean_motion(7000e3) / 60, 1)     # orbital period [min]
    97.1
    """
    if not semi_major_axis > 0.0:
        raise ValueError(f"semi_major_axis = {semi_major_axis} m: must be > 0")
    return math.sqrt(mu / semi_major_axis ** 3)


def torque_scale(mass_S: float, mass_B: float, mass_tether: float, length: float,
                 semi_major_axis: float, mu: float = MU_EARTH) -> float:
    """The torque unit ``omega_O^2 I_c`` [N m] of the FMUs: a dimensionless torque output
    times this is the torque in N m.

    Parameters
    ----------
    mass_S, mass_B, mass_tether : float
        End masses at S and B and tether mass [kg], >= 0, total > 0.
    length : float
        Tether length ``L`` [m], > 0.
    semi_major_axis : float
        Orbit semi-major axis ``a`` [m], > 0.
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    float
        ``omega_O^2 I_c`` [N m], with :func:`mean_motion` and :func:`inertia_c`.

    Raises
    ------
    ValueError
        A negative mass, a total mass or length or ``semi_major_axis`` that is not > 0.

    Examples
    --------
    >>> round(torque_scale(100.0, 20.0, 10.0, 1000.0, 7000e3), 2)
    21.53
    """
    return mean_motion(semi_major_axis, mu) ** 2 * inertia_c(mass_S, mass_B, mass_tether, length)


def spin_rate_dimensionless(spin_rate: float, semi_major_axis: float,
                            mu: float = MU_EARTH) -> float:
    """The dimensionless spin rate ``Omega = Omega_perp/omega_O`` of the FMUs, of a spin rate
    in rad/s.

    Parameters
    ----------
    spin_rate : float
        Spin rate ``Omega_perp`` [rad/s] (signed).
    semi_major_axis : float
        Orbit semi-major axis ``a`` [m], > 0.
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    float
        ``Omega`` (dimensionless, in units of the mean motion).

    Raises
    ------
    ValueError
        ``semi_major_axis`` is not > 0.

    Examples
    --------
    >>> round(spin_rate_dimensionless(0.01, 7000e3), 3)
    9.276
    """
    return spin_rate / mean_motion(semi_major_axis, mu)


def spin_rate_rad_s(spin_rate: float, semi_major_axis: float, mu: float = MU_EARTH) -> float:
    """The spin rate in rad/s of the dimensionless ``Omega`` (the inverse of
    :func:`spin_rate_dimensionless`).

    Parameters
    ----------
    spin_rate : float
        ``Omega`` (dimensionless, in units of the mean motion; signed).
    semi_major_axis : float
        Orbit semi-major axis ``a`` [m], > 0.
    mu : float
        Gravitational parameter [m^3/s^2].

    Returns
    -------
    float
        ``Omega_perp = Omega omega_O`` [rad/s].

    Raises
    ------
    ValueError
        ``semi_major_axis`` is not > 0.

    Examples
    --------
    >>> round(spin_rate_rad_s(spin_rate_dimensionless(0.01, 7000e3), 7000e3), 12)
    0.01
    """
    return spin_rate * mean_motion(semi_major_axis, mu)


def orbit_from_altitudes(perigee_altitude: float, apogee_altitude: float,
                         earth_radius: float = EARTH_RADIUS) -> tuple[float, float]:
    """Semi-major axis [m] and eccentricity of the orbit with the given altitudes [m].

    Parameters
    ----------
    perigee_altitude, apogee_altitude : float
        Altitudes of perigee and apogee above the equatorial radius [m].
    earth_radius : float
        The radius the altitudes are measured from [m].

    Returns
    -------
    semi_major_axis : float
        ``a = (r_p + r_a)/2`` [m].
    eccentricity : float
        ``e = (r_a - r_p)/(r_a + r_p)`` (dimensionless).

    Raises
    ------
    ValueError
        Unless ``0 < r_p <= r_a`` (perigee radius, apogee radius).

    Examples
    --------
    >>> a, e = orbit_from_altitudes(372e3, 40872e3)
    >>> round(a / 1e3), round(e, 3)
    (27000, 0.75)
    """
    rp, ra = earth_radius + perigee_altitude, earth_radius + apogee_altitude
    if not 0.0 < rp <= ra:
        raise ValueError(f"need 0 < perigee radius {rp} m <= apogee radius {ra} m")
    return 0.5 * (rp + ra), (ra - rp) / (ra + rp)


def gravity_gradient_factor(eccentricity: float, true_anomaly: float) -> float:
    """The gravity-gradient torque factor of the full model (per unit tau),
    ``K(nu) = 3 ((1 + e cos nu)/(1 - e^2))^3 = 3 (a/r)^3``.

    Parameters
    ----------
    eccentricity : float
        Orbit eccentricity ``e``, in [0, 1).
    true_anomaly : float
        True anomaly ``nu`` [rad].

    Returns
    -------
    float
        ``K(nu)`` (dimensionless); 3 on a circular orbit.

    Raises
    ------
    ValueError
        ``eccentricity`` outside [0, 1).

    Examples
    --------
    >>> gravity_gradient_factor(0.75, 0.0)     # at perigee: 3 (1 + e)^3/(1 - e^2)^3
    192.0
    """
    if not 0.0 <= eccentricity < 1.0:
        raise ValueError(f"eccentricity = {eccentricity}: must be in [0, 1)")
    return 3.0 * ((1.0 + eccentricity * math.cos(true_anomaly)) / (1.0 - eccentricity ** 2)) ** 3


def fast_spin_ratio_at_perigee(spin_rate: float, eccentricity: float) -> float:
    """The smallest fast-spin ratio along the orbit, ``Omega^2/K(0)`` (at perigee): the
    spin-averaged model needs it >> 1.

    Parameters
    ----------
    spin_rate : float
        ``Omega`` (dimensionless, in units of the mean motion).
    eccentricity : float
        Orbit eccentricity, in [0, 1).

    Returns
    -------
    float
        ``Omega^2/K(0)`` (dimensionless), with :func:`gravity_gradient_factor`.

    Raises
    ------
    ValueError
        ``eccentricity`` outside [0, 1).

    Examples
    --------
    >>> round(fast_spin_ratio_at_perigee(8.0, 0.75), 4)
    0.3333
    """
    return spin_rate ** 2 / gravity_gradient_factor(eccentricity, 0.0)


def spin_rate_change_per_orbit(eps: float, inclination: float, eccentricity: float) -> float:
    """The change of the spin rate in one orbit under a constant current with the spin plane
    in the orbit plane, ``Delta Omega = -2 pi eps cos i/(1 - e^2)^(3/2)`` (spec,
    "Electrodynamic torque").

    It is exact in the averaged model while the spin plane stays in the orbit plane, and
    first order in ``eps`` in the full model.

    Parameters
    ----------
    eps : float
        Electrodynamic torque parameter, ``eps_per_ampere * current`` (dimensionless).
    inclination : float
        Orbit inclination ``i`` [rad].
    eccentricity : float
        Orbit eccentricity ``e``, in [0, 1).

    Returns
    -------
    float
        ``Delta Omega`` per orbit (dimensionless spin rate, units of the mean motion).

    Raises
    ------
    ValueError
        ``eccentricity`` outside [0, 1).

    Examples
    --------
    >>> round(spin_rate_change_per_orbit(0.01, 0.0, 0.0), 5)
    -0.06283
    """
    if not 0.0 <= eccentricity < 1.0:
        raise ValueError(f"eccentricity = {eccentricity}: must be in [0, 1)")
    return -2.0 * math.pi * eps * math.cos(inclination) / (1.0 - eccentricity ** 2) ** 1.5


def spinning_tether_parameters(mass_S: float, mass_B: float, mass_tether: float,
                               length: float, perigee_altitude: float,
                               apogee_altitude: float, inclination: float,
                               spin_rate: float, **attitude: float) -> dict[str, float]:
    """FMU start values for a tether given by physical quantities.

    Parameters
    ----------
    mass_S, mass_B, mass_tether : float
        Masses [kg].
    length : float
        Tether length [m].
    perigee_altitude, apogee_altitude : float
        Orbit altitudes above the equatorial radius [m].
    inclination : float
        Orbit inclination [rad].
    spin_rate : float
        Spin rate about ``k_B`` [rad/s] (signed).
    **attitude : float
        ``theta0``, ``beta0``, ``phi0`` [rad] and any other FMU parameter, passed through.

    Returns
    -------
    dict
        Start values for ``SpinningTether`` (drop ``phi0`` for ``SpinPlaneAveraged``).
    """
    a, e = orbit_from_altitudes(perigee_altitude, apogee_altitude)
    values = dict(mass_S=mass_S, mass_B=mass_B, mass_tether=mass_tether, length=length,
                  semi_major_axis=a, eccentricity=e, inclination=inclination,
                  spin_rate0=spin_rate_dimensionless(spin_rate, a))
    values.update(attitude)
    return values
