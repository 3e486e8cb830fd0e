"""Unit strings of the declarations (``"m/s2"``, ``"kg.km2"``, ``"1/A"``) and their SI base
units, for ``modelDescription.xml``'s ``UnitDefinitions``; quantities written with a unit
(``"50 deg"``, ``"2 km"``) in scenario files and on the command line."""

from __future__ import annotations

import math
import re

__all__ = ["UnitError", "parse_unit", "parse_quantity", "units_like", "per_time",
           "display_unit", "BASE_UNITS"]

#: the base units of FMI ``BaseUnit`` elements (SI, with rad), in their order there
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# atom -> (factor, {base unit: exponent})
_ATOMS: dict[str, tuple[float, dict[str, int]]] = {
    "1": (1.0, {}),
    "kg": (1.0, {"kg": 1}), "m": (1.0, {"m": 1}), "s": (1.0, {"s": 1}),
    "A": (1.0, {"A": 1}), "rad": (1.0, {"rad": 1}), "K": (1.0, {"K": 1}),
    "km": (1e3, {"m": 1}), "g": (1e-3, {"kg": 1}), "deg": (0.017453292519943295, {"rad": 1}),
    "N": (1.0, {"kg": 1, "m": 1, "s": -2}),
    "J": (1.0, {"kg": 1, "m": 2, "s": -2}),
    "T": (1.0, {"kg": 1, "s": -2, "A": -1}),
}
_TOKEN = re.compile(r"^([A-Za-z]+|1)(-?\d+)?$")


class UnitError(ValueError):
    """A unit string the declaration format does not know."""


def parse_unit(unit: str) -> tuple[float, dict[str, int]]:
    """The factor and SI base-unit exponents of a unit string such as ``"kg.km2/s"``.

    Numerator and denominator are separated by one ``/``; factors by ``.``; an integer
    after an atom is its exponent (``m2``, ``s-2``). The atoms are 1, kg, g, m, km, s, A,
    K, rad, deg, N, J and T.

    Parameters
    ----------
    unit : str
        The unit string (``"1"``: dimensionless).

    Returns
    -------
    factor : float
        The value in base units of one ``unit`` (e.g. 1e6 for ``km2``).
    exponents : dict of str to int
        The nonzero exponent of each base unit of :data:`BASE_UNITS`.

    Raises
    ------
    UnitError
        More than one ``/``, an empty part, or an unknown atom (the message lists them).

    Examples
    --------
    >>> parse_unit("kg.km2/s")
    (1000000.0, {'kg': 1, 'm': 2, 's': -1})
    """
    parts = unit.split("/")
    if len(parts) > 2 or not all(parts):
        raise UnitError(f"unit {unit!r}: use at most one '/' between non-empty parts")
    factor, exps = 1.0, {}
    for sign, part in zip((1, -1), parts):
        for token in part.split("."):
            match = _TOKEN.match(token)
            if not match or match.group(1) not in _ATOMS:
                raise UnitError(f"unit {unit!r}: unknown factor {token!r} "
                                f"(known: {', '.join(sorted(_ATOMS))})")
            atom_factor, atom_exps = _ATOMS[match.group(1)]
            power = sign * int(match.group(2) or 1)
            factor *= atom_factor ** power
            for base, e in atom_exps.items():
                exps[base] = exps.get(base, 0) + e * power
    return factor, {b: e for b, e in exps.items() if e}


def _format(exps: dict[str, int]) -> str:
    num = [b + (str(e) if e != 1 else "") for b, e in exps.items() if e > 0]
    den = [b + (str(-e) if e != -1 else "") for b, e in exps.items() if e < 0]
    text = ".".join(num) or "1"
    return text + ("/" + ".".join(den) if den else "")


def per_time(unit: str, time_unit: str) -> str:
    """The unit of the time derivative ``d(unit)/d(FMU time)``: unchanged when FMU time is
    dimensionless.

    Parameters
    ----------
    unit : str
        The unit of the differentiated variable.
    time_unit : str
        The unit of the FMU's time (``"1"`` when dimensionless, e.g. orbital time).

    Returns
    -------
    str
        ``unit`` divided by ``time_unit``, raising the exponent of ``time_unit`` when the
        denominator already has it.

    Examples
    --------
    >>> per_time("rad", "s"), per_time("m/s", "s"), per_time("rad", "1")
    ('rad/s', 'm/s2', 'rad')
    """
    if time_unit == "1":
        return unit
    if unit == "1":
        return "1/" + time_unit
    if "/" not in unit:
        return f"{unit}/{time_unit}"
    num, den = unit.split("/")
    tokens = den.split(".")
    for k, token in enumerate(tokens):
        match = _TOKEN.match(token)
        if match and match.group(1) == time_unit:
            tokens[k] = time_unit + str(int(match.group(2) or 1) + 1)
            return f"{num}/{'.'.join(tokens)}"
    return f"{num}/{den}.{time_unit}"


