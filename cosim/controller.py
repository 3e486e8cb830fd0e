"""The controller protocol of the co-simulation master.

A controller is sampled every ``period`` (FMU time units): at each sample time ``t`` the
master passes the measured FMU variables and applies the returned commands to FMU inputs,
held constant until the next sample (zero-order hold).

Any object with ``period``, ``reset(t0)`` and ``step(t, measurements) -> commands`` is a
controller; so is a plain function ``f(t, measurements) -> commands`` given a period (see
:func:`as_controller`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

__all__ = ["Controller", "FunctionController", "as_controller"]


@runtime_checkable
class Controller(Protocol):
    """What the master needs from a controller.

    Attributes
    ----------
    period : float
        Sampling period in FMU time units (> 0).
    """

    period: float

    def reset(self, t0: float) -> None:
        """Called once at the start of each run, before the first sample at ``t0``."""

    def step(self, t: float, measurements: Mapping[str, float]) -> Mapping[str, float]:
        """Commands (by the controller's own names) for the measurements at time ``t``."""


class FunctionController:
    """Wrap ``f(t, measurements) -> commands`` as a :class:`Controller`."""

    def __init__(self, function: Callable[[float, Mapping[str, float]], Mapping[str, float]],
                 period: float):
        self.function = function
        self.period = float(period)

    def reset(self, t0: float) -> None:
        pass

    def step(self, t: float, measurements: Mapping[str, float]) -> Mapping[str, float]:
        return self.function(t, measurements)

    def __repr__(self) -> str:
        name = getattr(self.function, "__name__", repr(self.function))
        return f"FunctionController({name}, period={self.period})"


def as_controller(obj: Any, period: float | None = None) -> Controller:
    """A controller from a controller object or a callable.

    Parameters
    ----------
    obj : Controller or callable
    period : float, optional
        Overrides (or supplies, for a callable) the sampling period.
    """
    if hasattr(obj, "step"):
        if period is not None:
            obj.period = float(period)
        if not hasattr(obj, "reset"):
            raise TypeError(f"controller {obj!r} has step() but no reset(t0)")
        ctrl = obj
    elif callable(obj):
        p = period if period is not None else getattr(obj, "period", None)
        if p is None:
            raise TypeError(f"callable controller {obj!r} needs a period")
        ctrl = FunctionController(obj, p)
    else:
        raise TypeError(f"{obj!r} is neither a controller (step/reset/period) nor callable")
    p = getattr(ctrl, "period", None)
    if not isinstance(p, (int, float)) or not p > 0 or p != p or p == float("inf"):
        raise ValueError(f"controller {ctrl!r}: period = {p!r} must be a finite number > 0")
    return ctrl
