"""Build and run the FMI API fuzzer (fmi_fuzz.c) on an FMU.

The fuzzer is compiled against the FMU's own ``sources/config.h`` (its variable table) and
loads a shared library of the FMU: either the shipped binary (for valgrind) or one rebuilt
from the FMU's shipped sources with AddressSanitizer and UndefinedBehaviorSanitizer.
Used by tests/test_reliability_fuzz.py, tests/test_reliability_valgrind.py and
scripts/fuzz_long.py.
"""

from __future__ import annotations

import os
import re
import subprocess
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import fmpy

from spintether_fmu.build import compiler, fmi_headers_dir

HERE = Path(__file__).resolve().parent
FUZZER_SOURCE = HERE / "fmi_fuzz.c"

#: Sanitizers: memory errors, leaks (LeakSanitizer is part of ASan) and undefined
#: behaviour, including float-to-integer conversions out of range; every report aborts.
SANITIZE = ["-fsanitize=address,undefined,float-cast-overflow", "-fno-sanitize-recover=all",
            "-fno-omit-frame-pointer"]
#: ThreadSanitizer (data races between instances in parallel threads)
SANITIZE_THREAD = ["-fsanitize=thread", "-fno-omit-frame-pointer"]
SANITIZER_ENV = {
    "ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0:exitcode=86:"
                    "detect_stack_use_after_return=1:strict_string_checks=1",
    "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1:exitcode=87",
    "LSAN_OPTIONS": "exitcode=88",
    "TSAN_OPTIONS": "halt_on_error=1:exitcode=89",
}


@dataclass
class FuzzTarget:
    """An FMU unpacked for fuzzing, with the fuzzer built against its variable table."""

    name: str
    guid: str
    step: float
    folder: Path
    library: Path           # the library the fuzzer loads
    fuzzer: Path


@dataclass
class FuzzReport:
    returncode: int
    stdout: str
    stderr: str
    total_calls: int = 0
    violations: int = 0
    calls: dict[str, list[int]] = field(default_factory=dict)   # fn -> [total, ok, warning,
    #                                                                     discard, error, fatal, misuse]
    messages: list[tuple[str, int, int, str]] = field(default_factory=list)
    seconds: dict[str, tuple[float, float]] = field(default_factory=dict)  # fn -> (sum, max)

    @property
    def sanitizer_reports(self) -> list[str]:
        return [line for line in self.stderr.splitlines()
                if "Sanitizer" in line or "runtime error:" in line]

    @property
    def misuse_calls(self) -> int:
        return sum(c[6] for c in self.calls.values())


def _run(cmd: list[str], **kwargs) -> subprocess.CompletedProcess:
    result = subprocess.run(cmd, capture_output=True, text=True, **kwargs)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{result.stdout}{result.stderr}")
    return result


def typical_step(fmu: Path) -> float:
    """The default experiment's step size (else a 500th of its span, else 0.01)."""
    md = fmpy.read_model_description(str(fmu))
    exp = md.defaultExperiment
    if exp is not None and exp.stepSize:
        return float(exp.stepSize)
    if exp is not None and exp.stopTime:
        return float(exp.stopTime) / 500
    return 0.01


def prepare(fmu: str | Path, work: str | Path, sanitize: bool | str = True) -> FuzzTarget:
    """Unpack ``fmu`` into ``work`` and build the fuzzer (and, with ``sanitize``, the
    FMU's library from its shipped sources with the sanitizers: True for AddressSanitizer
    and UndefinedBehaviorSanitizer, ``"thread"`` for ThreadSanitizer)."""
    flags = SANITIZE_THREAD if sanitize == "thread" else SANITIZE if sanitize else []
    fmu, work = Path(fmu), Path(work)
    work.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(work)
    md = fmpy.read_model_description(str(fmu))
    name = md.coSimulation.modelIdentifier
    sources = work / "sources"
    cc = compiler()
    headers = fmi_headers_dir()
    suffix = ".tsan" if sanitize == "thread" else ".asan" if sanitize else ""
    if sanitize:
        library = work / f"{name}{suffix}.so"
        c_files = sorted(str(p) for p in sources.glob("*.c"))
        _run([cc, "-std=c11", "-O1", "-g", "-fPIC", "-shared", "-fvisibility=hidden",
              *flags, f"-I{sources}", f"-I{headers}", *c_files, "-o", str(library), "-lm"])
    else:
        library = work / "binaries" / "linux64" / f"{name}.so"
    fuzzer = work / f"fmi_fuzz{suffix}"
    _run([cc, "-std=c11", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pthread", *flags,
          f"-I{sources}", f"-I{headers}", str(FUZZER_SOURCE), "-o", str(fuzzer), "-ldl",
          "-lm"])
    return FuzzTarget(name, md.guid, typical_step(fmu), work, library, fuzzer)


def parse(result: subprocess.CompletedProcess) -> FuzzReport:
    report = FuzzReport(result.returncode, result.stdout, result.stderr)
    for line in result.stdout.splitlines():
        if line.startswith("TOTAL "):
            report.total_calls = int(line.split()[1])
        elif line.startswith("VIOLATIONS "):
            report.violations = int(line.split()[1])
        elif line.startswith("CALLS "):
            parts = line.split()
            report.calls[parts[1]] = [int(v) for v in parts[2:9]]
            report.seconds[parts[1]] = (float(parts[9]), float(parts[10]))
        elif line.startswith("MSG\t"):
            _, fn, status, count, text = line.split("\t", 4)
            report.messages.append((fn, int(status), int(count), text))
    return report


def run_fuzz(target: FuzzTarget, seed: int, n_calls: int, other: FuzzTarget | None = None,
             step: float | None = None, timeout: float = 600,
             wrapper: list[str] | None = None) -> FuzzReport:
    """Run ``n_calls`` fuzzed FMI calls with ``seed`` (optionally passing states of the
    ``other`` FMU to this one); ``step`` scales the communication steps (default: the
    FMU's default experiment step)."""
    cmd = [*(wrapper or []), str(target.fuzzer), str(target.library), "fuzz", str(seed),
           str(n_calls), repr(step or target.step)]
    if other is not None:
        cmd += [str(other.library), other.guid]
    env = {**os.environ, **SANITIZER_ENV}
    return parse(subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env))


def run_cycles(target: FuzzTarget, n_cycles: int, n_steps: int, step: float | None = None,
               timeout: float = 600, wrapper: list[str] | None = None
               ) -> subprocess.CompletedProcess:
    """``n_cycles`` of instantiate / ``n_steps`` steps / state round trip / reset / free, for
    ME and CS; ``step`` is the CS communication step (ME: explicit Euler, 1/1000 of it)."""
    cmd = [*(wrapper or []), str(target.fuzzer), str(target.library), "cycles", str(n_cycles),
           str(n_steps), repr(step or target.step)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **SANITIZER_ENV})


def run_threads(target: FuzzTarget, n_threads: int, n_cycles: int, n_steps: int,
                step: float | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """The cycles of :func:`run_cycles` in ``n_threads`` parallel threads, one instance
    each."""
    cmd = [str(target.fuzzer), str(target.library), "threads", str(n_cycles), str(n_steps),
           repr(step or target.step), str(n_threads)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **SANITIZER_ENV})


def message_table(report: FuzzReport) -> str:
    """What the FMU answered to each kind of bad input: function, status, count, message."""
    names = {1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal"}
    rows = sorted(report.messages, key=lambda m: (m[0], m[1], -m[2]))
    return "\n".join("\t".join([fn, str(names.get(st, st)), str(n), re.sub(r"\s+", " ", text)])
                     for fn, st, n, text in rows)
