"""Checks of user-supplied numbers, with messages that name the input and say what is wrong.

One place decides what a number is: Python ints and floats, numpy integer and floating
scalars and 0-d arrays of them are numbers; booleans, strings, ``None`` and arrays with more
than one element are not. Every public entry (the master, scenarios, sweeps, controllers'
constructors, the command line) checks its numbers here, so they all accept the same
things and refuse them with the same kind of message.
"""

from __future__ import annotations

import math
import numbers
import operator
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

__all__ = ["number", "optional_number", "count", "numbers_by_name", "name_list", "text",
           "choice", "vector", "describe_value", "bryson_weight"]


def describe_value(value: Any) -> str:
    """A value as an error message shows it: its repr, shortened, with its type when that
    helps.

    Parameters
    ----------
    value : object
        Anything.

    Returns
    -------
    str
        ``repr(value)`` cut to 60 characters (ending ``...``), followed by the type name in
        parentheses unless ``value`` is a string, bytes, bool, ``None`` or a number.

    Examples
    --------
    >>> describe_value(2.5)
    '2.5'
    >>> describe_value([1, 2])
    '[1, 2] (list)'
    """
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    if isinstance(value, (str, bytes, bool)) or value is None or isinstance(value, numbers.Number):
        return text
    return f"{text} ({type(value).__name__})"


def _scalar(name: str, value: Any, error: type[Exception]):
    if isinstance(value, np.ndarray):
        if value.ndim != 0:
            raise error(f"{name} = {describe_value(value)} must be a single number, "
                        f"not an array of shape {value.shape}")
        value = value[()]
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise error(f"{name} = {describe_value(value)} must be a number, "
                    f"not {type(value).__name__}")
    return value


def number(name: str, value: Any, *, positive: bool = False, nonnegative: bool = False,
           finite: bool = True, low: float | None = None, high: float | None = None,
           error: type[Exception] = ValueError) -> float:
    """``value`` as a float, or ``error`` naming ``name`` and what is wrong.

    Parameters
    ----------
    name : str
        How the message names the input (e.g. ``"stop_time"``, ``"--timeout"``).
    value
        A real number (Python or numpy scalar, or a 0-d array).
    positive, nonnegative : bool
        Require ``value > 0`` / ``value >= 0``.
    finite : bool
        Refuse NaN and infinities (with ``finite=False`` only NaN is refused).
    low, high : float, optional
        Inclusive bounds.
    error : exception class
        What to raise (e.g. the caller's configuration error).

    Returns
    -------
    float

    Raises
    ------
    error
        Not a real number, too large for a float, NaN/infinite, or out of bounds.
    """
    value = _scalar(name, value, error)
    try:
        x = float(value)
    except OverflowError:
        raise error(f"{name} = {describe_value(value)} is too large for a float "
                    "(about 1.8e308 at most)") from None
    if math.isnan(x) or (finite and math.isinf(x)):
        raise error(f"{name} = {x!r} must be a finite number")
    if positive and not x > 0:
        raise error(f"{name} = {x!r} must be > 0")
    if nonnegative and not x >= 0:
        raise error(f"{name} = {x!r} must be >= 0")
    if low is not None and x < low:
        raise error(f"{name} = {x!r} must be >= {low!r}")
    if high is not None and x > high:
        raise error(f"{name} = {x!r} must be <= {high!r}")
    return x


