"""Run every benchmark (``bench_*.py`` here) and print, and write, one Markdown table.

    python bench/run_all.py [--quick] [--out bench/results.md] [--only NAME ...]
    spintether bench [--quick] ...

Each module has ``run(quick: bool) -> list[Row]``; every ratio is two times measured side
by side in this run. What a benchmark (or a library under it: FMPy's warnings, CVode's
messages printed from C) writes to stdout/stderr while it runs is captured at the file
descriptors and summarized as notes under the table, each distinct line once with its
count."""

from __future__ import annotations

import os

# the benchmarks' matrices are small: BLAS threads would only add wake-up latency (and on a
# loaded machine milliseconds per call); set before numpy loads
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import collections
import contextlib
import importlib
import re
import sys
import tempfile
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent


@contextlib.contextmanager
def captured_output(lines: list[str]):
    """Redirect the process's stdout and stderr (file descriptors 1 and 2, so that C
    libraries are caught too) to a file for the duration; its lines go to ``lines``."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            sink.seek(0)
            lines += sink.read().decode("utf-8", "replace").splitlines()


def notes(name: str, lines: list[str]) -> list[str]:
    """Distinct output lines of one benchmark, with counts (numbers in a line do not make
    it distinct: 'At t = 1.07 ...' and 'At t = 0.79 ...' are one note)."""
    counts = collections.Counter()
    first = {}
    for line in (ln.strip() for ln in lines):
        if not line:
            continue
        key = re.sub(r"[-+]?\d[\d.e+-]*", "#", re.sub(r"^\[ERROR\]\[[^]]*\]", "", line))
        counts[key] += 1
        first.setdefault(key, line)
    return [f"{name}: {first[k]}" + (f" ({n}x)" if n > 1 else "") for k, n in counts.items()]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="run the benchmarks")
    parser.add_argument("--quick", action="store_true", help="smaller problems (seconds)")
    parser.add_argument("--out", default=None, help="Markdown file to write")
    parser.add_argument("--only", nargs="*", default=None, help="benchmark module names")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from common import Row, machine, table

    names = sorted(p.stem for p in HERE.glob("bench_*.py"))
    if args.only:
        names = [n for n in names if any(o in n for o in args.only)]
    rows: list[Row] = []
    failures, remarks = [], []
    for name in names:
        t0 = time.perf_counter()
        output: list[str] = []
        try:
            with captured_output(output):
                rows += importlib.import_module(name).run(quick=args.quick)
        except Exception as exc:       # report and go on: one broken benchmark is not all
            failures.append(f"{name}: {type(exc).__name__}: {exc}")
            traceback.print_exc()
        remarks += notes(name, output)
        print(f"# {name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    text = (f"Machine: {machine()}\n\n" + table(rows) + "\n"
            + ("\nNotes (output of the benchmarks and the libraries they run):\n"
               + "".join(f"- {r}\n" for r in remarks) if remarks else "")
            + "".join(f"\nFAILED {f}" for f in failures) + "\n")
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
