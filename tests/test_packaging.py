"""An installed (non-editable) package carries its C sources and builds its FMUs; it claims
one namespace, so a user's own ``cosim/`` or ``controllers/`` package shadows nothing."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tarfile
import tomllib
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


def test_the_wheel_carries_the_scenarios_and_the_derivation_scripts(wheel_site):
    """Every scenario file and the derivation scripts that the physics tests run from the
    installed sources (derive.py, reference_rhs.py; the other files of fmu_src/ are
    tests/test_declared_once.py's) are in the wheel; the installed package finds its
    scenarios by name."""
    wheel, site = wheel_site
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    scripts = {f"spintether_fmu/_fmu_src/{p.relative_to(ROOT / 'fmu_src').as_posix()}"
               for p in (ROOT / "fmu_src").rglob("*.py")}
    scenarios = {f"spintether_fmu/scenarios/{p.name}" for p in (ROOT / "scenarios").glob("*.toml")}
    assert scripts and not scripts - names
    assert scenarios and not scenarios - names
    env = dict(os.environ, PYTHONPATH=str(site))
    # maneuver closed-loop and reproduce's maneuvering section too (the wheel walk of
    # issue 15: they looked for scenarios/ of a checkout and failed)
    code = ("from spintether_fmu.cosim.scenario import shipped_scenarios as s; "
            "from spintether_fmu.app.maneuver import MANEUVER_SCENARIOS, scenario_path; "
            "print(sorted(s())); print(s()['spin_hold']); "
            "print(*(scenario_path(n) for n in MANEUVER_SCENARIOS), sep='\\n')")
    out = subprocess.run([sys.executable, "-c", code], cwd=site.parent, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    listed, hold, *maneuvers = out.stdout.splitlines()
    assert listed == str(sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml")))
    assert hold.startswith(str(site))
    assert len(maneuvers) == 4 and all(m.startswith(str(site)) for m in maneuvers)


# ---- the sdist and the dependency floors ---------------------------------------------------

def floors() -> list[str]:
    """``name==version`` for every core dependency at its lowest declared version."""
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    pins = []
    for dep in deps:
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)>=([0-9][0-9.]*)", dep)
        assert match, f"dependency {dep!r} has no plain lower bound (name>=version)"
        pins.append(f"{match[1]}=={match[2]}")
    return pins


def test_every_dependency_declares_a_floor():
    assert len(floors()) >= 8


@pytest.fixture(scope="module")
def sdist(tmp_path_factory) -> Path:
    """The sdist of the checkout (python -m build --sdist), unpacked; its root folder."""
    tmp = tmp_path_factory.mktemp("sdist")
    subprocess.run([sys.executable, "-m", "build", "--sdist", "--outdir", str(tmp / "dist"),
                    str(ROOT)], check=True, capture_output=True, timeout=600)
    archive = next((tmp / "dist").glob("spintether_fmu-*.tar.gz"))
    with tarfile.open(archive) as tar:
        tar.extractall(tmp / "unpacked", filter="data")
    return next((tmp / "unpacked").iterdir())


def tracked_files() -> list[str] | None:
    """The files git tracks in this checkout (None outside a git checkout, e.g. in an
    unpacked sdist)."""
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True,
                             timeout=60)
    except FileNotFoundError:
        return None
    return out.stdout.splitlines() if out.returncode == 0 and out.stdout else None


@pytest.mark.long
def test_the_sdist_carries_every_file_of_the_checkout(sdist):
    """Every tracked file is in the sdist (tests with tests/models and tests/c, scenarios,
    examples, bench, the derivation scripts), except the CI script and .gitignore."""
    tracked = tracked_files()
    if tracked is None:
        pytest.skip("not a git checkout")
    missing = [f for f in tracked if not f.startswith(".") and not (sdist / f).is_file()]
    assert not missing, f"not in the sdist: {missing}"


#: a smoke subset of the fast tier that touches every core dependency: fmpy's CVode and
#: the FMU build (markdown), the CLI with its progress bar (tqdm) and plot (matplotlib),
#: control and scipy (LQR), daqp and osqp (MPC), the README snippets, and files only the sdist
#: carries (tests/models, scenarios/, examples/)
SMOKE = ["tests/test_master.py::test_results_round_trip_through_csv_and_npz",
         "tests/test_master.py::test_scenario_runs_from_the_command_line",
         "tests/test_controllers_lqr.py::test_periodic_lqr_with_constant_matrices_is_dlqr",
         "tests/test_controllers_lqr.py::test_discretize_is_exact_for_a_double_integrator",
         "tests/test_controllers_mpc.py::test_qp_equals_dense_scipy_solution_random_instance",
         "tests/test_plots.py",
         "tests/test_plugin.py::test_overshoot_is_the_textbook_value",
         "tests/test_plugin.py::test_command_limits_and_slew_rate",
         "tests/test_plugin.py::test_plugin_fixtures_and_failure_plot_in_a_user_suite[default]",
         "tests/test_controllers_scenarios.py::test_every_closed_loop_has_a_scenario",
         "tests/test_examples.py::test_simulate_with_fmpy",
         "tests/test_packaging.py::test_readme_snippets_run_in_a_project_with_its_own_"
         "cosim_and_controllers[checkout]"]


def venv_with(tmp: Path, *requirements: str) -> Path:
    """A fresh venv in ``tmp`` with ``requirements`` installed by pip; its python."""
    subprocess.run([sys.executable, "-m", "venv", str(tmp / "venv")], check=True, timeout=300)
    python = tmp / "venv" / "bin" / "python"
    out = subprocess.run([str(python), "-m", "pip", "install", "-q", *requirements],
                         capture_output=True, text=True, timeout=1200)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return python


def run_tests(python: Path, root: Path, tmp: Path, *args: str) -> subprocess.CompletedProcess:
    """pytest of the venv on the tests under ``root``, importing the installed package,
    not the source folder: pytest is started as a script from another folder, so neither
    it nor the tests' subprocesses (``python -m spintether_fmu``) find root on sys.path."""
    env = dict(os.environ, SPINTETHER_FMU_DIR=str(tmp / "fmus"), MPLBACKEND="Agg")
    env.pop("PYTHONPATH", None)
    elsewhere = tmp / "cwd"
    elsewhere.mkdir(exist_ok=True)
    paths = [str(root / a) if a.startswith("tests/") else a for a in args]
    return subprocess.run([str(python.parent / "pytest"), "-p", "no:cacheprovider",
                           "-p", "no:warnings", "--tb=short", "-rfE", "--rootdir", str(root),
                           "-c", str(root / "pyproject.toml"), *paths],
                          cwd=elsewhere, env=env, capture_output=True, text=True,
                          timeout=1800)


@pytest.mark.long
def test_the_sdist_installs_at_the_dependency_floors_and_passes_its_smoke_tests(
        sdist, tmp_path):
    """A fresh venv gets exactly the lowest declared version of every core dependency
    (pip resolves them together with the package's own requirements, so a floor that
    contradicts another's requirement fails here) and the package from the unpacked
    sdist; the sdist's own tests of the smoke subset pass there."""
    python = venv_with(tmp_path, str(sdist), *floors(), "pytest", "hypothesis")
    check = ("import sys\nfrom importlib.metadata import version\n"
             "from packaging.version import Version\n"
             "for pin in sys.argv[1:]:\n    name, floor = pin.split('==')\n"
             "    if Version(version(name)) != Version(floor): print(pin, version(name))\n")
    off = subprocess.run([str(python), "-c", check, *floors()], capture_output=True,
                         text=True, timeout=120)
    assert off.returncode == 0 and not off.stdout, f"not at the floor: {off.stdout}{off.stderr}"
    run = run_tests(python, sdist, tmp_path, "-q", "-m", "not slow", *SMOKE)
    assert run.returncode == 0, run.stdout[-6000:] + run.stderr[-3000:]
    assert re.search(r"\d+ passed", run.stdout) and "failed" not in run.stdout


@pytest.mark.slow
def test_the_sdist_passes_its_fast_tier(sdist, tmp_path):
    """The unpacked sdist, installed with its test extra in a fresh venv, passes the whole
    fast tier (pytest -m 'not slow and not long') from its own tests."""
    python = venv_with(tmp_path, f"{sdist}[test]")
    # the tests folder named: pytest reads testpaths only when started from the rootdir
    run = run_tests(python, sdist, tmp_path, "-q", "-n", "2", "-m", "not slow and not long",
                    "tests/")
    assert run.returncode == 0, run.stdout[-6000:] + run.stderr[-3000:]
