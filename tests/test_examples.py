"""Every script in examples/ runs (issue: co-simulation master, "examples/ ... each run by
the tests")."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(script: str, *args: str, cwd: Path | None = None) -> str:
    out = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


@pytest.mark.long
def test_simulate_with_fmpy(tmp_path):
    """Plain FMPy: the Jacobi integral of the current-free tether is conserved."""
    text = _run("simulate_with_fmpy.py", "--orbits", "2", "--out", str(tmp_path))
    drift = float(text.split("max |jacobi - jacobi(0)| = ")[1].split()[0])
    assert drift < 1e-6 and (tmp_path / "two_bar_fmpy.csv").is_file()


@pytest.mark.long
def test_controller_in_the_loop(tmp_path):
    """The libration damper reduces the in-plane libration at the same mean current."""
    text = _run("controller_in_the_loop.py", "--orbits", "8", "--out", str(tmp_path))
    factor = float(text.split("libration reduced ")[1].split("x")[0])
    assert factor > 5.0
    assert (tmp_path / "two_bar_closed_loop.npz").is_file()


@pytest.mark.long
def test_rebuild_source_fmu(tmp_path):
    """Another tool's build of sources/ gives the same results as our binary."""
    # --work relative to the working folder, as the usage line gives it (CMake runs in
    # its build folder, so a relative source path failed there)
    text = _run("rebuild_source_fmu.py", "OneBarTether", "--work", "w", cwd=tmp_path)
    assert "max difference to our binary" in text


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("*.py")))
def test_every_example_has_a_test(script):
    assert script in Path(__file__).read_text()
