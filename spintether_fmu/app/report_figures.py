"""What the report's figures share: which line style means what (in the figure, not only
in the caption), the computed points marked where the reduced grid is coarse, and plain
tick labels on log axes that span little more than a decade."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["grid_style", "coarse_grid_note", "style_legend", "plain_log_ticks"]


def grid_style(full: bool) -> dict:
    """Keywords of ``Axes.plot`` for a curve computed on a section's ε grid.

    Parameters
    ----------
    full : bool
        The papers' full grid (``spintether reproduce --full``) or the reduced CI grid.

    Returns
    -------
    dict
        A plain line on the full grid; on the reduced grid a marker at each computed point
        and a thin line, so that a zig-zag between few points is not read as the curve.
    """
    return {"lw": 1.5} if full else {"lw": 0.7, "marker": "o", "ms": 3.5}


def coarse_grid_note(full: bool, points: int | None = None) -> str:
    """The caption's sentence on the grid of a figure drawn with :func:`grid_style`.

    Parameters
    ----------
    full : bool
        The full grid (no sentence) or the reduced one.
    points : int, optional
        Values of ε per curve on the reduced grid, said in the sentence.

    Returns
    -------
    str
        Empty for the full grid; else, with a leading space, what the markers are and how
        to get the full grid.
    """
    if full:
        return ""
    count = f" (a grid of {points} values of ε)" if points else ""
    return (f" Markers: the points computed on the reduced grid{count}; the lines between "
            "them are not computed (`spintether reproduce --full` runs the papers' grids).")


def style_legend(ax, entries: Sequence[tuple[str, str]], **legend) -> None:
    """Draw the legend of ``ax`` with entries that say what each line style means (grey
    sample lines) after those of the labelled curves.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    entries : sequence of (linestyle, text)
        E.g. ``[("-", "lateral pairs"), (":", "rigid pairs")]``.
    **legend
        Keywords of ``Axes.legend``.
    """
    from matplotlib.lines import Line2D

    handles, labels = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.35", ls=ls, lw=1.5) for ls, _ in entries]
    labels += [text for _, text in entries]
    ax.legend(handles, labels, **legend)


def plain_log_ticks(ax, axis: str = "y") -> None:
    """Label the ticks of a log axis with plain numbers (``2``, ``0.4``) instead of
    ``2 × 10⁰``: readable, and narrow enough not to run into the axis label. Which minor
    ticks get a label stays matplotlib's choice for the span shown.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    axis : {"y", "x"}
    """
    from matplotlib.ticker import LogFormatter

    class Plain(LogFormatter):
        def __call__(self, x, pos=None):
            return f"{x:g}" if super().__call__(x, pos) else ""

    target = ax.yaxis if axis == "y" else ax.xaxis
    target.set_major_formatter(Plain())
    target.set_minor_formatter(Plain(labelOnlyBase=False))