_QUANTITY = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S.*?)?\s*$")


def units_like(unit: str) -> list[str]:
    """The single-atom unit suffixes that convert to ``unit`` (same dimension), for messages
    and quantities such as ``"50 deg"``.

    Parameters
    ----------
    unit : str
        A unit string.

    Returns
    -------
    list of str
        The atoms of the same base-unit exponents (``"rad"`` -> ``['rad', 'deg']``); for
        a unit that :func:`parse_unit` refuses, ``[unit]``.

    Examples
    --------
    >>> units_like("m")
    ['m', 'km']
    """
    try:
        _, exps = parse_unit(unit)
    except UnitError:
        return [unit]
    return [atom for atom, (_, e) in _ATOMS.items() if e == exps and atom != "1"]


def parse_quantity(text: str, unit: str | None = None, name: str = "value") -> float:
    """A number written with an optional unit (``"50 deg"``, ``"50deg"``, ``"2 km"``,
    ``"0.3"``), in ``unit`` (or in SI base units if ``unit`` is None).

    Parameters
    ----------
    text : str
    unit : str, optional
        The unit wanted, e.g. a variable's declared unit (``"rad"``).
    name : str
        How messages name the input.

    Returns
    -------
    float
        Finite.

    Raises
    ------
    UnitError
        Not a finite number, an unknown unit (the message lists the suffixes accepted),
        or a unit of another dimension.
    """
    if not isinstance(text, str):
        raise UnitError(f"{name} = {text!r} must be a string such as '50 deg'")
    match = _QUANTITY.match(text)
    if not match:
        raise UnitError(f"{name} = {text!r} is not a finite number (optionally with a "
                        "unit, e.g. '50 deg')")
    value = float(match.group(1))
    if not math.isfinite(value):
        raise UnitError(f"{name} = {text!r} is too large for a float")
    suffix = match.group(2)
    accepted = units_like(unit) if unit else sorted(_ATOMS)
    hint = (f"for {name} [{unit}] write a plain number" if unit else f"for {name} use") + \
        (f" or one of the suffixes {', '.join(accepted)}" if accepted else " (no unit)")
    if suffix is None:
        return value
    try:
        factor, exps = parse_unit(suffix)
    except UnitError:
        raise UnitError(f"{name} = {text!r}: unknown unit {suffix!r}; {hint}") from None
    target_factor, target_exps = parse_unit(unit) if unit else (1.0, exps)
    if exps != target_exps:
        raise UnitError(f"{name} = {text!r}: {suffix!r} does not convert to {unit!r}; {hint}")
    return value * factor / target_factor


def display_unit(unit: str) -> tuple[str, float] | None:
    """The unit an angle is shown in and the factor to it: ``rad`` -> ``("deg", 180/π)``,
    ``rad/s`` -> ``("deg/s", 180/π)``; None for a unit without ``rad``.

    Parameters
    ----------
    unit : str
        A unit string.

    Returns
    -------
    tuple of (str, float) or None
        The display unit (each ``rad`` atom replaced by ``deg``) and the factor
        ``(180/π)**n`` for the exponent ``n`` of rad; None when rad does not appear.

    Raises
    ------
    UnitError
        An unknown unit string.

    Examples
    --------
    >>> display_unit("rad/s")
    ('deg/s', 57.29577951308232)
    >>> display_unit("m") is None
    True
    """
    _, exps = parse_unit(unit)
    if not exps.get("rad"):
        return None
    parts = []
    for part in unit.split("/"):
        tokens = []
        for token in part.split("."):
            match = _TOKEN.match(token)
            tokens.append("deg" + (match.group(2) or "") if match.group(1) == "rad" else token)
        parts.append(".".join(tokens))
    return "/".join(parts), (180.0 / math.pi) ** exps["rad"]
