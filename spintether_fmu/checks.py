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
from typing import Any

import numpy as np

__all__ = ["number", "count", "describe_value"]


def describe_value(value: Any) -> str:
    """``value`` for a message: its repr, shortened, with its type when that helps."""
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
    """``value`` as an int (a whole number: int, numpy integer, or an integral float), at
    least ``minimum`` (and at most ``maximum``), or ``error`` naming ``name``."""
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
