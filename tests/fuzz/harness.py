"""Build and run the FMI API fuzzer (fmi_fuzz.c) on an FMU.

The fuzzer is compiled against ``fuzz_model.h``, which this module writes from the model's
declaration (``variables.toml`` read by :mod:`spintether_fmu.declaration`), not from the
FMU's generated ``config.h``: what the fuzzer expects (which values are accepted, which
variables may be set in which state) is derived here, independently of the FMI layer's
tables and checks that it tests. It loads a shared library of the FMU: either the shipped
binary (for valgrind) or one rebuilt from the FMU's shipped sources with AddressSanitizer
and UndefinedBehaviorSanitizer. Used by tests/test_reliability_fuzz.py,
tests/test_reliability_valgrind.py and scripts/fuzz_long.py.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import fmpy

import spintether_fmu
from spintether_fmu.build import compiler, fmi_headers_dir, fmu_guid, source_digest
from spintether_fmu.codegen import LOG_CATEGORIES
from spintether_fmu.declaration import (CS_INTEGRATORS, ModelDeclaration, Variable,
                                        read_declaration)

HERE = Path(__file__).resolve().parent
FUZZER_SOURCE = HERE / "fmi_fuzz.c"
#: the fuzzer of each FMI version, and where its FMUs keep the binary
FUZZER_SOURCES = {2: FUZZER_SOURCE, 3: HERE / "fmi3_fuzz.c"}
PLATFORM_DIRS = {2: "linux64", 3: "x86_64-linux"}
TEST_MODELS = HERE.parent / "models"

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


def fmi_version_of(md) -> int:
    """2 or 3, from a model description."""
    return 3 if md.fmiVersion.startswith("3") else 2


def declaration_of(fmu: str | Path) -> ModelDeclaration:
    """The declaration an FMU (FMI 2.0 or 3.0) was built from (a registered model or one of
    tests/models), checked against the FMU's GUID or instantiationToken (the digest of the
    sources it was built from)."""
    md = fmpy.read_model_description(str(fmu))
    if md.modelName in spintether_fmu.models():
        decl = spintether_fmu.describe(md.modelName)
    else:
        found = [read_declaration(p.parent) for p in sorted(TEST_MODELS.glob("*/variables.toml"))]
        found = [d for d in found if d.name == md.modelName]
        if not found:
            raise LookupError(f"{fmu}: no declaration of {md.modelName} in fmu_src/ or "
                              f"{TEST_MODELS}")
        decl = found[0]
    if fmu_guid(source_digest(decl, decl.src_root, fmi_version_of(md))) != md.guid:
        raise LookupError(f"{fmu} was not built from the declaration in {decl.folder} (GUID "
                          f"{md.guid}): rebuild it")
    return decl


_KIND = {"parameter": "KIND_PARAMETER", "calculated_parameter": "KIND_CALCULATED",
         "input": "KIND_INPUT", "state": "KIND_STATE", "derivative": "KIND_DERIVATIVE",
         "output": "KIND_OUTPUT", "local": "KIND_LOCAL"}


def _c(x: float) -> str:
    return "HUGE_VAL" if x == math.inf else "-HUGE_VAL" if x == -math.inf else repr(float(x))


def _accepted_interval(var: Variable) -> tuple[float, float]:
    """The closed interval of finite values the declaration accepts: an open end moved to
    the next representable double, an unbounded end at the largest finite double."""
    biggest = sys.float_info.max
    lo = -biggest if var.min is None else \
        math.nextafter(var.min, math.inf) if var.min_exclusive else var.min
    hi = biggest if var.max is None else \
        math.nextafter(var.max, -math.inf) if var.max_exclusive else var.max
    return max(lo, -biggest), min(hi, biggest)


def _settable(var: Variable) -> tuple[bool, bool]:
    """May fmi2SetReal change the variable (FMI 2.0, section 2.2.7): before the end of
    initialization (Instantiated, InitializationMode), and while running."""
    if var.type != "Real":
        return False, False
    before = var.causality in ("parameter", "input") or (
        var.variability != "constant" and var.initial in ("exact", "approx"))
    running = var.causality == "input" or (var.causality == "parameter"
                                           and var.variability == "tunable")
    return before, running


def oracle_header(decl: ModelDeclaration, guid: str) -> str:
    """``fuzz_model.h``: what the fuzzer knows of the model, from its declaration."""
    lines = [f"/* Generated by tests/fuzz/harness.py from the declaration of {decl.name}: the "
             "fuzzer's own model table (not the FMU's config.h). */",
             "#ifndef FUZZ_MODEL_H", "#define FUZZ_MODEL_H", "", "#include <math.h>", "",
             f'#define MODEL_GUID "{guid}"', f"#define N_VARS {len(decl.variables)}",
             f"#define N_STATES {len(decl.states)}",
             f"#define N_EVENT_INDICATORS {decl.n_event_indicators}", "",
             "enum { " + ", ".join(_KIND.values()) + " };",
             "enum { TYPE_REAL, TYPE_INTEGER };", "",
             "typedef struct FuzzVar {",
             "    const char *name;",
             "    int kind, type;",
             "    double start, min, max;         /* declared (for plausible values) */",
             "    double accept_lo, accept_hi;    /* the finite values fmi2SetReal accepts */",
             "    double multiple;                /* > 0: ... if an integer multiple of it */",
             "    int set_before_init, set_running;   /* fmi2SetReal may change it */",
             "} FuzzVar;", "", "static const FuzzVar VARS[N_VARS] = {"]
    for var in decl.variables:
        lo, hi = _accepted_interval(var)
        before, running = _settable(var)
        lines.append(
            f'    {{"{var.name}", {_KIND[var.kind]}, '
            f'{"TYPE_INTEGER" if var.type == "Integer" else "TYPE_REAL"}, '
            f"{_c(var.start or 0.0)}, {_c(-math.inf if var.min is None else var.min)}, "
            f"{_c(math.inf if var.max is None else var.max)}, {_c(lo)}, {_c(hi)}, "
            f"{_c(var.multiple_of or 0.0)}, {int(before)}, {int(running)}}},")
    lines.append("};")
    states = decl.states
    lines.append("static const unsigned STATE_VR[N_STATES > 0 ? N_STATES : 1] = {"
                 + (", ".join(str(s.value_reference) for s in states) or "0") + "};")
    lines.append("static const double NOMINAL[N_STATES > 0 ? N_STATES : 1] = {"
                 + (", ".join(_c(s.nominal) for s in states) or "0") + "};")
    cs = [v for v in decl.variables if v.name in ("cs_tolerance", "cs_max_step",
                                                   "cs_fixed_step", "cs_integrator")]
    lines.append("enum { " + ", ".join(f"VR_{v.name} = {v.value_reference}" for v in cs)
                 + " };")
    # the integrator codes the declaration names (the FMU must accept these and no other)
    mask = sum(1 << CS_INTEGRATORS[name][0] for name in decl.cs_integrators)
    lines.append(f"#define CS_INTEGRATOR_MASK {mask}u")
    lines.append(f"#define N_LOG_CATEGORIES {len(LOG_CATEGORIES)}")
    lines.append("static const char *const LOG_CATEGORY[N_LOG_CATEGORIES] = {"
                 + ", ".join(f'"{c.name}"' for c in LOG_CATEGORIES) + "};")
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def typical_step(fmu: Path) -> float:
    """The default experiment's step size (else a 500th of its span, else 0.01)."""
    md = fmpy.read_model_description(str(fmu))
    exp = md.defaultExperiment
    if exp is not None and exp.stepSize:
        return float(exp.stepSize)
    if exp is not None and exp.stopTime:
        return float(exp.stopTime) / 500
    return 0.01


