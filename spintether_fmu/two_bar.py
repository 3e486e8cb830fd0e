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

from .constants import DIPOLE_MOMENT_EARTH, MU_EARTH

#: Earth's gravitational parameter mu [m^3/s^2] (:data:`spintether_fmu.constants.MU_EARTH`)
MU_EARTH: float
#: geomagnetic dipole strength mu_m [T m^3]
#: (:data:`spintether_fmu.constants.DIPOLE_MOMENT_EARTH`)
DIPOLE_MOMENT_EARTH: float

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
        """The parameters of the ``TwoBarTether`` FMU set by these groups.

        Returns
        -------
        dict of str to float
            ``Lambda``, ``delta1`` and ``delta2`` (dimensionless), by FMU variable name.

        Examples
        --------
        >>> prosed().fmu_parameters()
        {'Lambda': 0.3333333333333333, 'delta1': 0.49, 'delta2': 0.098}
        """
        return {"Lambda": self.Lambda, "delta1": self.delta1, "delta2": self.delta2}

    def explain(self) -> str:
        """How the groups follow from the lengths and masses, as one line of text.

        Returns
        -------
        str
            The lengths [m] and masses [kg], and ``Lambda``, ``delta1``, ``delta2`` and the
            tether/end mass ratio computed from them.

        Examples
        --------
        >>> print(two_bar_parameters(5e3, 10e3, 10.0, 2.0, 20.4).explain())  # doctest: +ELLIPSIS
        L1 = 5000 m, L2 = 10000 m -> Lambda = L1/(L1+L2) = 0.333333; ...
        """
        return (f"L1 = {self.L1:g} m, L2 = {self.L2:g} m -> Lambda = L1/(L1+L2) = "
                f"{self.Lambda:.6g}; m1 = {self.m1:g} kg, m2 = {self.m2:g} kg, "
                f"m_B = {self.m_B:g} kg -> delta1 = m1/m_B = {self.delta1:.6g}, delta2 = "
                f"m2/m_B = {self.delta2:.6g} (tether/end mass {self.mass_ratio:.6g})")

    def as_dict(self) -> dict[str, float]:
        """Every field, by name (for reports and for building a modified copy).

        Returns
        -------
        dict of str to float
            ``Lambda``, ``delta1``, ``delta2``, ``mass_ratio``, ``L1``, ``L2`` [m], ``m1``,
            ``m2``, ``m_B`` [kg].

        Examples
        --------
        >>> list(prosed().as_dict())[:3]
        ['Lambda', 'delta1', 'delta2']
        """
        return asdict(self)


def two_bar_parameters(L1: float, L2: float, m1: float, m2: float, m_B: float
                       ) -> TwoBarParameters:
    """The dimensionless groups of a two-bar tether from its bar lengths [m] and masses [kg].

    Parameters
    ----------
    L1, L2 : float
        Lengths of the inner bar OT and the outer bar TB [m], > 0.
    m1, m2 : float
        Their masses [kg], >= 0, not both zero.
    m_B : float
        End mass at B [kg], > 0.

    Returns
    -------
    TwoBarParameters
        ``Lambda = L1/(L1 + L2)``, ``delta1 = m1/m_B``, ``delta2 = m2/m_B``,
        ``mass_ratio = (m1 + m2)/m_B``, with the inputs.

    Raises
    ------
    ValueError
        A length or ``m_B`` not finite and > 0, a bar mass not finite and >= 0, or
        ``m1 + m2 = 0``.

    Examples
    --------
    >>> two_bar_parameters(5e3, 10e3, 10.0, 2.0, 20.4).delta1
    0.4901960784313726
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
    """The paper's electrodynamic torque parameter ``eps = 3 f_e I_m mu_m / ((m_T + 3 m_B) mu)``
    of one bar (dimensionless).

    Parameters
    ----------
    current : float
        Length-averaged current ``I_m`` of the bar [A]; > 0 in generator (drag) mode.
    f_e : float
        Torque factor of the current profile (1/2 uniform, 1/3 zero at the outer end,
        2/3 zero at the inner end), in (0, 1].
    tether_mass, end_mass : float
        ``m_T`` and ``m_B`` [kg], > 0.
    dipole_moment : float
        ``mu_m`` [T m^3], > 0.
    mu : float
        Gravitational parameter [m^3/s^2], > 0.

    Returns
    -------
    float
        ``eps`` (dimensionless; the sign of ``current``).

    Raises
    ------
    ValueError
        A mass, ``dipole_moment`` or ``mu`` not finite and > 0, ``f_e`` outside (0, 1], or
        a non-finite ``current``.

    Notes
    -----
    ``eps`` does not depend on the orbit radius: the dipole field and the gravity gradient
    both fall off as ``1/a^3``.

    Examples
    --------
    >>> round(eps_from_current(1.0, 0.5, tether_mass=12.0, end_mass=20.4), 4)
    0.4113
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
    """The length-averaged current [A] that gives a torque parameter ``eps`` (the inverse of
    :func:`eps_from_current`).

    Parameters
    ----------
    eps : float
        The wanted ``eps`` (dimensionless).
    f_e : float
        Torque factor of the current profile, in (0, 1].
    tether_mass, end_mass : float
        ``m_T`` and ``m_B`` [kg], > 0.
    dipole_moment : float
        ``mu_m`` [T m^3], > 0.
    mu : float
        Gravitational parameter [m^3/s^2], > 0.

    Returns
    -------
    float
        ``I_m`` [A].

    Raises
    ------
    ValueError
        As :func:`eps_from_current` for ``f_e``, the masses, ``dipole_moment`` and ``mu``
        (``eps`` itself is not checked).

    Examples
    --------
    >>> eps = eps_from_current(2.0, 0.5, 12.0, 20.4)
    >>> round(current_from_eps(eps, 0.5, 12.0, 20.4), 12)
    2.0
    """
    return eps / eps_from_current(1.0, f_e, tether_mass, end_mass, dipole_moment, mu)


