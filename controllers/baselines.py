"""Simple controllers: a constant command and a saturated linear state feedback."""

from __future__ import annotations

from collections.abc import Mapping

__all__ = ["ConstantCommand", "LinearFeedback"]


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
        self.values = {k: float(v) for k, v in values.items()}
        self.period = float(period)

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
        if limit is not None and not limit > 0:
            raise ValueError(f"limit = {limit!r} must be > 0")
        self.gains = {k: float(v) for k, v in gains.items()}
        self.command, self.offset, self.limit = command, float(offset), limit
        self.period = float(period)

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
