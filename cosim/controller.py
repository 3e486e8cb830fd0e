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
    """What the master needs from a controller: a sampling period, ``reset`` and ``step``.

    A protocol: it is not instantiated (``Controller()`` raises ``TypeError``); any
    object with these members satisfies it, and ``isinstance(obj, Controller)`` checks
    that they are present (not their signatures).

    Parameters
    ----------
    *args, **kwargs
        None: a protocol takes no arguments (it is a type, not a constructor).

    Attributes
    ----------
    period : float
        Sampling period in FMU time units (> 0).

    Examples
    --------
    >>> from spintether_fmu.cosim.controller import Controller
    >>> class Hold:
    ...     period = 0.1
    ...     def reset(self, t0): pass
    ...     def step(self, t, measurements): return {"current": 0.0}
    >>> isinstance(Hold(), Controller)
    True
    """

    period: float

    def reset(self, t0: float) -> None:
        """Prepare a run: called once at the start of each run, before the first sample.

        Parameters
        ----------
        t0 : float
            The run's start time (FMU time units), the time of the first sample.
        """

    def step(self, t: float, measurements: Mapping[str, float]) -> Mapping[str, float]:
        """Commands (by the controller's own names) for the measurements at time ``t``.

        Parameters
        ----------
        t : float
            The sample time (FMU time units).
        measurements : mapping of str to float
            The measured FMU variables by the controller's own names, each in the
            variable's unit.

        Returns
        -------
        mapping of str to float
            Commands by the controller's own names, each a finite number in the input's
            unit; the master holds them until the next sample. A command left out keeps
            the value it had (the master raises
            :class:`~spintether_fmu.cosim.master.ControllerError` for unknown names,
            non-numbers and non-finite values).
        """


class FunctionController:
    """Wrap a function ``f(t, measurements) -> commands`` as a :class:`Controller`.

    Parameters
    ----------
    function : callable
        ``f(t, measurements) -> commands`` with the meaning of :meth:`Controller.step`;
        stateless as far as the wrapper knows (``reset`` does nothing).
    period : float
        Sampling period (FMU time units); converted with ``float`` (it is checked to be
        finite and > 0 by :func:`as_controller`, not here).

    Raises
    ------
    TypeError, ValueError
        ``period`` cannot be converted to a float.

    Examples
    --------
    >>> from spintether_fmu.cosim.controller import FunctionController
    >>> def damping(t, y):
    ...     return {"eps": -0.5 * y["rate"]}
    >>> ctrl = FunctionController(damping, 0.05)
    >>> ctrl
    FunctionController(damping, period=0.05)
    >>> ctrl.step(0.0, {"rate": 0.2})
    {'eps': -0.1}
    """

    def __init__(self, function: Callable[[float, Mapping[str, float]], Mapping[str, float]],
                 period: float):
        self.function = function
        self.period = float(period)

    def reset(self, t0: float) -> None:
        """Do nothing: a function has no state to reset.

        Parameters
        ----------
        t0 : float
            The run's start time (FMU time units); unused.
        """

    def step(self, t: float, measurements: Mapping[str, float]) -> Mapping[str, float]:
        """Call the wrapped function.

        Parameters
        ----------
        t : float
            The sample time (FMU time units).
        measurements : mapping of str to float
            The measured variables by the controller's own names.

        Returns
        -------
        mapping of str to float
            What the function returns (the commands by the controller's own names).
        """
        return self.function(t, measurements)

    def __repr__(self) -> str:
        name = getattr(self.function, "__name__", repr(self.function))
        return f"FunctionController({name}, period={self.period})"


def as_controller(obj: Any, period: float | None = None) -> Controller:
    """A controller from a controller object or a callable.

    Parameters
    ----------
    obj : Controller or callable
        An object with ``step`` and ``reset`` (returned itself), or a function
        ``f(t, measurements) -> commands`` (wrapped in a :class:`FunctionController`).
    period : float, optional
        Overrides (an object's ``period`` attribute is set to it) or supplies (for a
        callable, else its ``period`` attribute) the sampling period, FMU time units.

    Returns
    -------
    Controller
        ``obj`` itself, or a :class:`FunctionController` wrapping it.

    Raises
    ------
    TypeError
        ``obj`` has ``step`` but no ``reset``, is neither a controller nor callable, or is
        a callable without a period.
    ValueError
        The period is not a finite number > 0.

    Examples
    --------
    >>> from spintether_fmu.cosim.controller import as_controller
    >>> as_controller(lambda t, y: {"eps": 0.0}, period=0.1).period
    0.1
    >>> as_controller(lambda t, y: {}, period=0.0)
    Traceback (most recent call last):
    ...
    ValueError: controller FunctionController(<lambda>, period=0.0): period = 0.0 must be a finite number > 0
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
