"""Physical-parameter constructors for the coupled orbit-attitude model
``SpinningTetherOrbit`` (spec: ``orbital_maneuvering.md``): altitudes in km, angles in
degrees, currents in amperes, turned into the FMU's SI / radian parameters.

>>> p = spinning_orbit_parameters(altitude_km=700, inclination_deg=60)
>>> round(p["semi_major_axis0"] / 1e3, 3), round(math.degrees(p["beta0"]), 6)
(7078.137, 60.0)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .constants import EARTH_RADIUS, J2_EARTH, MU_EARTH

__all__ = ["J2_EARTH", "orbit_normal", "normal_angles", "spin_plane_normal",
           "spinning_orbit_parameters", "orbital_period"]

#: Earth's oblateness coefficient J2 [1], the value of the specs
#: (:data:`spintether_fmu.constants.J2_EARTH`)
J2_EARTH: float

def orbit_normal(inclination: float, raan: float = 0.0) -> np.ndarray:
    """The unit normal ``ĥ = (sin Ω sin i, −cos Ω sin i, cos i)`` of the orbit plane, in the
    inertial frame: the spin-plane normal with the spin plane in the orbit plane (3-1-3
    angles ``θ = Ω, β = i``).

    Parameters
    ----------
    inclination : float
        Orbit inclination ``i`` [rad].
    raan : float, optional
        Right ascension of the ascending node ``Ω`` [rad] (default 0).

    Returns
    -------
    numpy.ndarray
        The unit 3-vector ``ĥ``.

    Examples
    --------
    >>> orbit_normal(math.radians(60.0)).round(4)
    array([ 0.   , -0.866,  0.5  ])
    """
    return spin_plane_normal(raan, inclination)


def spin_plane_normal(theta: float, beta: float) -> np.ndarray:
    """The spin-plane normal ``k_B = (sin θ sin β, −cos θ sin β, cos β)`` of the 3-1-3 angles
    (the spinning models' convention), in the inertial frame.

    Parameters
    ----------
    theta : float
        First 3-1-3 angle ``θ`` [rad] (the node of the spin plane).
    beta : float
        Second 3-1-3 angle ``β`` [rad] (the tilt of the spin plane from the equator).

    Returns
    -------
    numpy.ndarray
        The unit 3-vector ``k_B``.

    Examples
    --------
    >>> spin_plane_normal(0.0, 0.0)
    array([ 0., -0.,  1.])
    """
    return np.array([math.sin(theta) * math.sin(beta), -math.cos(theta) * math.sin(beta),
                     math.cos(beta)])


def normal_angles(normal: Sequence[float]) -> tuple[float, float]:
    """The 3-1-3 angles ``(θ, β)`` [rad] of a spin-plane normal (the inverse of
    :func:`spin_plane_normal`).

    Parameters
    ----------
    normal : sequence of float
        Any nonzero finite 3-vector (normalized here).

    Returns
    -------
    theta : float
        ``θ ∈ (−π, π]`` [rad]; 0 when ``normal`` lies on the ``k_I`` axis.
    beta : float
        ``β ∈ [0, π]`` [rad].

    Raises
    ------
    ValueError
        If ``normal`` is not a nonzero finite 3-vector.

    Examples
    --------
    >>> theta, beta = normal_angles([0.0, -1.0, 1.0])
    >>> theta, round(math.degrees(beta), 6)
    (0.0, 45.0)
    """
    k = np.asarray(normal, float)
    norm = float(np.linalg.norm(k)) if k.shape == (3,) else 0.0
    if not (math.isfinite(norm) and norm > 0.0):
        raise ValueError(f"normal = {normal!r}: must be a nonzero finite 3-vector")
    k = k / norm
    beta = math.atan2(math.hypot(k[0], k[1]), k[2])
    theta = math.atan2(k[0], -k[1] + 0.0) if math.hypot(k[0], k[1]) > 0.0 else 0.0
    return theta, beta


def orbital_period(semi_major_axis: float, mu: float = MU_EARTH) -> float:
    """The Keplerian period ``2π sqrt(a³/μ)`` [s] of an orbit.

    Parameters
    ----------
    semi_major_axis : float
        Semi-major axis ``a`` [m], > 0.
    mu : float, optional
        Gravitational parameter ``μ`` [m^3/s^2] (default Earth's).

    Returns
    -------
    float
        The period [s].

    Raises
    ------
    ValueError
        ``semi_major_axis`` is not > 0.

    Examples
    --------
    >>> round(orbital_period(7078137.0) / 60, 2)     # 700 km altitude [min]
    98.77
    """
    if not semi_major_axis > 0.0:
        raise ValueError(f"semi_major_axis = {semi_major_axis} m: must be > 0")
    return 2.0 * math.pi * math.sqrt(semi_major_axis ** 3 / mu)


def spinning_orbit_parameters(*, altitude_km: float = 700.0, eccentricity: float = 0.0,
                              inclination_deg: float = 60.0, raan_deg: float = 0.0,
                              arg_perigee_deg: float = 0.0, true_anomaly_deg: float = 0.0,
                              mass_S: float = 100.0, mass_B: float = 20.0,
                              mass_tether: float = 10.0, length_km: float = 5.0,
                              spin_rate: float = 20.0,
                              spin_plane: str | Sequence[float] = "orbit",
                              phi_deg: float = 0.0, current_limit: float = 1.0,
                              j2: bool = False, **extra: float) -> dict[str, float]:
    """FMU parameters of ``SpinningTetherOrbit`` from the quantities people write.

    Parameters
    ----------
    altitude_km : float
        Altitude of the initial semi-major axis above the equatorial radius [km]
        (``a0 = R_E + altitude``; for a circular orbit, the altitude).
    eccentricity : float
        Initial osculating eccentricity.
    inclination_deg, raan_deg, arg_perigee_deg, true_anomaly_deg : float
        Initial osculating angles [deg].
    mass_S, mass_B, mass_tether : float
        Masses [kg] (the spec's example: 100, 20, 10).
    length_km : float
        Tether length [km] (example: 5).
    spin_rate : float
        Initial spin rate ``Ω = Ω⊥/ω_0`` (dimensionless, per unit τ; signed).
    spin_plane : "orbit" or 3-vector or (theta_deg, beta_deg) as a 2-sequence
        ``"orbit"``: the spin plane in the orbit plane; a 3-vector: the inertial spin-plane
        normal; a pair: its 3-1-3 angles in degrees.
    phi_deg : float
        Initial spin phase [deg].
    current_limit : float
        Peak-current bound ``I_max`` [A].
    j2 : bool
        Include Earth's J2 (``J2_EARTH``).
    **extra : float
        Any other FMU parameter (SI / rad), passed through.

    Returns
    -------
    dict
        Start values for ``SpinningTetherOrbit``.

    Raises
    ------
    ValueError
        For a non-positive altitude or length, or a spin plane that is not understood.
    """
    if not altitude_km > 0.0:
        raise ValueError(f"altitude_km = {altitude_km}: must be > 0")
    if not length_km > 0.0:
        raise ValueError(f"length_km = {length_km}: must be > 0")
    inc, raan = math.radians(inclination_deg), math.radians(raan_deg)
    if isinstance(spin_plane, str):
        if spin_plane != "orbit":
            raise ValueError(f"spin_plane = {spin_plane!r}: use 'orbit', a normal vector "
                             "[x, y, z] or angles (theta_deg, beta_deg)")
        theta, beta = raan, inc
    elif len(spin_plane) == 3:
        theta, beta = normal_angles(spin_plane)
    elif len(spin_plane) == 2:
        theta, beta = (math.radians(float(a)) for a in spin_plane)
    else:
        raise ValueError(f"spin_plane = {spin_plane!r}: a normal vector has 3 components, "
                         "angles (theta_deg, beta_deg) 2")
    values = dict(semi_major_axis0=EARTH_RADIUS + 1e3 * altitude_km,
                  eccentricity0=float(eccentricity), inclination0=inc, raan0=raan,
                  arg_perigee0=math.radians(arg_perigee_deg),
                  true_anomaly0=math.radians(true_anomaly_deg), mass_S=float(mass_S),
                  mass_B=float(mass_B), mass_tether=float(mass_tether),
                  length=1e3 * length_km, theta0=theta, beta0=beta,
                  phi0=math.radians(phi_deg), spin_rate0=float(spin_rate),
                  current_limit=float(current_limit), j2=J2_EARTH if j2 else 0.0)
    values.update(extra)
    return values
