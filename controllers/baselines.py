"""Simple controllers: a constant command, a saturated linear state feedback and the
energy-rate current modulation of the electrodynamic-tether literature."""

from __future__ import annotations

from collections.abc import Mapping

from ..checks import number, numbers_by_name, optional_number, text

__all__ = ["ConstantCommand", "LinearFeedback", "EnergyCurrentModulation"]


class ConstantCommand:
    """Hold every command at a constant value (open loop).

    Parameters
    ----------
    values : mapping of str to float
        ``{command name: value}`` (units of the FMU inputs they go to).
    period : float
        Sampling period in FMU time units (only sets when the value is re-applied).

    Raises
    ------
    ValueError
        When a value is not a finite number or ``period <= 0``.
    """

    def __init__(self, values: Mapping[str, float], period: float = 1.0):
        self.values = numbers_by_name("values", values)
        self.period = number("period", period, positive=True)

    def reset(self, t0: float) -> None:
        """Start a run (the :class:`~spintether_fmu.cosim.controller.Controller` protocol):
        nothing to reset (the command holds no state).

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units).
        """
        pass

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
        """The constant commands, whatever the measurements.

        Parameters
        ----------
        t : float
            Sample time (FMU time units; not used).
        measurements : mapping of str to float
            Measurements (not used).

        Returns
        -------
        dict of str to float
            A copy of ``values``.

        Examples
        --------
        >>> ConstantCommand({"current": 2.0}).step(0.0, {})
        {'current': 2.0}
        """
        return dict(self.values)


class LinearFeedback:
    """``command = offset + sum_k gains[k] * measurements[k]``, clipped to ``±limit``.

    Parameters
    ----------
    gains : mapping of str to float
        ``{measurement name: gain}`` (command units per measurement unit).
    command : str
        Name of the single command.
    offset : float
        Command at zero measurements (command units).
    limit : float, optional
        Saturation ``|command| <= limit`` (command units, > 0); None: no saturation.
    period : float
        Sampling period in FMU time units.

    Raises
    ------
    ValueError
        When a gain, ``offset``, ``limit`` or ``period`` is not a finite number, ``limit``
        or ``period`` is not positive, or ``command`` is empty.
    """

    def __init__(self, gains: Mapping[str, float], command: str = "u", offset: float = 0.0,
                 limit: float | None = None, period: float = 0.1):
        self.gains = numbers_by_name("gains", gains)
        self.command, self.offset = text("command", command), number("offset", offset)
        self.limit = optional_number("limit", limit, positive=True)
        self.period = number("period", period, positive=True)

    def reset(self, t0: float) -> None:
        """Start a run (the :class:`~spintether_fmu.cosim.controller.Controller` protocol):
        nothing to reset (the feedback holds no state).

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units).
        """
        pass

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
        """The saturated linear feedback of the measurements.

        Parameters
        ----------
        t : float
            Sample time (FMU time units; not used).
        measurements : mapping of str to float
            Measurements, at least those named in ``gains``.

        Returns
        -------
        dict of str to float
            ``{command: offset + Σ gains[k] measurements[k]}``, clipped to ``±limit``.

        Raises
        ------
        KeyError
            When a measurement named in ``gains`` is missing (the message lists them).

        Examples
        --------
        >>> law = LinearFeedback({"x": -2.0, "v": -1.0}, command="F", limit=1.0)
        >>> law.step(0.0, {"x": 0.1, "v": 0.3}), law.step(0.0, {"x": 1.0, "v": 0.0})
        ({'F': -0.5}, {'F': -1.0})
        """
        missing = set(self.gains) - set(measurements)
        if missing:
            raise KeyError(f"LinearFeedback needs measurements {sorted(missing)}")
        u = self.offset + sum(g * measurements[k] for k, g in self.gains.items())
        if self.limit is not None:
            u = max(-self.limit, min(self.limit, u))
        return {self.command: u}