def count(name: str, value: Any, *, minimum: int = 1, maximum: int | None = None,
          error: type[Exception] = ValueError) -> int:
    """A whole number given by the user (a count: samples, orbits, harmonics), checked.

    Parameters
    ----------
    name : str
        How the message names the input (e.g. ``"n_orbits"``).
    value : object
        An int, numpy integer or integral float (Python or numpy scalar, or a 0-d array).
    minimum : int, optional
        The least value accepted (default 1).
    maximum : int, optional
        The largest value accepted (default: no bound).
    error : type of Exception, optional
        What to raise (default ``ValueError``).

    Returns
    -------
    int
        ``value`` as a Python int.

    Raises
    ------
    error
        ``value`` is not a real number, not whole (or not finite), below ``minimum`` or
        above ``maximum``; the message names ``name`` and the value.

    Examples
    --------
    >>> count("n_orbits", 3.0)
    3
    >>> count("n_orbits", 0)
    Traceback (most recent call last):
    ...
    ValueError: n_orbits = 0 must be >= 1
    """
    value = _scalar(name, value, error)
    try:
        n = operator.index(value)
    except TypeError:
        x = float(value)
        if not (math.isfinite(x) and x == int(x)):
            raise error(f"{name} = {describe_value(value)} must be a whole number") from None
        n = int(x)
    if n < minimum:
        raise error(f"{name} = {n} must be >= {minimum}")
    if maximum is not None and n > maximum:
        raise error(f"{name} = {n} must be <= {maximum}")
    return int(n)


def optional_number(name: str, value: Any, **checks) -> float | None:
    """A number the user may leave out: ``None`` stays ``None``, anything else is checked by
    :func:`number`.

    Parameters
    ----------
    name : str
        How the message names the input.
    value : object
        ``None`` or a real number.
    **checks
        Keyword arguments of :func:`number` (``positive``, ``nonnegative``, ``finite``,
        ``low``, ``high``, ``error``).

    Returns
    -------
    float or None
        ``None``, or ``value`` as a float.

    Raises
    ------
    error
        What :func:`number` raises (``ValueError`` unless ``error`` is given).

    Examples
    --------
    >>> optional_number("timeout", None) is None
    True
    >>> optional_number("timeout", 5, positive=True)
    5.0
    """
    return None if value is None else number(name, value, **checks)


def numbers_by_name(name: str, value: Any, *, empty: bool = True,
                    error: type[Exception] = ValueError, **checks) -> dict[str, float]:
    """A mapping of names to numbers (e.g. FMU parameters ``{name: value}``), each value
    checked by :func:`number`.

    Parameters
    ----------
    name : str
        How the message names the input; an item is named ``name['key']``.
    value : object
        A mapping with non-empty string keys and real-number values.
    empty : bool, optional
        Whether an empty mapping is accepted (default True).
    error : type of Exception, optional
        What to raise (default ``ValueError``).
    **checks
        Keyword arguments of :func:`number` applied to every value (``positive``, ``low``,
        ...).

    Returns
    -------
    dict of str to float
        A new dict, in the order of ``value``.

    Raises
    ------
    error
        ``value`` is not a mapping, is empty when ``empty`` is False, has a key that is not
        a non-empty string, or a value :func:`number` refuses.

    Examples
    --------
    >>> numbers_by_name("parameters", {"eps": 1})
    {'eps': 1.0}
    """
    if not isinstance(value, Mapping):
        raise error(f"{name} = {describe_value(value)} must be a mapping {{name: number}}")
    if not empty and not value:
        raise error(f"{name} is empty")
    out = {}
    for key, item in value.items():
        if not isinstance(key, str) or not key:
            raise error(f"{name}: key {describe_value(key)} must be a non-empty string")
        out[key] = number(f"{name}[{key!r}]", item, error=error, **checks)
    return out


def name_list(name: str, value: Any, error: type[Exception] = ValueError) -> list[str]:
    """A non-empty list of non-empty strings (e.g. variable names); a bare string is refused,
    not split into characters.

    Parameters
    ----------
    name : str
        How the message names the input.
    value : object
        A sequence of non-empty strings.
    error : type of Exception, optional
        What to raise (default ``ValueError``).

    Returns
    -------
    list of str
        A new list of the items of ``value``.

    Raises
    ------
    error
        ``value`` is a string or bytes, not a sequence, empty, or has an item that is not a
        non-empty string.

    Examples
    --------
    >>> name_list("outputs", ("theta", "phi"))
    ['theta', 'phi']
    """
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or not value:
        raise error(f"{name} = {describe_value(value)} must be a non-empty list of names")
    for item in value:
        if not isinstance(item, str) or not item:
            raise error(f"{name}: {describe_value(item)} must be a non-empty string")
    return list(value)


