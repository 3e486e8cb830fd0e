"""`spintether bench` finds the benchmarks of the checkout it is run in (or the one named),
and the table's notes summarize what the benchmarks printed (issue: packaging, point 4)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

from spintether_fmu.app import cli

CHECKOUT = Path(__file__).resolve().parent.parent


def test_bench_is_found_from_the_checkout_or_a_subfolder(monkeypatch):
    """From the checkout's root and from one of its folders, and with --checkout, the
    command finds bench/run_all.py."""
    script = CHECKOUT / "bench" / "run_all.py"
    monkeypatch.chdir(CHECKOUT / "tests")
    assert cli.find_benchmarks() == script
    assert cli.find_benchmarks(str(CHECKOUT)) == script


def test_a_folder_without_benchmarks_is_named(tmp_path, capsys):
    """--checkout of a folder that is no checkout: exit code 2 and a message naming it."""
    assert cli.main(["bench", "--checkout", str(tmp_path)]) == 2
    assert str(tmp_path) in capsys.readouterr().err


def test_notes_count_the_distinct_lines(monkeypatch):
    """Printed lines become one note each, counted; lines that differ only in numbers
    (CVode's 'At t = ...') are one note."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        monkeypatch.setenv(var, "1")      # run_all sets them at import: restored after
    spec = importlib.util.spec_from_file_location("run_all", CHECKOUT / "bench" / "run_all.py")
    run_all = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run_all)
    lines = ['Warning: missing input for variable "eps2"'] * 3 + [
        "[ERROR][rank 0][cvode.c:1478][CVode] At t = 1.07, mxstep steps taken",
        "[ERROR][rank 0][cvode.c:1478][CVode] At t = 0.79, mxstep steps taken", ""]
    notes = run_all.notes("bench_x", lines)
    assert notes == ['bench_x: Warning: missing input for variable "eps2" (3x)',
                     "bench_x: [ERROR][rank 0][cvode.c:1478][CVode] At t = 1.07, mxstep steps "
                     "taken (2x)"]


@pytest.mark.long
def test_every_benchmark_module_imports():
    """Each bench/bench_*.py imports against the current package (the wheel walk of issue
    15 found `spintether bench` failing on bench_scaling's import of a name that moved)."""
    code = ("import importlib, pathlib, sys; sys.path.insert(0, 'bench'); "
            "[importlib.import_module(p.stem) for p in sorted(pathlib.Path('bench')"
            ".glob('bench_*.py'))]")
    out = subprocess.run([sys.executable, "-c", code], cwd=CHECKOUT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]


def _bench_heyoka(monkeypatch):
    monkeypatch.syspath_prepend(str(CHECKOUT / "bench"))
    import bench_heyoka
    return bench_heyoka


def test_heyoka_bench_takes_the_loosest_refined_tolerance_that_meets_the_target(monkeypatch):
    """bench_heyoka.cheapest ("each path at its cheapest setting", issue 17): with an end
    error of 3 tol, the target 1.5e-5 is met from tol 5e-6 on. The grid 10^(-k/2) first
    meets it at 10^-5.5; the refinement in steps of 10^(1/8) from 10^-5 takes 10^-5.375
    (error 1.26e-5), not the grid point, and not 10^-5.25 (1.69e-5, a miss). A tolerance at
    which the path fails (FMIError) is passed over; a target met nowhere reports the best
    error reached."""
    from spintether_fmu.fmi import FMIError

    bench = _bench_heyoka(monkeypatch)

    def run(tol):
        if 1e-5 < tol < 1e-4:
            raise FMIError("fmi2DoStep", 3, [])
        return 3.0 * tol

    grid = [10 ** (-k / 2) for k in range(8, 15)]
    found = bench.cheapest(run, grid, lambda x: x, (1.5e-5, 1e-9))
    seconds, tol, err = found[1.5e-5]
    assert tol == pytest.approx(10 ** -5.375, rel=1e-12)
    assert err == pytest.approx(3 * 10 ** -5.375, rel=1e-12) and seconds >= 0.0
    seconds, tol, err = found[1e-9]
    assert seconds != seconds and tol != tol
    assert err == pytest.approx(3e-7, rel=1e-12)     # the tightest grid point, 1e-7


def test_heyoka_bench_times_the_contenders_in_turn(monkeypatch):
    """The benchmarks' alternated_best (bench/common.py; bench_heyoka, bench_scaling and
    bench_stability time their comparisons with it): the calls run in turn (a, b, c, a, b,
    c, ...) for at least `repeat` rounds, so that a drift of the machine's speed reaches
    every call alike; one least time per call."""
    bench = _bench_heyoka(monkeypatch)
    order: list[str] = []
    calls = [lambda name=name: order.append(name) for name in "abc"]
    times = bench.alternated_best(calls, repeat=3, budget=0.0)
    assert order == list("abc") * 3
    assert len(times) == 3 and all(t >= 0.0 for t in times)
