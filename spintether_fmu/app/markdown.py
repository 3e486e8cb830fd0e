"""A small Markdown writer: paragraphs, headings, tables whose cells cannot break the table,
and figures saved as PNG beside the document."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["escape_cell", "format_number", "MarkdownDocument"]


def escape_cell(value: object) -> str:
    """A table cell's text with the characters that would break a Markdown table escaped.

    Backslashes are doubled (a cell ending in one would escape the next separator),
    ``|`` becomes ``\\|`` and line breaks become spaces; other inline Markdown
    (emphasis, code) is kept.

    Parameters
    ----------
    value : object
        Converted with ``str``.

    Returns
    -------
    str
    """
    text = str(value).replace("\\", "\\\\").replace("|", "\\|")
    return " ".join(text.split())


def format_number(x: object, digits: int = 4) -> str:
    """``digits`` significant digits; integers as they are; None and non-finite as "—".

    Parameters
    ----------
    x : int, float or None
    digits : int

    Returns
    -------
    str
    """
    if isinstance(x, (int, np.integer)):
        return str(x)
    if x is None or not math.isfinite(float(x)):
        return "—"
    return f"{x:.{digits}g}"


class MarkdownDocument:
    """A Markdown document under construction, written to ``folder``.

    Parameters
    ----------
    folder : pathlib.Path
        Where :meth:`figure` saves the PNG files (the document links them by name).
    """

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.parts: list[str] = []

    def add(self, text: str) -> None:
        """Append a block as it is.

        Parameters
        ----------
        text : str
            Markdown (a paragraph, a heading, a code block).
        """
        self.parts.append(text.rstrip() + "\n")

    def heading(self, level: int, title: str) -> None:
        """Append a heading.

        Parameters
        ----------
        level : int
            1-6.
        title : str
        """
        self.add(f"{'#' * level} {title}\n")

    def paragraph(self, *sentences: str | None) -> None:
        """Append sentences as one paragraph.

        Parameters
        ----------
        *sentences : str or None
            Empty ones and None are left out (a finding that does not apply); nothing is
            appended if all are.
        """
        text = " ".join(s.strip() for s in sentences if s and s.strip())
        if text:
            self.add(text + "\n")

    def table(self, header: Sequence[object], rows: Sequence[Sequence[object]]) -> None:
        """Append a table; every header and cell goes through :func:`escape_cell`.

        Parameters
        ----------
        header : sequence
            Column titles.
        rows : sequence of sequences
            Cells, as many per row as the header has.

        Raises
        ------
        ValueError
            If a row has not as many cells as the header.
        """
        for row in rows:
            if len(row) != len(header):
                raise ValueError(f"table row {list(row)} has {len(row)} cells, the header "
                                 f"{len(header)}")
        lines = ["| " + " | ".join(escape_cell(h) for h in header) + " |",
                 "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(escape_cell(c) for c in row) + " |" for row in rows]
        self.add("\n".join(lines) + "\n")

    def figure(self, fig, name: str, caption: str) -> None:
        """Save a figure beside the document and link it with a caption.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            Saved as ``name.png`` (110 dpi) and closed.
        name : str
        caption : str
        """
        import matplotlib.pyplot as plt

        path = self.folder / f"{name}.png"
        fig.savefig(path, dpi=110, bbox_inches="tight")
        plt.close(fig)
        self.add(f"![{caption}]({path.name})\n\n*{caption}*\n")

    def text(self) -> str:
        """The document so far, its blocks separated by blank lines.

        Returns
        -------
        str
            Markdown.

        Examples
        --------
        >>> from pathlib import Path
        >>> doc = MarkdownDocument(Path("."))
        >>> doc.heading(1, "Report")
        >>> doc.paragraph("One.", None, "Two.")
        >>> doc.text().splitlines()
        ['# Report', '', 'One. Two.']
        """
        return "\n".join(self.parts)
