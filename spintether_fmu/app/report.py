"""``spintether reproduce``: a report (Markdown + PNG) that sets our results beside the
published numbers and figures of the three sources.

The analyses are in the analysis layer (:mod:`spintether_fmu.cosim.free_oscillations`,
:mod:`~spintether_fmu.cosim.periodic_solutions`, :mod:`~spintether_fmu.cosim.tether_floquet`,
:mod:`~spintether_fmu.cosim.spin_plane_equilibria`,
:func:`~spintether_fmu.cosim.formation_stability.formation_study`); the published values
they are compared with, with their sources, in :mod:`spintether_fmu.cosim.published`. The
section writers (:mod:`.report_two_bar`, :mod:`.report_spinning`, :mod:`.report_formation`)
turn the results into tables and figures, and the sentences stating findings come from
:mod:`.findings`, computed from the numbers.

``reproduce(out_dir, full=False)`` runs a reduced grid (CI, well under a minute on two
cores); ``full=True`` runs the papers' grids (Fig. 5: 8 inclinations × 61 values of ε) and
the timing study.
"""

from __future__ import annotations

import importlib
import os
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from ..cosim.progress import Progress
from ..cosim.published import DOCUMENTS
from .markdown import MarkdownDocument

__all__ = ["SectionWriter", "Section", "SECTIONS", "section_names", "check_sections",
           "reproduce"]


class SectionWriter(Protocol):
    """What writes a section: runs its analysis and appends its tables, figures and
    findings to the document (``report_two_bar.write_free_oscillations`` and the like).

    Parameters
    ----------
    *args, **kwargs
        None taken: a protocol says what a writer is and is not instantiated (the
        signature is that of ``typing.Protocol``); a writer is called as
        :meth:`__call__` says.
    """

    def __call__(self, doc: MarkdownDocument, full: bool, progress: Progress
                 ) -> dict[str, float]:
        """Write the section.

        Parameters
        ----------
        doc : MarkdownDocument
            The report; the section is appended.
        full : bool
            The papers' grids (else the reduced CI grid).
        progress : callable
            Receives a description of each sub-step as it starts.

        Returns
        -------
        dict
            Wall times [s] of the timed sub-steps, by description (for section 8).
        """


@dataclass(frozen=True)
class Section:
    """A section of the report: its name (for ``--sections``), what it reproduces, and
    its :class:`SectionWriter` as ``module:function`` of this package, imported when the
    section runs (empty: the wall-time section, written here).

    Parameters
    ----------
    name : str
        The section's name, as ``spintether reproduce --sections`` takes it.
    summary : str
        What it reproduces (paper, figures), one line.
    writer : str
        ``"module:function"`` of ``spintether_fmu.app``, or ``""``.

    Examples
    --------
    >>> SECTIONS[0].name, SECTIONS[0].writer
    ('frequencies', 'report_two_bar:write_free_oscillations')
    """

    name: str
    summary: str
    writer: str


#: the sections of the report, in report order (section 8, ``timings``, is written last
#: from the wall times of the others)
SECTIONS = [
    Section("frequencies", "two-bar free oscillations and Λ* (paper Fig. 2)",
            "report_two_bar:write_free_oscillations"),
    Section("periodic-solutions", "ProSEDS and uniform periodic solutions (paper eqs. 12-19, "
            "Appendix, Figs. 4 and 7)", "report_two_bar:write_periodic_solutions"),
    Section("two-bar-multipliers", "ProSEDS Floquet multipliers (paper Figs. 5, 6)",
            "report_two_bar:write_proseds_multipliers"),
    Section("uniform-tether", "uniform tether multipliers (paper Figs. 8-10)",
            "report_two_bar:write_uniform_multipliers"),
    Section("one-bar", "one-bar σ against (π/9) cos i sin²i (paper's Ref. 8)",
            "report_two_bar:write_one_bar"),
    Section("damping-modulation", "hinge damping and a 2ν current (beyond the paper)",
            "report_two_bar:write_extensions"),
    Section("spinning-tether", "spin-plane equilibria and the slides' three cases",
            "report_spinning:write_spin_plane"),
    Section("formation", "tethered formation about the Likins-Pringle equilibrium (thesis)",
            "report_formation:write_formation"),
    Section("orbital-maneuvering", "optimal spin plane, performance table and closed-loop "
            "maneuvers of the spinning EDT", "maneuver_report:write_maneuvering"),
    Section("timings", "wall times of the shooting and of each section", ""),
]


