"""Progress reports of the long analyses: a callable that receives a short description of
each sub-step as it starts (the report shows them as a progress bar)."""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["Progress", "quiet"]

#: receives "ProSEDS sweep, 50 points, 2 workers" and the like
Progress = Callable[[str], None]


def quiet(message: str) -> None:
    """Ignore a progress message (the default :data:`Progress` of every analysis).

    Parameters
    ----------
    message : str
        The description of the sub-step that starts (discarded).

    Examples
    --------
    >>> from spintether_fmu.cosim.progress import quiet
    >>> quiet("ProSEDS sweep, 50 points, 2 workers")
    """
