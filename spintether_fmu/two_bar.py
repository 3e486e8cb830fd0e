"""Physical-parameter constructors for the two-bar and one-bar tether models
(``TwoBarTether``, ``OneBarTether``; spec: ``two_bar.md``).

The FMUs take the paper's dimensionless groups; these functions compute them from masses,
lengths and currents, so that a physical case can be set exactly and its numbers explained.

>>> p = prosed()
>>> round(p.Lambda, 4), round(p.delta1, 3), round(p.delta2, 4)
(0.3333, 0.49, 0.098)
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

# Earth's gravitational parameter mu [m^3/s^2], geomagnetic dipole strength mu_m [T m^3]
# (declared once, in fmu_src/common/constants.toml)
from .constants import DIPOLE_MOMENT_EARTH, MU_EARTH

__all__ = ["MU_EARTH", "DIPOLE_MOMENT_EARTH", "TwoBarParameters", "two_bar_parameters",
           "eps_from_current", "current_from_eps", "prosed", "uniform_tether",
           "lateral_frequency", "critical_length_ratio"]


def _positive(**values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r} must be a finite number > 0")


def _non_negative(**values: float) -> None:
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} = {value!r} must be a finite number >= 0")


@dataclass(frozen=True)
class TwoBarParameters:
    """The dimensionless groups of a two-bar tether, and where they came from.

    Attributes
    ----------
    Lambda : float
        ``L1/L``, length ratio of the inner bar.
    delta1, delta2 : float
        ``m1/m_B``, ``m2/m_B``.
    mass_ratio : float
        ``delta = m_T/m_B`` (tether to end mass).
    L1, L2 : float
        Bar lengths [m].
    m1, m2, m_B : float
        Masses [kg].
    """

    Lambda: float
    delta1: float
    delta2: float
    mass_ratio: float
    L1: float
    L2: float
    m1: float
    m2: float
    m_B: float

    def fmu_parameters(self) -> dict[str, float]:
        """The ``TwoBarTether`` parameters to pass to an FMU."""
        return {"Lambda": self.Lambda, "delta1": self.delta1, "delta2": self.delta2}

    def explain(self) -> str:
        return (f"L1 = {self.L1:g} m, L2 = {self.L2:g} m -> Lambda = L1/(L1+L2) = "
                f"{self.Lambda:.6g}; m1 = {self.m1:g} kg, m2 = {self.m2:g} kg, "
                f"m_B = {self.m_B:g} kg -> delta1 = m1/m_B = {self.delta1:.6g}, delta2 = "
                f"m2/m_B = {self.delta2:.6g} (tether/end mass {self.mass_ratio:.6g})")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def two_bar_parameters(L1: float, L2: float, m1: float, m2: float, m_B: float
                       ) -> TwoBarParameters:
    """Dimensionless groups from bar lengths [m] and masses [kg].

    Parameters
    ----------
    L1, L2 : float
        Lengths of the inner bar OT and the outer bar TB [m], > 0.
    m1, m2 : float
        Their masses [kg], >= 0, not both zero.
    m_B : float
        End mass at B [kg], > 0.
    """
    _positive(L1=L1, L2=L2, m_B=m_B)
    _non_negative(m1=m1, m2=m2)
    if m1 + m2 == 0:
        raise ValueError("m1 + m2 = 0: at least one bar must have mass")
    return TwoBarParameters(Lambda=L1 / (L1 + L2), delta1=m1 / m_B, delta2=m2 / m_B,
                            mass_ratio=(m1 + m2) / m_B, L1=L1, L2=L2, m1=m1, m2=m2, m_B=m_B)


def eps_from_current(current: float, f_e: float, tether_mass: float, end_mass: float,
                     dipole_moment: float = DIPOLE_MOMENT_EARTH, mu: float = MU_EARTH
                     ) -> float:
    """The paper's ``eps = 3 f_e I_m mu_m / ((m_T + 3 m_B) mu)`` of one bar.

    Parameters
    ----------
    current : float
        Length-averaged current ``I_m`` of the bar [A]; > 0 in generator (drag) mode.
    f_e : float
        Torque factor of the current profile (1/2 uniform, 1/3 zero at the outer end,
        2/3 zero at the inner end).
    tether_mass, end_mass : float
        ``m_T`` and ``m_B`` [kg].
    dipole_moment : float
        ``mu_m`` [T m^3].
    mu : float
        Gravitational parameter [m^3/s^2].

    Notes
    -----
    ``eps`` does not depend on the orbit radius: the dipole field and the gravity gradient
    both fall off as ``1/a^3``.
    """
    _positive(tether_mass=tether_mass, end_mass=end_mass, dipole_moment=dipole_moment, mu=mu)
    if not (0.0 < f_e <= 1.0):
        raise ValueError(f"f_e = {f_e!r} must be in (0, 1]")
    if not math.isfinite(current):
        raise ValueError(f"current = {current!r} must be finite")
    return 3.0 * f_e * current * dipole_moment / ((tether_mass + 3.0 * end_mass) * mu)


def current_from_eps(eps: float, f_e: float, tether_mass: float, end_mass: float,
                     dipole_moment: float = DIPOLE_MOMENT_EARTH, mu: float = MU_EARTH
                     ) -> float:
    """The averaged current [A] that gives ``eps`` (inverse of :func:`eps_from_current`)."""
    return eps / eps_from_current(1.0, f_e, tether_mass, end_mass, dipole_moment, mu)


def prosed(rounded: bool = True) -> TwoBarParameters:
    """ProSEDS: 5 km conductive (2 kg/km) + 10 km inert (0.2 kg/km), 20.4 kg end mass.

    ``rounded=True`` gives the paper's ``delta1 = 0.49, delta2 = 0.098`` (which reproduce
    its periodic-solution coefficients); ``False`` the exact ``10/20.4, 2/20.4`` (which
    reproduce its frequencies omega_2*, omega_4*).
    """
    p = two_bar_parameters(5e3, 10e3, 10.0, 2.0, 20.4)
    if rounded:
        return TwoBarParameters(**{**p.as_dict(), "delta1": 0.49, "delta2": 0.098})
    return p


def uniform_tether(mass_ratio: float, length: float = 1.0) -> TwoBarParameters:
    """A uniform conductive tether of tether/end mass ratio ``delta``: ``Lambda = 1/2``,
    ``delta1 = delta2 = delta/2`` (use ``f_e = 1/2`` and ``eps1 = eps2``)."""
    _positive(mass_ratio=mass_ratio, length=length)
    return two_bar_parameters(length / 2, length / 2, mass_ratio / 2, mass_ratio / 2, 1.0)


def lateral_frequency(Lambda: float, delta1: float, delta2: float) -> float:
    """``omega_2`` of the spec (the in-plane lateral frequency over the orbital rate);
    the out-of-plane one is ``sqrt(1 + omega_2**2)``."""
    if not 0 < Lambda < 1:
        raise ValueError(f"Lambda = {Lambda!r} must be in (0, 1)")
    _non_negative(delta1=delta1, delta2=delta2)
    num = 3 * (6 + 2 * delta2 + Lambda * delta2) * ((3 * delta2 + 2 * delta1) * Lambda
                                                    + 3 * delta2 + 6)
    den = Lambda * (1 - Lambda) * (3 * delta2 ** 2 + (12 + 4 * delta1) * delta2
                                   + 12 * delta1)
    if den == 0:
        raise ValueError("delta1 = delta2 = 0: no lateral mode")
    return math.sqrt(num / den)


def critical_length_ratio(delta1: float, delta2: float) -> float:
    """``Lambda*`` minimizing the lateral frequencies (the spec's closed form)."""
    _non_negative(delta1=delta1, delta2=delta2)
    if 2 * delta2 + delta1 == 0:
        raise ValueError("delta1 = delta2 = 0: no lateral mode")
    return (-delta2 - 3 + math.sqrt(3 * delta2 ** 2 + 12 * delta2 + 9 + delta1 * delta2
                                    + 3 * delta1)) / (2 * delta2 + delta1)
