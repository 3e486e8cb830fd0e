"""An installed (non-editable) package carries its C sources and builds its FMUs."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_install_builds_an_fmu(tmp_path):
    """pip wheel -> install into a folder -> outside the checkout, fmu_path builds a model
    from the packaged sources."""
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                    str(wheels), str(ROOT)], check=True)
    wheel = next(wheels.glob("spintether_fmu-*.whl"))
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(site), str(wheel)], check=True)
    env = dict(os.environ, PYTHONPATH=str(site), SPINTETHER_FMU_DIR=str(tmp_path / "fmus"))
    code = ("import spintether_fmu, fmpy; r = spintether_fmu.source_root(); "
            "p = spintether_fmu.fmu_path('OneBarTether'); "
            "print(r); print(p); print(fmpy.simulate_fmu(str(p), stop_time=1.0)['jacobi'][-1])")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    root, fmu, _ = out.stdout.splitlines()
    assert root.startswith(str(site)) and "_fmu_src" in root
    assert Path(fmu).is_file() and fmu.startswith(str(tmp_path / "fmus"))
