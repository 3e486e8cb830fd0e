"""An installed (non-editable) package carries its C sources and builds its FMUs; it claims
one namespace, so a user's own ``cosim/`` or ``controllers/`` package shadows nothing."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

#: closed loops, wheels and report sections over many orbits: out of the fast tier
pytestmark = pytest.mark.long

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel_site(tmp_path_factory) -> tuple[Path, Path]:
    """(wheel, folder it is installed into with pip --target)."""
    tmp = tmp_path_factory.mktemp("wheel")
    wheels = tmp / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                    str(wheels), str(ROOT)], check=True, timeout=600)
    wheel = next(wheels.glob("spintether_fmu-*.whl"))
    site = tmp / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                    str(site), str(wheel)], check=True, timeout=600)
    return wheel, site


def test_wheel_install_builds_an_fmu(tmp_path, wheel_site):
    """pip wheel -> install into a folder -> outside the checkout, fmu_path builds a model
    from the packaged sources."""
    _, site = wheel_site
    env = dict(os.environ, PYTHONPATH=str(site), SPINTETHER_FMU_DIR=str(tmp_path / "fmus"))
    code = ("import spintether_fmu, fmpy; r = spintether_fmu.source_root(); "
            "p = spintether_fmu.fmu_path('OneBarTether'); "
            "print(r); print(p); print(fmpy.simulate_fmu(str(p), stop_time=1.0)['jacobi'][-1])")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    root, fmu, _ = out.stdout.splitlines()
    assert root.startswith(str(site)) and "_fmu_src" in root
    assert Path(fmu).is_file() and fmu.startswith(str(tmp_path / "fmus"))


def test_the_wheel_claims_one_namespace(wheel_site):
    """Every module of the wheel is under spintether_fmu/ (no top-level cosim or
    controllers package that a user's folder of the same name would shadow)."""
    wheel, _ = wheel_site
    with zipfile.ZipFile(wheel) as zf:
        tops = {name.split("/")[0] for name in zf.namelist()}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"spintether_fmu"}
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    assert {"spintether_fmu/cosim/master.py", "spintether_fmu/controllers/lqr.py",
            "spintether_fmu/app/cli.py"} <= names


def readme_snippets() -> list[str]:
    """The Python code blocks of README.md."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.mark.parametrize("install", ["checkout", "wheel"])
def test_readme_snippets_run_in_a_project_with_its_own_cosim_and_controllers(
        tmp_path, install, request):
    """A user project that keeps its own controllers/ and cosim/ packages (where
    controller-in-the-loop tests keep their controllers) runs every Python snippet of the
    README unchanged, from the editable checkout install and from the wheel."""
    project = tmp_path / "project"
    for package in ("controllers", "cosim"):
        (project / package).mkdir(parents=True)
        (project / package / "__init__.py").write_text(
            f'"""The user\'s own {package} package."""\nMINE = True\n')
    (project / "controllers" / "base.py").write_text("raise ImportError('the user one')\n")
    (project / "cosim" / "master.py").write_text("raise ImportError('the user one')\n")
    snippets = readme_snippets()
    assert len(snippets) >= 2
    env = dict(os.environ)
    if install == "wheel":
        _, site = request.getfixturevalue("wheel_site")
        env["PYTHONPATH"] = str(site)
    check = ("import controllers, cosim, spintether_fmu.cosim.master\n"
             "assert controllers.MINE and cosim.MINE\n")
    for k, code in enumerate(snippets):
        out = subprocess.run([sys.executable, "-c", code + "\n" + check], cwd=project,
                             env=env, capture_output=True, text=True, timeout=600)
        assert out.returncode == 0, f"README snippet {k + 1}:\n{code}\n{out.stderr}"
