"""``spintether reproduce`` on the reduced grid: the report is written with its figures,
every section succeeds, every table is a well-formed Markdown table, the report cites
nothing that does not ship, and the key comparisons come out as computed. The whole
reduced report runs in the default suite (about half a minute on two cores); the CLI
refuses unknown sections before running anything."""

from __future__ import annotations

import argparse
import re
from html.parser import HTMLParser

import markdown
import pytest

from spintether_fmu.app.commands import add_commands, parse_value
from spintether_fmu.app.markdown import MarkdownDocument
from spintether_fmu.cosim.published import (PROSEDS_CRITICAL, PROSEDS_PERIODIC_SOLUTION,
                                            one_bar_sigma)

#: closed loops, wheels and report sections over many orbits: out of the fast tier
pytestmark = pytest.mark.long


def test_cheap_sections_write_their_tables_and_figure(tmp_path):
    """Sections 1 (Fig. 2 frequencies: the paper's printed Λ*, ω2*, ω4* beside ours) and 4
    (one-bar σ over (π/9) ci s²i → 1 as ε → 0, Ref. 8) of the report."""
    from spintether_fmu.app.report import reproduce

    text = reproduce(tmp_path, sections=["frequencies", "one-bar"], log=lambda *_: None,
                     progress=False).read_text(encoding="utf-8")
    assert "failed:**" not in text
    assert (tmp_path / "fig2_frequencies.png").stat().st_size > 10_000
    assert (f"| ProSEDS Λ*, ω2*, ω4* | {PROSEDS_CRITICAL.printed()} | "
            "0.4750, 8.4366, 8.4956 |") in text
    ref = f"{one_bar_sigma(0.7853981633974483):.6f}"                 # i = 45°: 0.123413
    row = re.search(rf"^\| 45 \| {ref} \| ([0-9.]+) \| ([0-9.]+) \|", text, re.M)
    assert abs(float(row.group(2)) - 1) < 1e-3          # σ/ref at ε = 0.02
    assert "## 2." not in text                          # the other sections did not run


def _axes_texts(fig) -> list[dict]:
    """What a reader of each axes of a figure sees in words: labels, legend, colour bar."""
    seen = []
    for ax in fig.axes:
        if ax.get_label() == "<colorbar>":
            seen[-1]["colorbar"] = [t.get_text() for t in ax.get_yticklabels()]
            continue
        legend = ax.get_legend()
        seen.append({"xlabel": ax.get_xlabel(), "ylabel": ax.get_ylabel(),
                     "legend": [t.get_text() for t in legend.get_texts()] if legend else []})
    return seen


@pytest.fixture(scope="module")
def report_run(tmp_path_factory):
    """The whole report on the reduced (CI) grid: `spintether reproduce` as CI runs it;
    with the words of each figure, read as it is saved."""
    from spintether_fmu.app.report import reproduce

    out = tmp_path_factory.mktemp("reproduce")
    figures = {}
    save = MarkdownDocument.figure

    def figure(self, fig, name, caption):
        figures[name] = (_axes_texts(fig), caption)
        save(self, fig, name, caption)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(MarkdownDocument, "figure", figure)
        path = reproduce(out, full=False, log=lambda *_: None, progress=False)
    return out, path.read_text(encoding="utf-8"), figures


@pytest.fixture(scope="module")
def report(report_run):
    return report_run[:2]


def test_report_has_every_section_and_figure(report):
    out, text = report
    assert "failed:**" not in text
    for figure in ("fig2_frequencies", "fig4_proseds_orbits", "fig5_proseds_moduli",
                   "fig6_proseds_sigma", "fig7_uniform_orbits", "fig8_uniform_bifurcations",
                   "fig9_uniform_delta", "fig10_uniform_inclination",
                   "ext_damping_modulation", "formation_stability_map"):
        assert (out / f"{figure}.png").stat().st_size > 10_000, figure
        assert f"({figure}.png)" in text