class EnergyCurrentModulation:
    """Energy-rate current modulation: lower the current while the Lorentz forces pump
    energy into the tether's motion, raise it while they take energy out.

    The baseline of the electrodynamic-tether literature (the "simple, energy-related
    control laws" that Peláez et al. cite for the two-bar tether: Ruiz et al. 2001, Corsi &
    Iess 2001): with the measured electrodynamic power ``P = ε p(x)`` (``p`` the power per
    unit current parameter, at the command held over the last sample),

        ε = clip(ε0 (1 − gain · p / p_ref), low, high)

    so ``dE/dν = ε p`` loses ``ε0 gain p²/p_ref`` on average: a Lyapunov (energy) damping
    that keeps the mean current near ``ε0`` (``p`` averages to zero on a bounded motion).

    Parameters
    ----------
    nominal : float
        Mean current parameter ``ε0`` (> 0, dimensionless like the model's current
        parameter, e.g. the drag current's ``eps1``).
    gain : float
        Relative modulation per unit ``p/p_ref`` (dimensionless).
    p_ref : float
        Power scale (per unit ε, in the model's power units; > 0) that normalizes the gain.
    low, high : float, optional
        Bounds of the command (default 0 and 2 ε0: a drag current keeps its sign).
    command : str
        Name of the command (default ``"eps1"``); the measurement is ``"power"``.
    period : float
        Sampling period in FMU time units (ν for the two-bar tether).

    Raises
    ------
    ValueError
        When a number is not finite, ``nominal``, ``p_ref`` or ``period`` is not
        positive, ``nominal`` is outside ``[low, high]``, or ``command`` is empty.
    """

    def __init__(self, nominal: float, gain: float = 1.0, p_ref: float = 1.0,
                 low: float | None = None, high: float | None = None,
                 command: str = "eps1", period: float = 0.05):
        self.nominal = number("nominal (a drag current)", nominal, positive=True)
        self.gain, self.p_ref = number("gain", gain), number("p_ref", p_ref, positive=True)
        self.low = 0.0 if low is None else number("low", low)
        self.high = 2.0 * self.nominal if high is None else number("high", high)
        if not self.low <= self.nominal <= self.high:
            raise ValueError(f"nominal {nominal} must lie in [low, high] = "
                             f"[{self.low}, {self.high}]")
        self.command = text("command", command)
        self.period = number("period", period, positive=True)
        self.reset(0.0)

    def reset(self, t0: float) -> None:
        """Start a run (the :class:`~spintether_fmu.cosim.controller.Controller` protocol):
        no command held yet, so the first sample commands ``ε0``.

        Parameters
        ----------
        t0 : float
            Start time of the run (FMU time units).
        """
        self._last = None

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
        """The modulated current for the measured electrodynamic power.

        The power measured is that of the command held over the last sample, so
        ``p = power / ε_last`` (zero at the first sample of a run).

        Parameters
        ----------
        t : float
            Sample time (FMU time units; not used).
        measurements : mapping of str to float
            ``"power"``: the electrodynamic power (e.g. ``TwoBarTether``'s
            ``power_electrodynamic``, model power units).

        Returns
        -------
        dict of str to float
            ``{command: clip(ε0 (1 − gain p/p_ref), low, high)}``.

        Raises
        ------
        KeyError
            When ``"power"`` is not measured.

        Examples
        --------
        >>> law = EnergyCurrentModulation(0.5)
        >>> law.step(0.0, {"power": 0.2}), law.step(0.05, {"power": 0.1})
        ({'eps1': 0.5}, {'eps1': 0.4})
        """
        if "power" not in measurements:
            raise KeyError("EnergyCurrentModulation needs the measurement 'power' "
                           "(e.g. TwoBarTether's power_electrodynamic)")
        last = self._last
        # the power measured is at the command held over the last sample
        p = measurements["power"] / last if last else 0.0
        eps = self.nominal * (1.0 - self.gain * p / self.p_ref)
        eps = min(self.high, max(self.low, eps))
        self._last = eps
        return {self.command: eps}

    def __repr__(self) -> str:
        return (f"EnergyCurrentModulation(nominal={self.nominal}, gain={self.gain}, "
                f"p_ref={self.p_ref}, bounds=[{self.low}, {self.high}])")
