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
    values : mapping
        ``{command name: value}``.
    period : float
        Sampling period (only sets when the value is re-applied).
    """

    def __init__(self, values: Mapping[str, float], period: float = 1.0):
        self.values = numbers_by_name("values", values)
        self.period = number("period", period, positive=True)

    def reset(self, t0: float) -> None:
        pass

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
        return dict(self.values)


class LinearFeedback:
    """``command = offset + sum_k gains[k] * measurements[k]``, clipped to ``±limit``.

    Parameters
    ----------
    gains : mapping
        ``{measurement name: gain}``.
    command : str
        Name of the single command.
    offset : float
    limit : float, optional
        Saturation ``|command| <= limit``.
    period : float
        Sampling period.
    """

    def __init__(self, gains: Mapping[str, float], command: str = "u", offset: float = 0.0,
                 limit: float | None = None, period: float = 0.1):
        self.gains = numbers_by_name("gains", gains)
        self.command, self.offset = text("command", command), number("offset", offset)
        self.limit = optional_number("limit", limit, positive=True)
        self.period = number("period", period, positive=True)

    def reset(self, t0: float) -> None:
        pass

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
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
        Mean current parameter ``ε0`` (e.g. the drag current's ``eps1``).
    gain : float
        Relative modulation per unit ``p/p_ref``.
    p_ref : float
        Power scale (per unit ε) that normalizes the gain.
    low, high : float
        Bounds of the command (default 0 and 2 ε0: a drag current keeps its sign).
    command : str
        Name of the command (default ``"eps1"``); the measurement is ``"power"``.
    period : float
        Sampling period.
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
        self._last = None

    def step(self, t: float, measurements: Mapping[str, float]) -> dict[str, float]:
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
