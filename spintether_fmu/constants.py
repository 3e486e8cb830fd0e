"""Physical constants, read from their one declaration ``fmu_src/common/constants.toml``.

The FMUs get the same values: the build writes the file into every FMU's
``sources/constants.h`` (:func:`spintether_fmu.codegen.constants_header`), and a model's
``variables.toml`` refers to a constant by name. The physical-parameter modules
(:mod:`spintether_fmu.two_bar`, :mod:`spintether_fmu.spinning`,
:mod:`spintether_fmu.formation`) re-export the ones they use.

>>> from spintether_fmu.constants import CONSTANTS, MU_EARTH
>>> MU_EARTH == CONSTANTS["MU_EARTH"].value
True
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path

__all__ = ["Constant", "ConstantsError", "read_constants", "format_number", "substitute",
           "CONSTANTS", "MU_EARTH", "DIPOLE_MOMENT_EARTH", "EARTH_ROTATION_RATE",
           "EARTH_RADIUS", "J2_EARTH"]

#: where the constants are declared, relative to the FMU sources' root (``fmu_src/``)
CONSTANTS_FILE = Path("common") / "constants.toml"
_NAME = re.compile(r"^[A-Z][A-Z0-9_]*$")
_REFERENCE = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")


class ConstantsError(ValueError):
    """A malformed ``constants.toml``, or a reference to a constant it does not declare."""


@dataclass(frozen=True)
class Constant:
    """One physical constant of ``common/constants.toml``.

    Parameters
    ----------
    name : str
        Its name, a C macro name (upper case, digits, underscores), e.g. ``"MU_EARTH"``.
    value : float
        Its value, in ``unit``.
    unit : str
        Its unit, in the FMI unit syntax of the declarations (e.g. ``"m3/s2"``).
    description : str
        What it is.

    Examples
    --------
    >>> from spintether_fmu.constants import CONSTANTS
    >>> CONSTANTS["EARTH_RADIUS"].unit
    'm'
    """
    name: str
    value: float
    unit: str
    description: str


def read_constants(src_root: str | Path) -> dict[str, Constant]:
    """The physical constants declared in ``<src_root>/common/constants.toml``, checked.

    Parameters
    ----------
    src_root : str or pathlib.Path
        The root of the FMU sources (the folder holding ``common/``).

    Returns
    -------
    dict of str to Constant
        The constants by name, in the file's order.

    Raises
    ------
    ConstantsError
        The file is not valid TOML, a table is not named like a C macro, lacks or adds a
        key besides ``value``, ``unit`` and ``description``, or its value is not a finite
        number.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> from spintether_fmu.registry import source_root
    >>> read_constants(source_root())["MU_EARTH"].unit
    'm3/s2'
    """
    path = Path(src_root) / CONSTANTS_FILE
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConstantsError(f"{path}: {exc}") from exc
    found = {}
    for name, entry in data.items():
        where = f"{path}: [{name}]"
        if not _NAME.match(name) or not isinstance(entry, dict):
            raise ConstantsError(f"{where}: a constant is a table named like a C macro "
                                 "(upper case, digits, underscores)")
        if set(entry) != {"value", "unit", "description"}:
            raise ConstantsError(f"{where}: needs exactly value, unit and description")
        value = entry["value"]
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value):
            raise ConstantsError(f"{where}: value {value!r} is not a finite number")
        found[name] = Constant(name, float(value), str(entry["unit"]),
                               str(entry["description"]))
    return found


def format_number(x: float) -> str:
    """The shortest text that reads back as ``x`` exactly, in both C and Python syntax.

    Parameters
    ----------
    x : float
        A finite number.

    Returns
    -------
    str
        ``repr(x)`` when ``1e-4 <= |x| < 1e7`` or ``x == 0``, else the shortest exact
        exponent form.

    Examples
    --------
    >>> format_number(2.5e14)
    '2.5e+14'
    >>> format_number(1234567.0)
    '1234567.0'
    """
    if 1e-4 <= abs(x) < 1e7 or x == 0.0:
        return repr(x)
    for digits in range(17):
        text = f"{x:.{digits}e}"
        if float(text) == x:
            return text
    return repr(x)


def substitute(text: str, constants: dict[str, Constant], where: str) -> str:
    """A text with every ``${NAME}`` replaced by the value of the constant ``NAME``
    (:func:`format_number`).

    Parameters
    ----------
    text : str
        A description or README that may refer to constants.
    constants : dict of str to Constant
        The constants, by name.
    where : str
        Where ``text`` comes from, for the error message (e.g. a file name).

    Returns
    -------
    str
        ``text`` with the references replaced.

    Raises
    ------
    ConstantsError
        ``text`` refers to a name that is not in ``constants``.

    Examples
    --------
    >>> substitute("g = ${G0} m/s2", {"G0": Constant("G0", 9.80665, "m/s2", "gravity")},
    ...            "example")
    'g = 9.80665 m/s2'
    """
    def value(match: re.Match) -> str:
        name = match.group(1)
        if name not in constants:
            raise ConstantsError(f"{where}: ${{{name}}} is not a constant of "
                                 f"{CONSTANTS_FILE} (known: {', '.join(sorted(constants))})")
        return format_number(constants[name].value)

    return _REFERENCE.sub(value, text)


_VALUES = {"MU_EARTH", "DIPOLE_MOMENT_EARTH", "EARTH_ROTATION_RATE", "EARTH_RADIUS",
           "J2_EARTH"}
_installed: dict[str, Constant] = {}

# The names below are read on first use (module __getattr__); the annotations only
# document them.
#: every constant of the installed sources, by name (a new dict at each access)
CONSTANTS: dict[str, Constant]
#: Earth's gravitational parameter mu [m^3/s^2]
MU_EARTH: float
#: strength mu_m of the geomagnetic dipole [T m^3]
DIPOLE_MOMENT_EARTH: float
#: Earth's sidereal rotation rate [rad/s]
EARTH_ROTATION_RATE: float
#: Earth's equatorial radius [m]
EARTH_RADIUS: float
#: Earth's oblateness coefficient J2 [1]
J2_EARTH: float


def __getattr__(name: str):
    """``CONSTANTS`` (every constant of the installed sources, by name) and the values
    ``MU_EARTH`` [m^3/s^2], ``DIPOLE_MOMENT_EARTH`` [T m^3], ``EARTH_ROTATION_RATE``
    [rad/s], ``EARTH_RADIUS`` [m], ``J2_EARTH`` [1], read on first use (so that importing this module has no
    side effect: the declaration reader imports it while the registry is being set up)."""
    if name != "CONSTANTS" and name not in _VALUES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    if not _installed:
        from .registry import source_root

        _installed.update(read_constants(source_root()))
    if name == "CONSTANTS":
        return dict(_installed)
    if name not in _installed:
        raise ConstantsError(f"{CONSTANTS_FILE} does not declare {name}")
    return _installed[name].value