def test_every_report_figure_labels_its_axes_and_explains_its_line_styles(report_run):
    """Read as a user would: every axes has an x and a y label; where solid, dotted or
    dashed lines mean different things (Figs. 4-8, the extensions) the legend says which
    is which; the formation map's colour bar lists only categories the map shows (3 on
    the reduced grid, not the 5 possible); the figures whose curves join few computed
    points say so and how to get the full grid."""
    _, _, figures = report_run
    assert len(figures) >= 12
    for name, (axes, _) in figures.items():
        for ax in axes:
            assert ax["xlabel"] and ax["ylabel"], (name, ax)
    styled = {"fig4_proseds_orbits": ["tip B", "articulation T"],
              "fig7_uniform_orbits": ["tip B", "articulation T"],
              "fig5_proseds_moduli": ["lateral pairs", "rigid pairs"],
              "fig6_proseds_sigma": ["out-of-plane", "in-plane"],
              "fig8_uniform_bifurcations": ["larger modulus of the pair", "smaller modulus"],
              "ext_damping_modulation": ["lateral out-of-plane", "rigid out-of-plane"]}
    for name, entries in styled.items():
        for ax in figures[name][0]:
            assert ax["legend"][-2:] == entries, (name, ax["legend"])
    (formation,), _ = figures["formation_stability_map"]
    assert formation["colorbar"] == ["stable, slack tether", "stable, taut, Φ < 88°",
                                     "stable, taut, Φ ≥ 88°"]
    for name in ("fig5_proseds_moduli", "fig6_proseds_sigma", "fig8_uniform_bifurcations",
                 "fig9_uniform_delta", "fig10_uniform_inclination", "ext_damping_modulation"):
        assert "reduced grid" in figures[name][1] and "--full" in figures[name][1], name


def test_report_printed_coefficients_match_except_the_two_misprints(report):
    """Eqs. (12)-(15): all printed coefficients but the misprinted −5.92 (the c²i part of
    θ1's ε³ constant term) equal ours cut to their digits."""
    _, text = report
    rows = re.findall(r"^\| ([θφ]\d: [^|]+)\| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", text, re.M)
    assert len(rows) == sum(len(t.printed) for t in PROSEDS_PERIODIC_SOLUTION) == 23
    bad = [r for r in rows if "no" in r[3]]
    misprint = next(t for t in PROSEDS_PERIODIC_SOLUTION
                    if (t.component, t.harmonic, t.power) == ("theta1", 0, 3)).printed[1]
    assert [r[1].strip() for r in bad] == [str(misprint)]


def test_report_classifies_the_slides_cases(report):
    """Slides: I stable equilibrium (elliptic fixed point), II unstable (hyperbolic), III a
    periodic orbit (fixed point of the two-orbit map); Lefschetz index sum 2 for Ω = ±8."""
    _, text = report
    assert re.search(r"\| I \|.*stable equilibrium \| fixed point of the one-orbit map.*"
                     r"elliptic", text)
    assert re.search(r"\| II \|.*unstable equilibrium \| fixed point of the one-orbit map.*"
                     r"hyperbolic", text)
    assert re.search(r"\| III \|.*periodic orbit \| fixed point of the two-orbit map", text)
    assert text.count("index sum = 2") == 2


class _Cells(HTMLParser):
    """Counts tables and the cells of each row of rendered HTML."""

    def __init__(self):
        super().__init__()
        self.tables, self.rows = 0, []

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables += 1
        elif tag == "tr":
            self.rows.append(0)
        elif tag in ("td", "th"):
            self.rows[-1] += 1


def _table_blocks(text: str) -> list[list[str]]:
    blocks, block = [], []
    for line in text.splitlines() + [""]:
        if line.startswith("|"):
            block.append(line)
        elif block:
            blocks.append(block)
            block = []
    return blocks


def _check_tables(text: str) -> int:
    blocks = _table_blocks(text)
    for block in blocks:
        columns = block[1].count("---")
        cells = _Cells()
        cells.feed(markdown.markdown("\n".join(block), extensions=["tables"]))
        assert cells.tables == 1, block[0]
        assert cells.rows == [columns] * len(block[1:]), (block[0], cells.rows)
    whole = _Cells()
    whole.feed(markdown.markdown(text, extensions=["tables"]))
    assert whole.tables == len(blocks)
    return len(blocks)


