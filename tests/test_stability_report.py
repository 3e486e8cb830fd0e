"""``spintether reproduce`` on the reduced grid: the report is written with its figures,
every section succeeds, and the key comparisons come out as computed. The whole reduced
report is marked slow (about a minute on two idle cores: run it as its own CI step,
``spintether reproduce``); the default run builds two cheap sections."""

from __future__ import annotations

import re

import pytest

from spintether_fmu.app.commands import add_commands, parse_value

#: closed loops, wheels and report sections over many orbits: out of the fast tier
pytestmark = pytest.mark.long


def test_cheap_sections_write_their_tables_and_figure(tmp_path):
    """Sections 1 (Fig. 2 frequencies) and 4 (one-bar σ) of the report."""
    from spintether_fmu.app.report import reproduce

    text = reproduce(tmp_path, sections=["frequencies", "one-bar"],
                     log=lambda *_: None).read_text(encoding="utf-8")
    assert "failed:**" not in text
    assert (tmp_path / "fig2_frequencies.png").stat().st_size > 10_000
    assert "| ProSEDS Λ*, ω2*, ω4* | 0.475, 8.437, 8.496 | 0.4750, 8.4366, 8.4956 |" in text
    row = re.search(r"^\| 45 \| 0.123413 \| ([0-9.]+) \| ([0-9.]+) \|", text, re.M)
    assert abs(float(row.group(2)) - 1) < 1e-3          # σ/ref at ε = 0.02


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The whole report on the reduced (CI) grid: `spintether reproduce` as CI runs it."""
    from spintether_fmu.app.report import reproduce

    out = tmp_path_factory.mktemp("reproduce")
    path = reproduce(out, full=False, log=lambda *_: None)
    return out, path.read_text(encoding="utf-8")


def test_report_has_every_section_and_figure(report):
    out, text = report
    assert "failed:**" not in text
    for figure in ("fig2_frequencies", "fig4_proseds_orbits", "fig5_proseds_moduli",
                   "fig6_proseds_sigma", "fig7_uniform_orbits", "fig8_uniform_bifurcations",
                   "fig9_uniform_delta", "fig10_uniform_inclination",
                   "ext_damping_modulation", "formation_stability_map"):
        assert (out / f"{figure}.png").stat().st_size > 10_000, figure
        assert f"({figure}.png)" in text


def test_report_printed_coefficients_match_except_the_two_misprints(report):
    """Eqs. (12)-(15): all printed coefficients but the misprinted −5.92 equal ours cut
    to their digits."""
    _, text = report
    rows = re.findall(r"^\| ([θφ]\d: [^|]+)\| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", text, re.M)
    assert len(rows) == 23
    bad = [r for r in rows if "no" in r[3]]
    assert [r[1].strip() for r in bad] == ["-5.92"]


def test_report_classifies_the_slides_cases(report):
    _, text = report
    assert re.search(r"\| I \|.*stable equilibrium \| fixed point of the one-orbit map.*"
                     r"elliptic", text)
    assert re.search(r"\| II \|.*unstable equilibrium \| fixed point of the one-orbit map.*"
                     r"hyperbolic", text)
    assert re.search(r"\| III \|.*periodic orbit \| fixed point of the two-orbit map", text)
    assert text.count("index sum = 2") == 2


def test_cli_parses_degrees_and_registers_commands():
    import argparse

    assert parse_value("45deg") == pytest.approx(0.7853981633974483)
    parser = argparse.ArgumentParser()
    add_commands(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["stability", "TwoBarTether", "--set", "eps1=0.2",
                              "--sweep", "inclination=10deg:30deg:3"])
    assert args.model == "TwoBarTether" and args.sweep == ["inclination=10deg:30deg:3"]
    args = parser.parse_args(["reproduce", "--out", "x", "--full"])
    assert args.full and args.out == "x"
