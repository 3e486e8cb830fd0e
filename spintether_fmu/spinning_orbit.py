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

def orbit_normal(inclination: float, raan: float = 0.0) -> np.ndarray:
    """Unit normal ``ĥ = (sin Ω sin i, −cos Ω sin i, cos i)`` of the orbit plane (inclination
    and node ``raan`` in rad): the spin-plane normal with the spin plane in the orbit plane
    (3-1-3 angles ``θ = Ω, β = i``)."""
    return spin_plane_normal(raan, inclination)


def spin_plane_normal(theta: float, beta: float) -> np.ndarray:
    """``k_B = (sin θ sin β, −cos θ sin β, cos β)`` of the 3-1-3 angles [rad] (the spinning
    models' convention)."""
    return np.array([math.sin(theta) * math.sin(beta), -math.cos(theta) * math.sin(beta),
                     math.cos(beta)])


def normal_angles(normal: Sequence[float]) -> tuple[float, float]:
    """3-1-3 angles ``(θ, β)`` [rad] of a spin-plane normal (any nonzero 3-vector):
    ``β ∈ [0, π]``, ``θ ∈ (−π, π]`` (0 on the ``k_I`` axis).

    Raises
    ------
    ValueError
        If ``normal`` is not a nonzero finite 3-vector.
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
    """Keplerian period ``2π sqrt(a³/μ)`` [s] of the semi-major axis [m]."""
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
