"""The documentation site builds, warning-free and with every cross-reference resolved,
and has the pages it promises (issue: documentation, "the docs build runs in the README's
test command (warnings are errors; broken cross-references fail)").

The build runs the tutorials (sphinx-gallery), so their code and figures are checked too.
"""

from __future__ import annotations

import html as html_text
import os
import re
import time
from pathlib import Path

import pytest

import spintether_fmu
from spintether_fmu.app import docs
from spintether_fmu.app.api_inventory import public_modules
from spintether_fmu.app.cli import build_parser
from spintether_fmu.app.model_reference import KIND_TITLES, model_reference

#: the tutorials beside these tests (in a checkout the folder docs_source() finds; an
#: installed sdist has them too, though the package then has no checkout)
TUTORIALS = sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "docs" /
                                    "tutorials").glob("tutorial_*.py"))
#: the tutorials the site promises (issue 19 asked for the last two)
PROMISED_TUTORIALS = ("tutorial_01_models_in_fmpy", "tutorial_02_controller_and_test",
                      "tutorial_03_two_bar_floquet", "tutorial_04_spin_plane",
                      "tutorial_05_formation", "tutorial_06_closed_loops",
                      "tutorial_07_other_tools", "tutorial_08_orbital_maneuvering")


def _script_output(site, name: str) -> str:
    """The printed output of a tutorial's run, as text."""
    page = (site / "auto_tutorials" / f"{name}.html").read_text(encoding="utf-8")
    blocks = re.findall(r'class="sphx-glr-script-out[^"]*">.*?<pre>(.*?)</pre>', page,
                        flags=re.DOTALL)
    return html_text.unescape(re.sub(r"<[^>]+>", "", "\n".join(blocks)))


def _check_tutorials(site):
    """Each promised tutorial's page exists, holds the output of its run, and shows at
    least one figure that the run drew."""
    assert set(PROMISED_TUTORIALS) <= set(TUTORIALS)
    for name in TUTORIALS:
        html = (site / "auto_tutorials" / f"{name}.html").read_text(encoding="utf-8")
        assert "sphx-glr-script-out" in html, f"{name}: no output of the run"
        figures = re.findall(rf'src="\.\./(_images/sphx_glr_{name}_\d+\.png)"', html)
        assert figures, f"{name}: no figure"
        assert all((site / f).stat().st_size > 5000 for f in figures)


def _check_tutorial_claims(site):
    """What the new tutorials' text says their runs show, their printed output shows:
    libcosim and Ecos equal FMPy bit for bit (FMI 2.0; Ecos and FMPy also with the FMI 3.0
    FMU); the plugin's fixtures and assertions pass the damper's claim and fail the too
    strong one under pytest, with the plot saved; the closed-loop deorbit achieves its
    optimal-plane prediction within 2 %."""
    tools = _script_output(site, "tutorial_07_other_tools")
    for engine in ("libcosim", "Ecos    "):
        assert (f"{engine}: largest |difference| from FMPy: time 0.0e+00, theta1 0.0e+00, "
                "phi1 0.0e+00 rad") in tools, engine
    for engine in ("FMPy", "Ecos"):
        assert f"FMI 3.0 in {engine}: largest |d theta1| from the FMI 2.0 FMU in FMPy = " \
               "0.0e+00 rad" in tools, engine
    tests = _script_output(site, "tutorial_02_controller_and_test")
    assert "test_damper_settles_the_libration_by_orbit_4: PASSED" in tests
    assert "test_damper_settles_the_libration_by_orbit_2: FAILED" in tests
    assert "ControlAssertionError: tether.theta1 does not settle by" in tests
    assert "plot of the offending signal: <project>/plots/" in tests
    maneuver = _script_output(site, "tutorial_08_orbital_maneuvering")
    found = re.search(r"achieved / optimal-plane prediction = ([0-9.]+)", maneuver)
    assert found, "tutorial_08 prints no achieved / predicted ratio"
    assert abs(float(found.group(1)) - 1.0) < 0.02, found.group(1)


def _check_model_pages(site):
    """Every model of :func:`spintether_fmu.models` has its page, with every declared
    variable on it."""
    for name in spintether_fmu.models():
        html = (site / "models" / "generated" / f"{name}.html").read_text(encoding="utf-8")
        for var in spintether_fmu.describe(name).variables:
            assert f">{var.name}<" in html, f"{name}: {var.name} missing"


