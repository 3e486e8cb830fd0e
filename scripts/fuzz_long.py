#!/usr/bin/env python3
"""A long run of the FMI API fuzzer (tests/fuzz/fmi_fuzz.c) under AddressSanitizer and
UndefinedBehaviorSanitizer, on every registered model and the test models.

    .venv/bin/python scripts/fuzz_long.py                    # 10^6 calls per FMU, 3 seeds
    .venv/bin/python scripts/fuzz_long.py --calls 200000 --seeds 10 --models TwoBarTether
    .venv/bin/python scripts/fuzz_long.py --out out/fuzz     # + what the FMUs answered
    .venv/bin/python scripts/fuzz_long.py --api 2000         # the public Python and CLI
                                                             # entries, 2000 examples each

Prints one line per FMU and seed (calls, definite misuse, statuses, violations, sanitizer
reports, seconds) and exits non-zero on any report. With --out, writes <model>.tsv: every
kind of bad input the fuzzer provoked with the FMU's message (numbers shown as #).
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

from fmu_cases import ALL_FMUS, fmu_file  # noqa: E402
from fuzz.harness import message_table, prepare, run_fuzz  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=1_000_000, help="calls per FMU and seed")
    parser.add_argument("--seeds", type=int, default=3, help="random seeds per FMU")
    parser.add_argument("--seed", type=int, default=None, help="first seed (default: random)")
    parser.add_argument("--models", nargs="*", default=None, help="default: every FMU")
    parser.add_argument("--out", type=Path, default=None, help="folder for message tables")
    parser.add_argument("--api", type=int, default=None, metavar="EXAMPLES",
                        help="instead: fuzz every public Python and command-line entry "
                             "(tests/test_fuzz_public_api.py) with EXAMPLES examples each")
    args = parser.parse_args(argv)
    if args.api is not None:
        return _fuzz_api(args.api)
    cases = args.models or ALL_FMUS
    first = args.seed if args.seed is not None else random.randrange(1, 2**31)
    foreign = "test:harmonic"
    failures = 0
    with tempfile.TemporaryDirectory(prefix="fuzz-long-") as tmp:
        targets = {c: prepare(fmu_file(c), Path(tmp) / c.replace(":", "_"))
                   for c in dict.fromkeys([*cases, foreign])}
        print(f"{'FMU':20s} {'seed':>11s} {'calls':>9s} {'misuse':>8s} {'OK':>8s} "
              f"{'Discard':>8s} {'Error':>8s} viol  san  seconds")
        for case in cases:
            other = targets[foreign] if case != foreign else targets[next(
                c for c in ALL_FMUS if c != foreign)]
            for k in range(args.seeds):
                seed = first + k
                t0 = time.perf_counter()
                report = run_fuzz(targets[case], seed, args.calls, other=other,
                                  timeout=24 * 3600)
                seconds = time.perf_counter() - t0
                status = [sum(c[i] for c in report.calls.values()) for i in (1, 3, 4)]
                bad = report.returncode != 0 or report.violations or report.sanitizer_reports
                failures += bool(bad)
                print(f"{case:20s} {seed:11d} {report.total_calls:9d} {report.misuse_calls:8d} "
                      f"{status[0]:8d} {status[1]:8d} {status[2]:8d} {report.violations:4d} "
                      f"{len(report.sanitizer_reports):4d} {seconds:8.1f}", flush=True)
                if bad:
                    print(report.stderr[-6000:], file=sys.stderr)
                if args.out is not None and k == 0:
                    args.out.mkdir(parents=True, exist_ok=True)
                    (args.out / f"{case.replace(':', '_')}.tsv").write_text(
                        "function\tstatus\tcount\tmessage\n" + message_table(report) + "\n")
    print("no sanitizer report, no crash, no violation" if not failures
          else f"{failures} run(s) failed", flush=True)
    return 1 if failures else 0


def _fuzz_api(examples: int) -> int:
    """The hypothesis fuzz of the public entries with ``examples`` examples per test."""
    import os
    import subprocess

    env = {**os.environ, "SPINTETHER_FUZZ_EXAMPLES": str(examples)}
    t0 = time.perf_counter()
    rc = subprocess.call([sys.executable, "-m", "pytest", "-q", "-p", "no:randomly", "-m", "",
                          str(ROOT / "tests" / "test_fuzz_public_api.py")], env=env, cwd=ROOT)
    print(f"public-entry fuzz: {examples} examples per test, {time.perf_counter() - t0:.0f} s, "
          f"exit {rc}", flush=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