def text(name: str, value: Any, error: type[Exception] = ValueError) -> str:
    """A non-empty string given by the user, checked.

    Parameters
    ----------
    name : str
        How the message names the input.
    value : object
        The value given.
    error : type of Exception, optional
        What to raise (default ``ValueError``).

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    error
        ``value`` is not a string, or is empty.

    Examples
    --------
    >>> text("model", "TwoBarTether")
    'TwoBarTether'
    """
    if not isinstance(value, str) or not value:
        raise error(f"{name} = {describe_value(value)} must be a non-empty string")
    return value


def choice(name: str, value: Any, options: Sequence[str],
           error: type[Exception] = ValueError) -> str:
    """One of the strings ``options`` (compared as a string only: an array or another
    type is refused with its type, never compared element by element).

    Parameters
    ----------
    name : str
        How the message names the input.
    value
        The value given.
    options : sequence of str
        The accepted values.
    error : exception type
        What to raise.

    Returns
    -------
    str
        ``value``.

    Raises
    ------
    error
        ``value`` is not one of ``options``; the message lists them.
    """
    if not isinstance(value, str) or value not in options:
        raise error(f"{name} = {describe_value(value)}: use "
                    + ", ".join(repr(o) for o in options[:-1])
                    + (" or " if len(options) > 1 else "") + repr(options[-1]))
    return value


def vector(name: str, value: Any, size: int | None = None, *, shape: tuple | None = None,
           error: type[Exception] = ValueError) -> np.ndarray:
    """A finite array of floats given by the user (a state, a gain vector, a matrix), checked
    and copied.

    Parameters
    ----------
    name : str
        How the message names the input.
    value : object
        Anything :func:`numpy.array` converts to floats (not a string, bytes, mapping or
        ``None``).
    size : int, optional
        The required length of a 1-d array.
    shape : tuple of int, optional
        The required shape (overrides ``size``). With neither, any 1-d array is accepted.
    error : type of Exception, optional
        What to raise (default ``ValueError``).

    Returns
    -------
    numpy.ndarray
        A new float array.

    Raises
    ------
    error
        ``value`` is not convertible to a float array, has another shape (or is not 1-d),
        or has a NaN or infinite entry.

    Examples
    --------
    >>> vector("x0", [0, 1.5], 2)
    array([0. , 1.5])
    """
    if isinstance(value, (str, bytes, Mapping)) or value is None:
        raise error(f"{name} = {describe_value(value)} must be an array of numbers")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} = {describe_value(value)} must be an array of numbers") from None
    want = shape if shape is not None else ((size,) if size is not None else None)
    if want is not None and arr.shape != want:
        raise error(f"{name} has shape {arr.shape}; it must be {want}")
    if want is None and arr.ndim != 1:
        raise error(f"{name} must be a 1-d array, not of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise error(f"{name} = {describe_value(value)} must be finite")
    return arr


def bryson_weight(name: str, scale: Any, error: type[Exception] = ValueError) -> float:
    """The weight ``1/scale²`` of a Bryson scale (the largest acceptable size of a state or
    input in a quadratic cost), refused where it is not a positive finite double.

    Parameters
    ----------
    name : str
        How the message names the scale.
    scale : number
        The scale, > 0 (checked by :func:`number`).
    error : type of Exception, optional
        What to raise (default ``ValueError``).

    Returns
    -------
    float
        ``1/scale²``.

    Raises
    ------
    error
        ``scale`` is not a positive number, or ``1/scale²`` overflows or underflows.

    Examples
    --------
    >>> bryson_weight("current_scale", 2.0)
    0.25
    >>> bryson_weight("s", 1e200)
    Traceback (most recent call last):
    ...
    ValueError: s = 1e+200: its weight 1/s² is not a positive finite double
    """
    scale = number(name, scale, positive=True, error=error)
    with np.errstate(over="ignore", under="ignore", divide="ignore"):
        weight = float(1.0 / np.float64(scale) ** 2)
    if not (0.0 < weight < math.inf):
        raise error(f"{name} = {scale!r}: its weight 1/{name}² is not a positive finite "
                    "double")
    return weight