def _check_api_pages(site):
    """Every public module has its API page, with each of its own public names on it."""
    from spintether_fmu.app.api_inventory import module_names

    for module in public_modules():
        html = (site / "api" / "generated" / f"{module}.html").read_text(encoding="utf-8")
        for entry in module_names(module):
            if not entry.is_reexport:
                assert f'id="{entry.name}"' in html, entry.name


@pytest.mark.long
def test_site_builds_strict_with_every_promised_page(tmp_path):
    """``sphinx-build -W -n`` succeeds (no warning, no broken reference; the tutorials run)
    and writes the front page, Getting started, the indexes, every tutorial with its
    output and figures, one page per model with all its variables, one page per public
    module with all its names. (One test: the build is the expensive part, and xdist
    would build once per worker for a module fixture.)"""
    site = docs.build_docs(tmp_path, strict=True, quiet=True).parent
    for page in ("index.html", "getting_started.html", "auto_tutorials/index.html",
                 "models/index.html", "api/index.html", "genindex.html", "search.html"):
        assert (site / page).is_file(), page
    _check_tutorials(site)
    _check_tutorial_claims(site)
    _check_model_pages(site)
    _check_api_pages(site)


@pytest.mark.long
@pytest.mark.parametrize("name", ["TwoBarTether", "TetheredFormation"])
def test_model_reference_is_generated_from_the_declaration(name):
    """The page holds each variable with its unit and value reference, one section per
    kind of variable, the README's sections and the Co-Simulation settings."""
    decl = spintether_fmu.describe(name)
    page = model_reference(name)
    for var in decl.variables:
        assert re.search(rf"\| {var.value_reference} \| `{re.escape(var.name)}` \| "
                         rf"`{re.escape(var.unit)}` \|", page), var.name
    for kind, title in KIND_TITLES.items():
        assert (f"### {title}" in page) == bool(
            [v for v in decl.by_kind(kind) if not v.name.startswith("cs_")])
    readme = (decl.folder / "README.md").read_text(encoding="utf-8")
    for heading in re.findall(r"^## .*$", readme, flags=re.MULTILINE):
        assert heading in page
    assert "## Co-Simulation settings" in page and "`cs_tolerance`" in page


def test_docs_command_is_registered():
    """``spintether docs --out DIR`` parses to the docs command."""
    args = build_parser().parse_args(["docs", "--out", "somewhere"])
    assert args.out == "somewhere" and not args.lenient


def test_docs_outside_a_checkout_says_it_needs_one(tmp_path, monkeypatch, capsys):
    """Installed from a wheel (no docs/ beside the package) the command explains that it
    needs a source checkout and exits with status 2."""
    monkeypatch.setattr(docs, "__file__", str(tmp_path / "site" / "spintether_fmu" / "app"
                                              / "docs.py"))
    with pytest.raises(docs.DocsError, match="source checkout"):
        docs.docs_source()
    assert build_parser().parse_args(["docs"]).func(build_parser().parse_args(["docs"])) == 2
    assert "source checkout" in capsys.readouterr().err


def test_sync_copies_changes_only_and_keeps_generated_pages(tmp_path):
    """The build's source copy: changed files are copied, unchanged ones keep their
    modification time (incremental builds), stale ones go, generated pages stay."""
    src, dst = tmp_path / "docs", tmp_path / "copy"
    (src / "tutorials").mkdir(parents=True)
    (src / "index.rst").write_text("a")
    (src / "tutorials" / "t.py").write_text("b")
    docs._sync(src, dst)
    stamp = (dst / "index.rst").stat().st_mtime_ns
    (dst / "stale.rst").write_text("old")
    (dst / "api" / "generated").mkdir(parents=True)
    (dst / "api" / "generated" / "page.rst").write_text("generated")
    time.sleep(0.01)
    (src / "tutorials" / "t.py").write_text("changed")
    docs._sync(src, dst)
    assert (dst / "index.rst").stat().st_mtime_ns == stamp
    assert (dst / "tutorials" / "t.py").read_text() == "changed"
    assert not (dst / "stale.rst").exists()
    assert (dst / "api" / "generated" / "page.rst").is_file()
    assert os.listdir(dst / "api" / "generated") == ["page.rst"]