def test_every_table_of_the_report_is_a_table(report):
    """python-markdown renders each table of the report as one <table> whose header and
    every row have as many cells as the separator has columns (unescaped ``|`` in a
    header such as ``pairs with |λ|>1`` used to add columns)."""
    _, text = report
    assert _check_tables(text) >= 19


def test_table_cells_with_pipes_and_line_breaks_stay_in_their_column(tmp_path):
    """The writer escapes ``|``, a trailing backslash and line breaks in headers and cells."""
    doc = MarkdownDocument(tmp_path)
    doc.table(["i [°]", "pairs with |λ|>1", "max |f| or |k − k_O|"],
              [["7.5", "1 | 2", "ends in \\"], ["15", "two\nlines", "**no**"]])
    assert _check_tables(doc.text()) == 1
    with pytest.raises(ValueError):
        doc.table(["a", "b"], [["only one"]])


def test_report_stands_alone(report):
    """The report cites nothing that does not ship in a wheel: no test files, derivation
    scripts, specs or READMEs."""
    _, text = report
    for pattern in (r"tests/", r"test_\w+\.py", r"derive\.py", r"\bspec\b", r"README",
                    r"(^|\s)/[a-z]+/\w", r"\.md\b"):
        assert not re.search(pattern, text), pattern


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="spintether")
    add_commands(parser.add_subparsers(dest="command"))
    return parser


def test_cli_parses_degrees_and_registers_commands():
    assert parse_value("45deg") == pytest.approx(0.7853981633974483)
    parser = _parser()
    args = parser.parse_args(["stability", "TwoBarTether", "--set", "eps1=0.2",
                              "--sweep", "inclination=10deg:30deg:3"])
    assert args.model == "TwoBarTether" and args.sweep == ["inclination=10deg:30deg:3"]
    args = parser.parse_args(["reproduce", "--out", "x", "--full", "--sections", "one-bar"])
    assert args.full and args.out == "x" and args.sections == ["one-bar"]


def test_reproduce_refuses_unknown_sections_before_running(tmp_path, capsys):
    """``--sections nosuch`` is a usage error (exit 2) naming the valid sections, and
    reproduce() raises before it writes anything."""
    from spintether_fmu.app.cli import main
    from spintether_fmu.app.report import reproduce, section_names

    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--out", str(tmp_path / "r"), "--sections", "nosuch"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "nosuch" in err and all(name in err for name in section_names())
    with pytest.raises(ValueError, match="frequencies"):
        reproduce(tmp_path / "r", sections=["frequencies", "nosuch"], progress=False)
    assert not (tmp_path / "r").exists()


def test_reproduce_exits_1_and_names_a_failed_section(tmp_path, capsys, monkeypatch):
    """A section that raises is written into the report as failed and the others still
    run, but ``spintether reproduce`` then exits 1 and names the section on stderr (the
    wheel walk of issue 15 found a failed section behind exit status 0)."""
    from spintether_fmu.app import report
    from spintether_fmu.app.cli import main

    def broken(doc, full, step):
        raise FileNotFoundError("no scenario here")

    monkeypatch.setattr(report, "_writer", lambda section: broken)
    code = main(["reproduce", "--out", str(tmp_path / "r"), "--sections", "one-bar",
                 "--no-progress"])
    captured = capsys.readouterr()
    assert code == 1
    assert "reproduce: one-bar failed: FileNotFoundError: no scenario here" in captured.out
    assert "1 section(s) failed: one-bar" in captured.err
    assert "Section 'one-bar' failed" in (tmp_path / "r" / "report.md").read_text()


def test_reproduce_help_lists_sections_defaults_and_an_example(capsys):
    from spintether_fmu.app.report import SECTIONS

    with pytest.raises(SystemExit):
        _parser().parse_args(["reproduce", "--help"])
    text = capsys.readouterr().out
    assert "default: out/reproduce" in text and "example:" in text
    assert "spintether reproduce --out out/reproduce --sections" in text
    for section in SECTIONS:
        assert section.name in text and section.summary in text
