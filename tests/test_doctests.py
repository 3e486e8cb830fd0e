"""The documentation's examples run (issue: documentation, "the README's and the
docstrings' examples run in the test suite").

* every docstring example (``>>>``) of every public module, with :mod:`doctest`;
* the README's Python blocks, in order, in one namespace (as a reader pastes them);
* the Getting started page's Python blocks likewise, and its shell commands are the
  README's (so the two cannot drift apart).

Examples run in a temporary folder (some write files). A ``+SKIP`` needs a reason, a
comment before the directive (``tests/test_docstrings.py`` checks that).
"""

from __future__ import annotations

import doctest
import importlib
import re
import textwrap
from pathlib import Path

import pytest

from spintether_fmu.app.api_inventory import public_modules

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
GETTING_STARTED = ROOT / "docs" / "getting_started.rst"

#: examples build FMUs and run simulations: out of the fast tier
pytestmark = pytest.mark.long


@pytest.mark.parametrize("module", public_modules())
def test_docstring_examples_run(module, tmp_path, monkeypatch):
    """The module's docstring examples give the output they show."""
    monkeypatch.chdir(tmp_path)
    tests = [t for t in doctest.DocTestFinder(exclude_empty=True).find(
        importlib.import_module(module)) if t.examples]
    runner = doctest.DocTestRunner(
        optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    for test in tests:
        runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)


def _markdown_blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.MULTILINE | re.DOTALL)


def _rst_blocks(text: str, language: str) -> list[str]:
    """The bodies of ``.. code-block:: <language>`` directives (indented after a blank
    line), dedented."""
    blocks = []
    for match in re.finditer(rf"^\.\. code-block:: {language}\n\n((?:(?:   .*)?\n)+)",
                             text, flags=re.MULTILINE):
        blocks.append(textwrap.dedent(match.group(1)).strip() + "\n")
    return blocks


def _run_in_order(blocks: list[str], where: str) -> dict:
    namespace: dict = {"__name__": "__main__"}
    for k, block in enumerate(blocks):
        exec(compile(block, f"{where}, Python block {k + 1}", "exec"), namespace)
    return namespace


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    """The README's "Using it" examples run as written (and write what they say)."""
    blocks = _markdown_blocks(README.read_text(encoding="utf-8"), "python")
    assert blocks, "README.md has no ```python blocks"
    monkeypatch.chdir(tmp_path)
    namespace = _run_in_order(blocks, "README.md")
    assert "result" in namespace


def test_getting_started_python_blocks_run(tmp_path, monkeypatch, capsys):
    """Getting started: the FMU run conserves the Jacobi integral, the controller keeps its
    command in its bounds (the page's own assertion), the sweep finds an unstable pair
    at ε1 = 0.5 (|λ| ≈ 1.069, the demo's number)."""
    import numpy as np

    blocks = _rst_blocks(GETTING_STARTED.read_text(encoding="utf-8"), "python")
    assert len(blocks) == 3
    monkeypatch.chdir(tmp_path)
    namespace = _run_in_order(blocks, "getting_started.rst")
    assert namespace["drift"] < 1e-6
    last = namespace["sweeps"].records[-1]
    assert abs(np.max(np.abs(last["multipliers"])) - 1.0689) < 1e-3
    assert "TwoBarTether" in capsys.readouterr().out


def test_getting_started_commands_are_the_readme_s():
    """Every shell command of the Getting started page is written the same in the
    README."""
    readme = README.read_text(encoding="utf-8")
    commands = [line for block in _rst_blocks(GETTING_STARTED.read_text(encoding="utf-8"),
                                              "sh") for line in block.splitlines() if line]
    assert len(commands) >= 3
    missing = [c for c in commands if c not in readme]
    assert not missing, f"not in README.md: {missing}"
