"""Issue 9: valgrind (memcheck, --leak-check=full) on the shipped FMU binaries.

Two programs of tests/fuzz/fmi_fuzz.c run under valgrind against each FMU's own
``binaries/linux64/<id>.so``: instantiate / simulate / take, serialize, deserialize and
restore a state / reset / free cycles for Model Exchange and Co-Simulation (which also
checks that the run from a restored state is bit-identical), and a short fuzzing run.
The claim: no invalid read or write, no use of uninitialised values, nothing definitely,
indirectly or possibly lost. (Memory "still reachable" at exit is the dynamic loader's:
the fuzzer never unloads the library, so that reports keep their symbols.)

A longer check over every model: scripts/valgrind_check.sh.
"""

from __future__ import annotations

import re
import shutil

import pytest

from fmu_cases import ALL_FMUS, fmu_file
from fuzz.harness import prepare, run_cycles, run_fuzz

VALGRIND = shutil.which("valgrind")
pytestmark = [pytest.mark.long,   # instrumented builds: out of the fast tier
              pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")]

#: memcheck with every error kind fatal; leaks of the kinds that mean lost memory
MEMCHECK = [VALGRIND or "valgrind", "--tool=memcheck", "--leak-check=full",
            "--show-leak-kinds=definite,indirect,possible",
            "--errors-for-leak-kinds=definite,indirect,possible", "--track-origins=yes",
            "--error-exitcode=99"]
CYCLES, CYCLE_STEPS = 2, 25
FUZZ_CALLS = 10_000


def _check(stderr: str, returncode: int) -> None:
    summary = re.search(r"ERROR SUMMARY: (\d+) errors", stderr)
    assert summary is not None, stderr[-3000:]
    assert int(summary.group(1)) == 0, stderr[-6000:]
    assert returncode == 0, stderr[-6000:]
    for kind in ("definitely", "indirectly", "possibly"):
        lost = re.search(rf"{kind} lost: ([\d,]+) bytes", stderr)
        assert lost is None or lost.group(1) == "0", stderr[-6000:]


@pytest.fixture(scope="module")
def plain_targets(tmp_path_factory):
    """The fuzzer built without sanitizers, loading each FMU's shipped binary."""
    root = tmp_path_factory.mktemp("valgrind")
    return {case: prepare(fmu_file(case), root / case.replace(":", "_"), sanitize=False)
            for case in ALL_FMUS}


@pytest.mark.parametrize("case", ALL_FMUS)
def test_instantiate_simulate_serialize_free_cycles_are_clean_under_valgrind(case,
                                                                               plain_targets):
    """ME and CS cycles with state serialization and fmi2Reset: zero memcheck errors, no
    lost memory, bit-identical continuation from the restored state."""
    target = plain_targets[case]
    # short communication steps: the point is memory, not the cost of the physics
    result = run_cycles(target, CYCLES, CYCLE_STEPS, step=1e-3 * target.step, wrapper=MEMCHECK)
    assert f"CYCLES {CYCLES} OK" in result.stdout, result.stderr[-3000:]
    _check(result.stderr, result.returncode)


@pytest.mark.parametrize("case", ALL_FMUS)
def test_fuzzed_calls_are_clean_under_valgrind(case, plain_targets):
    """10^4 fuzzed calls on the shipped binary: zero memcheck errors, no lost memory, no
    oracle violation."""
    target = plain_targets[case]
    report = run_fuzz(target, seed=99, n_calls=FUZZ_CALLS, step=0.1 * target.step,
                      wrapper=MEMCHECK)
    assert report.violations == 0, report.stderr[-3000:]
    assert report.total_calls >= FUZZ_CALLS, report.stderr[-3000:]
    _check(report.stderr, report.returncode)
