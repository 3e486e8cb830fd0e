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
    name: str
    value: float
    unit: str
    description: str


def read_constants(src_root: str | Path) -> dict[str, Constant]:
    """The constants declared in ``<src_root>/common/constants.toml``, by name."""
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
    """The shortest text that reads back as ``x`` exactly, in C and Python syntax
    (``2.5e+14``, ``1234567.0``)."""
    if 1e-4 <= abs(x) < 1e7 or x == 0.0:
        return repr(x)
    for digits in range(17):
        text = f"{x:.{digits}e}"
        if float(text) == x:
            return text
    return repr(x)


def substitute(text: str, constants: dict[str, Constant], where: str) -> str:
    """``text`` with every ``${NAME}`` replaced by the value of constant ``NAME``."""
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
