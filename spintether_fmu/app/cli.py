"""The ``spintether`` command line."""

from __future__ import annotations

import argparse
import os
import difflib
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from .commands import UsageError


def _cmd_list(args: argparse.Namespace) -> int:
    from ..registry import describe, models

    for name in models():
        decl = describe(name)
        print(f"{name:22s} {decl.description}")
        if args.verbose:
            for var in decl.variables:
                unit = f"{var.unit}, shown in deg" if var.unit == "rad" else var.unit
                print(f"    {var.value_reference:3d} {var.name:22s} {var.causality:20s} "
                      f"[{unit}] {var.description}")
    return 0


def _cmd_build(args: argparse.Namespace) -> int:
    from ..registry import fmu_path, models

    names = args.models or models()
    for name in names:
        if name not in models():
            close = difflib.get_close_matches(name, models(), n=1)
            raise UsageError(f"unknown model {name!r}" + (f" (did you mean {close[0]!r}?)"
                             if close else f"; the models are {', '.join(models())}"))
    for name in names:
        print(fmu_path(name, out_dir=args.out, rebuild=args.force,
                       fmi_version=args.fmi_version))
    return 0


def _cmd_demo(args: argparse.Namespace) -> int:
    from .commands import _check_out_folder
    from .demo import run_demo

    run_demo(_check_out_folder(args.out))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from ..cosim.master import SimulationError
    from ..cosim.scenario import ScenarioError, prepare_output, run_scenario

    out = Path(args.out) if args.out else Path("out") / Path(args.scenario).stem
    try:
        prepare_output(out)           # before the run: a finished run is never lost
        result = run_scenario(args.scenario, out_dir=out, plot=args.plot, progress=True,
                              controller_timeout=args.controller_timeout or None)
    except ScenarioError as exc:
        print(f"spintether run: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"spintether run: {exc}\npartial result written to {out}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:
        partial = getattr(exc, "result", None)
        where = f"; partial result (t <= {partial.failure['time']:.6g}) written to {out}" \
            if partial is not None and partial.failure else ""
        print(f"spintether run: interrupted{where}", file=sys.stderr)
        return 130
    meta = result.metadata
    print(f"{args.scenario}: {result.status}, t = {meta['start_time']:g}..{meta['stop_time']:g}"
          f" in {meta['wall_seconds']:.2f} s; results in {out}")
    return 0


def find_benchmarks(checkout: str | None = None) -> Path | None:
    """The benchmark runner ``bench/run_all.py`` of a source checkout: ``checkout`` if
    given, else the current folder or one of its parents, else the checkout this package
    runs from (editable install). A checkout is a folder with ``pyproject.toml`` and
    ``bench/run_all.py``.

    Parameters
    ----------
    checkout : str, optional
        The checkout's folder (``spintether bench --checkout``); only it is tried.

    Returns
    -------
    pathlib.Path or None
        The script, or None when no checkout is found (the benchmarks are not installed
        with the package).

    Examples
    --------
    >>> find_benchmarks("no/such/folder") is None
    True
    """
    if checkout is not None:
        candidates = [Path(checkout)]
    else:
        here = Path.cwd().resolve()
        candidates = [here, *here.parents, Path(__file__).resolve().parents[2]]
    for folder in candidates:
        script = folder / "bench" / "run_all.py"
        if script.is_file() and (folder / "pyproject.toml").is_file():
            return script
    return None


def _cmd_bench(args: argparse.Namespace) -> int:
    bench = find_benchmarks(args.checkout)
    if bench is None:
        where = (f"--checkout {args.checkout!r} is not" if args.checkout else
                 "neither the current folder nor its parents are")
        print(f"spintether bench: {where} a source checkout with bench/run_all.py; run it "
              "inside a clone or pass --checkout DIR", file=sys.stderr)
        return 2
    argv = (["--quick"] if args.quick else []) + (["--out", args.out] if args.out else []) \
        + (["--only", *args.only] if args.only else [])
    return run_benchmarks(bench, argv)


def run_benchmarks(script: Path, argv: list[str]) -> int:
    """Run the benchmark runner in a Python process of its own (it pins the BLAS threads
    before numpy loads), its output going to this process's.

    Parameters
    ----------
    script : pathlib.Path
        ``bench/run_all.py`` (:func:`find_benchmarks`).
    argv : list of str
        Its arguments (e.g. ``["--quick"]``).

    Returns
    -------
    int
        Its exit code.
    """
    import subprocess

    return subprocess.run([sys.executable, str(script), *argv]).returncode


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown after each option's help (unless the help says it or there is none);
    examples (epilogs) kept as written."""

    def _get_help_string(self, action):
        text = action.help or ""
        if action.default in (None, False) or "default" in text:
            return text
        return super()._get_help_string(action)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``spintether`` command, with every subcommand
    (``list``, ``build``, ``run``, ``bench``, ``demo`` and those of
    :func:`spintether_fmu.app.commands.add_commands` and
    :func:`spintether_fmu.app.maneuver.add_command`); each sets ``func``, the function
    that runs it.

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> args = build_parser().parse_args(["bench", "--quick"])
    >>> args.command, args.quick
    ('bench', True)
    """
    from .. import __version__

    parser = argparse.ArgumentParser(
        prog="spintether", formatter_class=_Formatter,
        description="Space-tether FMUs: build, simulate, analyse.",
        epilog="examples:\n"
               "  spintether list -v\n"
               "  spintether build TwoBarTether\n"
               "  spintether run spin_hold --plot\n"
               "  spintether stability TwoBarTether --set inclination=45deg "
               "--sweep eps1=0:0.8:9\n"
               "  spintether demo\n"
               "'spintether COMMAND --help' describes each command")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("list", help="list the models", formatter_class=_Formatter,
                       epilog="example:\n  spintether list -v")
    p.add_argument("-v", "--verbose", action="store_true", help="also list every variable")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("build", help="build FMUs (all models unless named)",
                       formatter_class=_Formatter,
                       epilog="examples:\n  spintether build\n"
                              "  spintether build TwoBarTether --out dist/fmus --force")
    p.add_argument("models", nargs="*", help="model identifiers (default: all)")
    p.add_argument("--out", default=None, help="output folder (default: the FMU cache)")
    p.add_argument("--force", action="store_true", help="rebuild even if up to date")
    p.add_argument("--fmi-version", type=int, choices=(2, 3), default=2,
                   help="FMI 2.0 or FMI 3.0 FMUs (default: 2; FMI 3.0 FMUs go to fmi3/ of "
                        "the cache)")
    p.set_defaults(func=_cmd_build)

    p = sub.add_parser("run", help="run a scenario file (TOML)", formatter_class=_Formatter,
                       epilog="examples:\n  spintether run spin_hold --plot\n"
                              "  spintether run my.toml --out results/my "
                              "--controller-timeout 0\n"
                              "A failed or interrupted (Ctrl-C) run writes its partial "
                              "result.")
    from ..cosim.scenario import shipped_scenarios

    p.add_argument("scenario", help="scenario file (TOML), or the name of one shipped with "
                   f"the package: {', '.join(shipped_scenarios())}")
    p.add_argument("--out", default=None, help="output folder (default: out/<scenario name>)")
    p.add_argument("--plot", action="store_true", help="also write a PNG plot")
    p.add_argument("--controller-timeout", type=_seconds_or_off, default=60.0,
                   metavar="SECONDS",
                   help="end the run if a controller call takes longer (0: no limit)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("bench", help="run the benchmarks (source checkout) and print ratios",
                       formatter_class=_Formatter)
    p.add_argument("--quick", action="store_true", help="smaller problems")
    p.add_argument("--out", default=None, help="also write the Markdown table here")
    p.add_argument("--only", nargs="*", default=None, help="only these benchmarks")
    p.add_argument("--checkout", default=None,
                   help="the source checkout (default: the current folder or a parent)")
    p.set_defaults(func=_cmd_bench)

    from .commands import add_commands   # stability, reproduce

    add_commands(sub, formatter=_Formatter)
    from .maneuver import add_command as add_maneuver   # maneuver

    add_maneuver(sub, formatter=_Formatter)
    from .docs import add_docs_command   # docs

    add_docs_command(sub, formatter=_Formatter)

    p = sub.add_parser("demo", help="build every FMU and run the flagship demo",
                       formatter_class=_Formatter, epilog="example:\n  spintether demo")
    p.add_argument("--out", default="out/demo", help="folder for plots and results")
    p.set_defaults(func=_cmd_demo)
    return parser


def _seconds_or_off(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number >= 0")
    return value


def main(argv: Sequence[str] | None = None) -> int:
    """The ``spintether`` command: parse the arguments and run the subcommand, reporting
    a failure as one line on stderr.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 (done; also when the reader of the output went away), 1 (a run or
        analysis failed: a ``KeyError``, ``ValueError``, ``RuntimeError`` or ``OSError``),
        2 (a usage error, :class:`~spintether_fmu.app.commands.UsageError`), 130
        (interrupted).

    Raises
    ------
    SystemExit
        From argparse: status 2 for arguments it refuses, 0 after ``--help``.

    Examples
    --------
    >>> main(["list"])                                  # doctest: +ELLIPSIS
    OneBarTether ...
    0
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except UsageError as exc:
        print(f"spintether {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"spintether {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:          # the reader went away (e.g. `| head`): nothing to say
        sys.stderr.close()
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (KeyError, ValueError, RuntimeError, OSError) as exc:
        text = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"spintether {args.command}: {text}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
