"""The FMI 3.0 layer under the fuzzer (tests/fuzz/fmi3_fuzz.c, issue 16): random call
sequences and hostile arguments against every FMU's FMI 3.0 build, with AddressSanitizer
and UndefinedBehaviorSanitizer (the library rebuilt from the sources it ships) and under
valgrind (the shipped binary). The oracles are the fuzzer's: what the FMI 3.0 state machine
forbids or what is definitely invalid fails, every failure says why, values returned with
fmi3OK are finite, `time` is the instance's time, a discarded step leaves the FMU as it was,
a damaged serialized state is refused, a restored one continues bit for bit, adjoints are
the transposed directional derivatives."""

from __future__ import annotations

import shutil

import pytest

from fuzz.harness import prepare, run_cycles, run_fuzz
from interop_cases import ALL_FMUS, fmu_of
from test_reliability_valgrind import MEMCHECK, VALGRIND, _check

CALLS, SEED = 10_000, 20261217
pytestmark = [pytest.mark.long,
              pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                 reason="needs a C compiler")]


@pytest.mark.parametrize("case", ALL_FMUS)
def test_fuzzed_fmi3_calls_give_no_sanitizer_report_and_no_violation(case, tmp_path):
    """10^4 fuzzed FMI 3.0 calls: exit code 0 (no sanitizer report, crash or oracle
    violation); the run reached Step Mode and Continuous-Time Mode (successful doSteps and
    integrator steps), refused misuse and restored FMU states."""
    target = prepare(fmu_of(case, 3), tmp_path / "fuzz")
    report = run_fuzz(target, seed=SEED, n_calls=CALLS, step=0.1 * target.step)
    assert report.returncode == 0 and report.violations == 0, report.stderr[-4000:]
    assert not report.sanitizer_reports, report.stderr[-4000:]
    calls = report.calls
    for fn in ("fmi3DoStep", "fmi3CompletedIntegratorStep", "fmi3SetFMUState",
               "fmi3GetAdjointDerivative", "fmi3DeserializeFMUState"):
        assert calls[fn][1] > 0, (fn, calls.get(fn))          # some succeeded
    assert report.misuse_calls > 0.1 * CALLS


@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")
@pytest.mark.parametrize("case", ALL_FMUS)
def test_fmi3_cycles_and_fuzzed_calls_are_clean_under_valgrind(case, tmp_path):
    """The shipped FMI 3.0 binary under memcheck: ME and CS cycles (instantiate, steps, FMU
    state serialized and restored, bit-identical continuation, reset, free), then 3 10^3
    fuzzed calls: zero memcheck errors, no lost memory."""
    target = prepare(fmu_of(case, 3), tmp_path / "plain", sanitize=False)
    cycles = run_cycles(target, 2, 25, step=1e-3 * target.step, wrapper=MEMCHECK)
    assert "CYCLES 2 OK" in cycles.stdout, cycles.stderr[-3000:]
    _check(cycles.stderr, cycles.returncode)
    report = run_fuzz(target, seed=SEED, n_calls=3000, step=0.1 * target.step,
                      wrapper=MEMCHECK)
    assert report.violations == 0, report.stderr[-3000:]
    _check(report.stderr, report.returncode)
