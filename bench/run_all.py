"""Run every benchmark (``bench_*.py`` here) and print, and write, one Markdown table.

    python bench/run_all.py [--quick] [--out bench/results.md] [--only NAME ...]
    spintether bench [--quick] ...

Each module has ``run(quick: bool) -> list[Row]``; every ratio is two times measured side
by side in this run."""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent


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
    failures = []
    for name in names:
        t0 = time.perf_counter()
        try:
            rows += importlib.import_module(name).run(quick=args.quick)
        except Exception as exc:       # report and go on: one broken benchmark is not all
            failures.append(f"{name}: {type(exc).__name__}: {exc}")
            traceback.print_exc()
        print(f"# {name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    text = (f"Machine: {machine()}\n\n" + table(rows) + "\n"
            + "".join(f"\nFAILED {f}" for f in failures) + "\n")
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