def prosed(rounded: bool = True) -> TwoBarParameters:
    """The ProSEDS tether: 5 km conductive (2 kg/km) + 10 km inert (0.2 kg/km), 20.4 kg end
    mass.

    Parameters
    ----------
    rounded : bool, optional
        True (default): the paper's ``delta1 = 0.49, delta2 = 0.098`` (which reproduce its
        periodic-solution coefficients); False: the exact ``10/20.4, 2/20.4`` (which
        reproduce its frequencies omega_2*, omega_4*).

    Returns
    -------
    TwoBarParameters
        ``Lambda = 1/3``; the other fields from the exact masses and lengths.

    Examples
    --------
    >>> round(prosed(rounded=False).delta2, 6)
    0.098039
    """
    p = two_bar_parameters(5e3, 10e3, 10.0, 2.0, 20.4)
    if rounded:
        return TwoBarParameters(**{**p.as_dict(), "delta1": 0.49, "delta2": 0.098})
    return p


def uniform_tether(mass_ratio: float, length: float = 1.0) -> TwoBarParameters:
    """A uniform conductive tether as two equal bars: ``Lambda = 1/2``,
    ``delta1 = delta2 = delta/2`` (use ``f_e = 1/2`` and ``eps1 = eps2``).

    Parameters
    ----------
    mass_ratio : float
        ``delta = m_T/m_B``, tether to end mass, > 0.
    length : float, optional
        Total length [m], > 0 (default 1; the groups do not depend on it).

    Returns
    -------
    TwoBarParameters
        With ``m_B = 1`` kg.

    Raises
    ------
    ValueError
        ``mass_ratio`` or ``length`` not finite and > 0.

    Examples
    --------
    >>> uniform_tether(0.5).fmu_parameters()
    {'Lambda': 0.5, 'delta1': 0.25, 'delta2': 0.25}
    """
    _positive(mass_ratio=mass_ratio, length=length)
    return two_bar_parameters(length / 2, length / 2, mass_ratio / 2, mass_ratio / 2, 1.0)


def lateral_frequency(Lambda: float, delta1: float, delta2: float) -> float:
    """The in-plane lateral frequency ``omega_2`` of the spec, over the orbital rate; the
    out-of-plane one is ``sqrt(1 + omega_2**2)``.

    Parameters
    ----------
    Lambda : float
        ``L1/L``, length ratio of the inner bar, in (0, 1).
    delta1, delta2 : float
        ``m1/m_B``, ``m2/m_B``, >= 0, not both zero.

    Returns
    -------
    float
        ``omega_2`` (dimensionless, in units of the orbital rate).

    Raises
    ------
    ValueError
        ``Lambda`` outside (0, 1), a negative or non-finite ``delta``, or
        ``delta1 = delta2 = 0``.

    Examples
    --------
    >>> round(lateral_frequency(0.5, 0.25, 0.25), 4)
    9.5435
    """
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
    """The length ratio ``Lambda*`` that minimizes the lateral frequencies (the spec's closed
    form).

    Parameters
    ----------
    delta1, delta2 : float
        ``m1/m_B``, ``m2/m_B``, >= 0, not both zero.

    Returns
    -------
    float
        ``Lambda*`` (dimensionless).

    Raises
    ------
    ValueError
        A negative or non-finite ``delta``, or ``delta1 = delta2 = 0``.

    Examples
    --------
    >>> round(critical_length_ratio(0.49, 0.098), 4)
    0.475
    """
    _non_negative(delta1=delta1, delta2=delta2)
    if 2 * delta2 + delta1 == 0:
        raise ValueError("delta1 = delta2 = 0: no lateral mode")
    return (-delta2 - 3 + math.sqrt(3 * delta2 ** 2 + 12 * delta2 + 9 + delta1 * delta2
                                    + 3 * delta1)) / (2 * delta2 + delta1)
