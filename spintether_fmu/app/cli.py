"""The ``spintether`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path


def _cmd_list(args: argparse.Namespace) -> int:
    from ..registry import describe, models

    for name in models():
        decl = describe(name)
        print(f"{name:22s} {decl.description}")
        if args.verbose:
            for var in decl.variables:
                print(f"    {var.value_reference:3d} {var.name:22s} {var.causality:20s} "
                      f"[{var.unit}] {var.description}")
    return 0


def _cmd_build(args: argparse.Namespace) -> int:
    from ..registry import fmu_path, models

    names = args.models or models()
    unknown = sorted(set(names) - set(models()))
    if unknown:
        print(f"spintether build: unknown models {unknown}; the models are {models()}",
              file=sys.stderr)
        return 2
    for name in names:
        print(fmu_path(name, out_dir=args.out, rebuild=args.force,
                       fmi_version=args.fmi_version))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    run_demo(Path(args.out))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from ..cosim.master import SimulationError
    from ..cosim.scenario import ScenarioError, run_scenario

    out = Path(args.out) if args.out else Path("out") / Path(args.scenario).stem
    try:
        result = run_scenario(args.scenario, out_dir=out, plot=args.plot, progress=True)
    except ScenarioError as exc:
        print(f"spintether run: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"spintether run: {exc}\npartial result written to {out}", file=sys.stderr)
        return 1
    meta = result.metadata
    print(f"{args.scenario}: {result.status}, t = {meta['start_time']:g}..{meta['stop_time']:g}"
          f" in {meta['wall_seconds']:.2f} s; results in {out}")
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    bench = Path(__file__).resolve().parent.parent / "bench" / "run_all.py"
    if not bench.is_file():
        print("spintether bench: the benchmarks live in bench/ of a source checkout",
              file=sys.stderr)
        return 2
    import runpy

    sys.argv = [str(bench)] + (["--quick"] if args.quick else []) + \
        (["--out", args.out] if args.out else []) + (["--only", *args.only] if args.only else [])
    try:
        runpy.run_path(str(bench), run_name="__main__")
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="spintether", description="Space-tether FMUs: build, simulate, analyse.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("list", help="list the models")
    p.add_argument("-v", "--verbose", action="store_true", help="also list every variable")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("build", help="build FMUs (all models unless named)")
    p.add_argument("models", nargs="*", help="model identifiers (default: all)")
    p.add_argument("--out", default=None, help="output folder (default: the FMU cache)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="FMI 2.0 or FMI 3.0 FMUs (default: 2; FMI 3.0 FMUs go to fmi3/ of "
                        "the cache)")
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("run", help="run a scenario file (TOML)")
    p.add_argument("scenario", help="scenario file")
    p.add_argument("--out", default=None, help="output folder (default: out/<scenario name>)")
    p.add_argument("--plot", action="store_true", help="also write a PNG plot")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("bench", help="run the benchmarks (source checkout) and print ratios")
    p.add_argument("--quick", action="store_true", help="smaller problems")
    p.add_argument("--out", default=None, help="also write the Markdown table here")
    p.add_argument("--only", nargs="*", default=None, help="only these benchmarks")
    p.set_defaults(func=_cmd_bench)

    from .commands import add_commands   # stability, reproduce

    add_commands(sub)
    from .maneuver import add_command as add_maneuver   # maneuver

    add_maneuver(sub)

    p = sub.add_parser("demo", help="build every FMU and run the flagship demo")
    p.add_argument("--out", default="out/demo", help="folder for plots and results")
    p.set_defaults(func=_cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (KeyError, ValueError, RuntimeError, FileNotFoundError) as exc:
        print(f"spintether {args.command}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