def section_names() -> list[str]:
    """The section names, in report order.

    Returns
    -------
    list of str
        The names of :data:`SECTIONS`.

    Examples
    --------
    >>> section_names()[:3]
    ['frequencies', 'periodic-solutions', 'two-bar-multipliers']
    """
    return [s.name for s in SECTIONS]


def check_sections(names: Sequence[str] | None) -> list[str]:
    """The sections to run: ``names`` in report order, or all of them.

    Parameters
    ----------
    names : sequence of str or None

    Returns
    -------
    list of str

    Raises
    ------
    ValueError
        If a name is not a section (the message lists the valid ones).
    """
    if not names:
        return section_names()
    unknown = [n for n in names if n not in section_names()]
    if unknown:
        raise ValueError(f"unknown report sections {unknown}; the sections are "
                         + ", ".join(section_names()))
    return [n for n in section_names() if n in names]


def _writer(section: Section) -> SectionWriter:
    module, function = section.writer.split(":")
    return getattr(importlib.import_module(f"{__package__}.{module}"), function)


def _write_timings(doc: MarkdownDocument, full: bool, progress: Progress,
                   timings: dict[str, float]) -> None:
    from ..cosim.tether_floquet import shooting_wall_times

    progress("one-point timings" + (" and the Fig. 5 grid" if full else ""))
    rows = shooting_wall_times(full)
    doc.heading(2, "8. Wall times")

    def shown(seconds: float) -> str:
        return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"

    doc.table(["task", "wall time"],
              [[w.task, shown(w.seconds) + (f" ({w.detail})" if w.detail else "")]
               for w in rows] + [[k, f"{v:.2f} s"] for k, v in timings.items()])
    try:
        load = os.getloadavg()[0]
        doc.paragraph(f"(Load average when measured: {load:.1f} on {os.cpu_count()} CPUs.)")
    except OSError:
        pass


def _progress_bar(name: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(desc=f"reproduce {name}", unit=" step", file=sys.stderr, disable=not enabled,
                leave=False, dynamic_ncols=True)


def reproduce(out_dir: str | Path = "out/reproduce", full: bool = False,
              sections: Sequence[str] | None = None,
              log: Callable[[str], None] = print, progress: bool = True) -> Path:
    """Write ``report.md`` and its figures to ``out_dir``.

    Parameters
    ----------
    out_dir : str or pathlib.Path
    full : bool
        The papers' grids (minutes); otherwise reduced grids (CI).
    sections : sequence of str, optional
        Names from :data:`SECTIONS` to run (default: all). Unknown names are refused
        before anything runs.
    log : callable
        Receives one line as each section starts.
    progress : bool
        Show a progress bar (stderr) for the sub-steps of each section.

    Returns
    -------
    pathlib.Path
        The report's path. A section that raises is reported as failed in the document
        (with the error) and the others still run.
    """
    names = check_sections(sections)
    import matplotlib
    matplotlib.use("Agg")

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = MarkdownDocument(out)
    doc.heading(1, "spintether-fmu: reproduction report")
    grid = ("full (the papers’ grids)" if full else
            "reduced (CI); run `spintether reproduce --full` for the papers’ grids")
    doc.paragraph(f"Grid: {grid}. Sources: " + "; ".join(
        f"{ref} (\"{key}\")" for key, ref in DOCUMENTS.items())
        + ". All numbers below are computed from the FMUs when the report is generated; "
        "the published values are those of `spintether_fmu.cosim.published`, which gives "
        "the equation, figure or passage of each.")
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    for section in SECTIONS:
        if section.name not in names:
            continue
        log(f"reproduce: {section.name} ...")
        t = time.perf_counter()
        with _progress_bar(section.name, progress) as bar:
            def step(message: str) -> None:
                bar.set_postfix_str(message, refresh=False)
                bar.update()

            try:
                if section.writer:
                    timings.update(_writer(section)(doc, full, step))
                else:
                    _write_timings(doc, full, step, timings)
            except Exception as exc:                # report it, keep the other sections
                log(f"reproduce: {section.name} failed: {type(exc).__name__}: {exc}")
                doc.add(f"**Section '{section.name}' failed:** `{type(exc).__name__}: "
                        f"{exc}`\n\n```\n{traceback.format_exc(limit=4)}```\n")
        timings[f"section: {section.name}"] = time.perf_counter() - t
    doc.add(f"\nTotal: {time.perf_counter() - t0:.1f} s.\n")
    path = out / "report.md"
    path.write_text(doc.text(), encoding="utf-8")
    return path