def prepare(fmu: str | Path, work: str | Path, sanitize: bool | str = True,
            declaration: ModelDeclaration | None = None) -> FuzzTarget:
    """Unpack ``fmu`` into ``work`` and build the fuzzer against ``fuzz_model.h`` written
    from the FMU's ``declaration`` (default: :func:`declaration_of`), and, with
    ``sanitize``, the FMU's library from its shipped sources with the sanitizers: True
    for AddressSanitizer and UndefinedBehaviorSanitizer, ``"thread"`` for
    ThreadSanitizer."""
    flags = SANITIZE_THREAD if sanitize == "thread" else SANITIZE if sanitize else []
    fmu, work = Path(fmu), Path(work)
    work.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(work)
    md = fmpy.read_model_description(str(fmu))
    name = md.coSimulation.modelIdentifier
    version = fmi_version_of(md)
    decl = declaration or declaration_of(fmu)
    oracle = work / "oracle"
    oracle.mkdir(exist_ok=True)
    (oracle / "fuzz_model.h").write_text(oracle_header(decl, md.guid))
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
        library = work / "binaries" / PLATFORM_DIRS[version] / f"{name}.so"
    fuzzer = work / f"{FUZZER_SOURCES[version].stem}{suffix}"
    _run([cc, "-std=c11", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pthread", *flags,
          f"-I{oracle}", f"-I{headers}", str(FUZZER_SOURCES[version]), "-o", str(fuzzer),
          "-ldl", "-lm"])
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
