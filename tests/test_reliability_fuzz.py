"""Issue 9: the FMI API of every FMU survives a fuzzer under AddressSanitizer and
UndefinedBehaviorSanitizer.

tests/fuzz/fmi_fuzz.c drives three instances of an FMU with random call sequences and
hostile arguments (wrong call order, unknown value references, wrong array sizes,
NaN/Inf/huge values, repeated instantiate/free, reset mid-run, damaged and forged
serialized states, FMU states of another model). Its oracles: every misuse returns
fmi2Discard/fmi2Error, every non-OK status comes with a logged message, nothing returned
with fmi2OK is NaN, a discarded step keeps a finite state. The FMU's library is rebuilt from
the sources it ships, with the sanitizers; any sanitizer report aborts the run.

A longer run: scripts/fuzz_long.py.
"""

from __future__ import annotations

import shutil
from concurrent.futures import ThreadPoolExecutor

import pytest

from fmu_cases import ALL_FMUS, fmu_file
from fuzz.harness import FuzzTarget, prepare, run_fuzz

#: calls per FMU in the default suite (the issue's 10^5), and a fixed seed so that a
#: failure reproduces with ``fmi_fuzz LIB fuzz SEED N STEP``
CALLS = 100_000
SEED = 20261213

#: the FMU whose states are passed to every other one (and, for itself, the first model)
FOREIGN = "test:harmonic"

pytestmark = [pytest.mark.long,   # instrumented builds: out of the fast tier
              pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                              reason="needs a C compiler")]


@pytest.fixture(scope="session")
def fuzz_targets(tmp_path_factory) -> dict[str, FuzzTarget]:
    """Every FMU rebuilt with the sanitizers (two at a time: two cores)."""
    root = tmp_path_factory.mktemp("fuzz")
    cases = list(dict.fromkeys(ALL_FMUS + [FOREIGN]))
    for case in cases:
        fmu_file(case)        # build (if stale) serially: the registry locks per model

    def build(case: str) -> tuple[str, FuzzTarget]:
        return case, prepare(fmu_file(case), root / case.replace(":", "_"))

    with ThreadPoolExecutor(max_workers=2) as pool:
        return dict(pool.map(build, cases))


def _foreign_for(case: str) -> str:
    return FOREIGN if case != FOREIGN else next(c for c in ALL_FMUS if c != FOREIGN)


@pytest.mark.parametrize("case", ALL_FMUS)
def test_fuzzed_fmi_calls_give_no_sanitizer_report_and_no_violation(case, fuzz_targets):
    """10^5 fuzzed calls: exit code 0 (no ASan/UBSan/LSan report, no crash, no oracle
    violation), and the run really exercised misuse, every status and the FMU state."""
    target = fuzz_targets[case]
    report = run_fuzz(target, SEED, CALLS, other=fuzz_targets[_foreign_for(case)])
    assert not report.sanitizer_reports, report.stderr[-4000:]
    assert report.returncode == 0, report.stderr[-4000:]
    assert report.violations == 0
    assert report.total_calls >= CALLS
    # the fuzzer is not idling: a large share of definite misuse, all refused
    assert report.misuse_calls > 0.15 * CALLS
    # every function of the API was called (GetTypesPlatform/GetVersion need no fuzzing)
    called = {fn for fn, c in report.calls.items() if c[0] > 0}
    expected = {"fmi2Instantiate", "fmi2FreeInstance", "fmi2SetupExperiment",
                "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
                "fmi2Reset", "fmi2SetDebugLogging", "fmi2GetReal", "fmi2GetInteger",
                "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
                "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
                "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
                "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative",
                "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
                "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates",
                "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
                "fmi2GetNominalsOfContinuousStates", "fmi2SetRealInputDerivatives",
                "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep",
                "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                "fmi2GetBooleanStatus", "fmi2GetStringStatus"}
    assert expected <= called, sorted(expected - called)
    # the run got deep enough: successful steps, Euler steps, round trips of states
    ok = {fn: c[1] for fn, c in report.calls.items()}
    errors = {fn: c[4] for fn, c in report.calls.items()}
    for fn in ("fmi2DoStep", "fmi2GetDerivatives", "fmi2SetContinuousStates",
               "fmi2SetFMUstate", "fmi2GetDirectionalDerivative",
               "fmi2ExitInitializationMode"):
        assert ok.get(fn, 0) > 20, (fn, report.calls.get(fn))
    # deserializations: most calls hand over foreign blobs (refused: another model's
    # size), of the own ones 30% are intact and 25% forged (which the layer's semantic
    # checks may refuse): more than 20 restored states is a deep run
    calls = report.calls.get("fmi2DeSerializeFMUstate", [0, 0])
    assert calls[1] > 20, ("fmi2DeSerializeFMUstate", calls)
    for fn in ("fmi2DoStep", "fmi2DeSerializeFMUstate", "fmi2SetReal", "fmi2SetFMUstate",
               "fmi2GetReal", "fmi2SetContinuousStates"):
        assert errors.get(fn, 0) > 20, (fn, report.calls.get(fn))
    # the messages say what was wrong (a few of the kinds the fuzzer provokes)
    texts = " | ".join(m[3] for m in report.messages)
    for phrase in ("not allowed in state", "is not the value reference of a Real variable",
                   "checksum mismatch", "is invalid: it must be finite and in",
                   "FMU state of this model", "the model has"):
        assert phrase in texts, phrase
