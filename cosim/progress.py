"""Progress reports of the long analyses: a callable that receives a short description of
each sub-step as it starts (the report shows them as a progress bar)."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["Progress", "quiet"]

#: receives "ProSEDS sweep, 50 points, 2 workers" and the like
Progress = Callable[[str], None]


def quiet(message: str) -> None:
    """Ignore a progress message (the default of every analysis)."""
