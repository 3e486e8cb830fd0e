"""The ``spintether stability`` and ``spintether reproduce`` commands.

``spintether_fmu.app.cli`` adds them with ``add_commands(subparsers)``; each parser's default
``func`` takes the parsed arguments and returns the exit status.

Examples::

    spintether stability TwoBarTether --set inclination=45deg --sweep eps1=0:0.8:9
    spintether stability OneBarTether --set inclination=30deg --set eps=0.1
    spintether stability SpinPlaneAveraged --set inclination=50deg --set eccentricity=0.75 \\
        --set spin_rate0=-8
    spintether stability TetheredFormation --set spin_ratio=-3
    spintether reproduce --out out/reproduce [--full] [--sections frequencies one-bar]
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import sys
from pathlib import Path

import numpy as np

from ..checks import count, number
from ..units import UnitError, parse_quantity

__all__ = ["add_commands", "cmd_stability", "cmd_reproduce", "parse_value", "UsageError",
           "PERIODIC_MODELS"]

#: the models whose periodic orbits ``stability`` finds by shooting (and can sweep)
PERIODIC_MODELS = ("TwoBarTether", "OneBarTether")


class UsageError(ValueError):
    """A command-line argument that cannot be used; the message names the option."""


def parse_value(text: str, unit: str | None = None, name: str = "value") -> float:
    """A number, optionally with a unit suffix (``"45deg"``, ``"45 deg"``), in ``unit``
    (default: SI base units, so ``deg`` becomes rad).

    Parameters
    ----------
    text : str
        The number as typed, e.g. ``"45deg"`` or ``"0.5"``.
    unit : str, optional
        The unit to convert to (e.g. ``"deg"``, a variable's declared unit); default the
        SI base unit of the suffix.
    name : str
        How the error message names the value (e.g. the variable).

    Returns
    -------
    float
        The value in ``unit``.

    Raises
    ------
    spintether_fmu.app.commands.UsageError
        Not a finite number, or a unit that does not convert (the accepted ones listed).

    Examples
    --------
    >>> parse_value("45 deg", "deg"), parse_value("2")
    (45.0, 2.0)
    >>> round(parse_value("45deg"), 6)
    0.785398
    """
    try:
        return parse_quantity(text, unit, name)
    except UnitError as exc:
        raise UsageError(str(exc)) from None


def settable(model: str) -> dict:
    """The variables of ``model`` that ``--set``/``--sweep`` may give: parameters and
    inputs (name -> declaration)."""
    from ..registry import describe

    return {v.name: v for v in describe(model).variables
            if v.causality in ("parameter", "input")}


def _variable(option: str, name: str, variables: dict, usage: str = "NAME=VALUE"):
    if not name:
        raise UsageError(f"{option}: the name is empty; use {usage}")
    if name not in variables:
        close = difflib.get_close_matches(name, list(variables), n=3)
        raise UsageError(f"{option}: no parameter or input named {name!r}"
                         + (f" (did you mean {' or '.join(map(repr, close))}?)" if close
                            else f"; the names are {', '.join(variables)}"))
    return variables[name]


def _value(option: str, text: str, var) -> float:
    try:
        x = parse_quantity(text, var.unit, var.name)
    except UnitError as exc:
        raise UsageError(f"{option}: {exc}") from None
    low_bad = var.min is not None and (x < var.min or (var.min_exclusive and x == var.min))
    high_bad = var.max is not None and (x > var.max or (var.max_exclusive and x == var.max))
    if low_bad or high_bad:
        raise UsageError(f"{option}: {var.name} = {x:g} {var.unit} is outside its range "
                         f"{var.range_text()}")
    return x


def _assignments(items, variables: dict) -> dict:
    out = {}
    for item in items or []:
        option = f"--set {item!r}"
        if "=" not in item:
            raise UsageError(f"{option}: use NAME=VALUE")
        name, value = (part.strip() for part in item.split("=", 1))
        var = _variable(option, name, variables)
        if name in out:
            raise UsageError(f"{option}: {name} is set twice")
        out[name] = _value(option, value, var)
    return out


def _sweeps(items, variables: dict) -> dict:
    axes = {}
    for item in items or []:
        option = f"--sweep {item!r}"
        if "=" not in item or item.count(":") != 2:
            raise UsageError(f"{option}: use NAME=START:STOP:COUNT")
        name, spec = (part.strip() for part in item.split("=", 1))
        var = _variable(option, name, variables, "NAME=START:STOP:COUNT")
        if name in axes:
            raise UsageError(f"{option}: {name} is swept twice")
        start, stop, n = spec.split(":")
        try:
            n = count("COUNT", int(n) if n.strip().lstrip("+-").isdigit() else n.strip())
        except ValueError as exc:
            raise UsageError(f"{option}: {exc} (a whole number of points)") from None
        axes[name] = np.linspace(_value(option, start, var), _value(option, stop, var), n)
    return axes


def show(name: str, value: float, variables: dict) -> str:
    """``name = value`` as people read it: angles (declared in rad) in degrees."""
    var = variables.get(name)
    if var is not None and var.unit == "rad":
        return f"{name} = {math.degrees(value):.6g}°"
    return f"{name} = {value:.6g}"


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _check_out_file(out: str | None, option: str = "--out",
                    example: str = "results.json") -> None:
    """Refuse an ``--out`` file that cannot be written, before any work."""
    if out is None:
        return
    path = Path(out)
    if path.is_dir():
        raise UsageError(f"{option} {out}: is a folder; give a file name (e.g. {example})")
    blocking = next((p for p in path.parents if p.exists() and not p.is_dir()), None)
    if blocking is not None:
        raise UsageError(f"{option} {out}: {blocking} is a file, not a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = path.parent / f".{path.name}.write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise UsageError(f"{option} {out}: cannot write there ({exc.strerror or exc})") from None


def _check_out_folder(out: str | Path, option: str = "--out") -> Path:
    """Refuse an output folder that cannot be written, before any work; the folder."""
    from ..cosim.scenario import ScenarioError, prepare_output

    try:
        return prepare_output(out)
    except ScenarioError as exc:
        raise UsageError(f"{option} {out}: {exc}") from None


def _print_json(data, out: str | None) -> None:
    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, complex | np.complexfloating):
            return [o.real, o.imag]
        if isinstance(o, np.generic):
            return o.item()
        return str(o)

    text = json.dumps(data, default=default, indent=1)
    if out:
        from ..cosim.results import atomic_write

        atomic_write(Path(out), lambda handle: handle.write(text.encode()))
        print(f"results written to {out}")


def _periodic(args, model: str, values: dict, axes: dict, variables: dict) -> int:
    from ..cosim.sweep import PeriodicOrbitProblem, sweep
    from ..cosim.tether_stability import (FD_STEP, ONE_BAR_ORDER, ONE_BAR_STEP, ONE_BAR_SYMMETRY,
                                   TWO_BAR_ORDER, TWO_BAR_STEP, TWO_BAR_SYMMETRY, TWO_PI,
                                   one_bar_modes, two_bar_modes)

    two = model == "TwoBarTether"
    inputs = ("eps1", "eps2") if two else ("eps",)
    fixed = {k: v for k, v in values.items() if k not in axes}
    params = {k: v for k, v in fixed.items() if k not in inputs}
    point = {k: v for k, v in fixed.items() if k in inputs}
    modes = two_bar_modes(params) if two else one_bar_modes()
    problem = PeriodicOrbitProblem(model, TWO_PI, params,
                                   symmetry=TWO_BAR_SYMMETRY if two else ONE_BAR_SYMMETRY,
                                   fixed_step=args.step or (TWO_BAR_STEP if two else ONE_BAR_STEP),
                                   order=TWO_BAR_ORDER if two else ONE_BAR_ORDER,
                                   fd_step=FD_STEP, scheme=args.scheme, modes=modes)
    if axes:
        along = args.along or list(axes)[-1]
        from ..cosim.sweep import grid_chains
        chains = [[{**point, **p} for p in chain] for chain in grid_chains(axes, along)]
    else:
        chains = [[point]]
    result = sweep(problem, chains, workers=args.workers, scheduler=args.scheduler,
                   timeout=args.timeout)
    at = ", ".join(show(k, v, variables) for k, v in fixed.items())
    print(f"{model}{' at ' + at if at else ''}: periodic orbit (half-period shooting) and "
          "Floquet multipliers; "
          f"{_count(len(result.points), 'point')} in {result.wall_seconds:.2f} s "
          f"({result.backend}, {_count(result.workers, 'worker')})")
    for p, r in zip(result.points, result.records):
        where = ", ".join(show(k, v, variables) for k, v in p.items() if k in axes)
        where = f"[{where}] " if where else ""
        if r["status"] != "ok":
            print(f"  {where}{r['status']}: {r.get('error', '')}")
            continue
        pairs = []
        for lab in dict.fromkeys(r["labels"]):
            lam = [x for x, l in zip(r["multipliers"], r["labels"]) if l == lab]
            pairs.append(f"{lab} |λ| = {max(abs(x) for x in lam):.8f}")
        print(f"  {where}" + "; ".join(pairs) + f"; det M − 1 = {r['determinant'] - 1:.1e}")
    _print_json([{"point": p, **r} for p, r in zip(result.points, result.records)], args.out)
    return 0 if all(r["status"] == "ok" for r in result.records) else 1


def _spin_plane(args, values: dict) -> int:
    from ..cosim.tether_stability import SpinPlaneMap, euler_of_normal

    i = values.pop("inclination", math.radians(50))
    e = values.pop("eccentricity", 0.75)
    omega = values.pop("spin_rate0", 8.0)
    current = values.pop("current", 0.0)
    pmap = SpinPlaneMap(i, e, omega, parameters=values, current=current,
                        orbits=args.orbits)
    fps = pmap.fixed_points(starts=args.starts)
    print(f"SpinPlaneAveraged: fixed points of the {args.orbits}-orbit map (i = "
          f"{math.degrees(i):g}°, e = {e:g}, Ω = {omega:g}); index sum "
          f"{sum(f.index for f in fps)}")
    rows = []
    for f in fps:
        th, be = euler_of_normal(f.x)
        print(f"  θ = {math.degrees(th):8.3f}°, β = {math.degrees(be):8.3f}°: "
              f"{f.classify():10s} multipliers {f.multipliers[0]:.6f}, "
              f"{f.multipliers[1]:.6f}, index {f.index:+d}")
        rows.append({"theta_deg": math.degrees(th), "beta_deg": math.degrees(be),
                     "type": f.classify(), "multipliers": f.multipliers, "index": f.index})
    _print_json(rows, args.out)
    return 0


def _formation(args, values: dict) -> int:
    from ..cosim.formation_stability import formation_floquet

    fl = formation_floquet(values, steps=args.steps)
    lam = fl.multipliers
    print(f"TetheredFormation: Floquet multipliers over one spin period T = {fl.period:.1f} s "
          f"({fl.steps} exponential steps)")
    for p, d in zip(fl.predicted(), fl.match()):
        print(f"  rigid-body multiplier {p:.6f}: nearest five-body {lam[np.argmin(abs(lam - p))]:.6f}"
              f" (distance {d:.1e})")
    print(f"  largest |λ| away from +1: {np.max(np.abs(lam[np.abs(lam - 1) > 0.05])):.6f}")
    _print_json({"multipliers": lam, "predicted": fl.predicted()}, args.out)
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    """Run ``spintether stability``: periodic orbits and Floquet multipliers
    (``TwoBarTether``, ``OneBarTether``, with ``--sweep``), fixed points of the orbit map
    (``SpinPlaneAveraged``), the spinning formation's multipliers (``TetheredFormation``)
    or the eigenvalues of the linearization (other models), printed or written as JSON.
    Every argument is checked before any work starts.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the ``stability`` parser (:func:`add_commands`).

    Returns
    -------
    int
        Exit status 0 (the analysis errors propagate, for
        :func:`spintether_fmu.app.cli.main` to report).

    Raises
    ------
    spintether_fmu.app.commands.UsageError
        An unknown model or variable, a bad value or sweep, ``--along`` not swept, or an
        ``--out`` file that cannot be written.

    Notes
    -----
    No example here: every path runs an FMU analysis (shooting, linearization); the
    module docstring shows the command lines.
    """
    from ..registry import models

    model = args.model
    known = models()
    if model not in known:
        close = difflib.get_close_matches(model, known, n=1)
        raise UsageError(f"unknown model {model!r}" + (f" (did you mean {close[0]!r}?)" if close
                                                       else f"; the models are {', '.join(known)}"))
    variables = settable(model)
    values = _assignments(args.set, variables)
    axes = _sweeps(args.sweep, variables)
    if axes and model not in PERIODIC_MODELS:
        raise UsageError(f"--sweep: only {' and '.join(PERIODIC_MODELS)} can be swept")
    if args.along is not None and args.along not in axes:
        raise UsageError(f"--along {args.along!r}: not one of the swept names "
                         f"{list(axes) or '(no --sweep given)'}")
    _check_out_file(args.out)
    if model in PERIODIC_MODELS:
        return _periodic(args, model, values, axes, variables)
    if model == "SpinPlaneAveraged":
        return _spin_plane(args, values)
    if model == "TetheredFormation":
        return _formation(args, values)
    from ..cosim.stability import linearize
    lin = linearize(model, parameters=values)
    print(f"{model}: eigenvalues of the linearization at its initial state:")
    for lam in sorted(lin.eigenvalues, key=lambda z: (-z.real, z.imag)):
        print(f"  {lam:.6g}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    """Run ``spintether reproduce``: write the reproduction report
    (:func:`spintether_fmu.app.report.reproduce`) and print where.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of the ``reproduce`` parser: ``out``, ``full``,
        ``sections``, ``no_progress``.

    Returns
    -------
    int
        Exit status: 0 (written), 2 (an unknown section, named on stderr).

    Notes
    -----
    No example here: the report runs the published studies (minutes).
    """
    from .report import check_sections, reproduce

    try:
        check_sections(args.sections)
    except ValueError as exc:
        print(f"spintether reproduce: {exc}", file=sys.stderr)
        return 2
    _check_out_folder(args.out)
    failed = []

    def log(line: str) -> None:
        print(line)
        words = line.split(" ", 3)             # "reproduce: NAME failed: error"
        if len(words) == 4 and words[2] == "failed:":
            failed.append(words[1])

    path = reproduce(args.out, full=args.full, sections=args.sections,
                     progress=not args.no_progress, log=log)
    print(f"report written to {path}")
    if failed:
        print(f"spintether reproduce: {len(failed)} section(s) failed: {', '.join(failed)} "
              f"(the errors are in {path})", file=sys.stderr)
        return 1
    return 0


def _type(check, what: str):
    """An argparse type: ``check(name, value)`` on the number, its error as argparse's."""
    def convert(text: str):
        try:
            value = float(text) if what == "float" else int(text)
            return check(value)
        except (ValueError, OverflowError) as exc:
            msg = str(exc).replace("the value = ", "") if "must" in str(exc) else \
                f"{text!r} is not a valid {what}"
            raise argparse.ArgumentTypeError(msg) from None
    convert.__name__ = what
    return convert


def _counting(minimum: int):
    return _type(lambda n: count("the value", n, minimum=minimum), "int")


_positive_seconds = _type(lambda x: number("the value", x, positive=True), "float")


def add_commands(subparsers: argparse._SubParsersAction,
                 formatter: type[argparse.HelpFormatter] = argparse.ArgumentDefaultsHelpFormatter
                 ) -> None:
    """Add ``stability`` and ``reproduce`` to the ``spintether`` command's subparsers.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.
    formatter : type of argparse.HelpFormatter
        The help formatter of the new parsers.

    Examples
    --------
    >>> import argparse
    >>> parser = argparse.ArgumentParser(prog="spintether")
    >>> add_commands(parser.add_subparsers(dest="command"))
    >>> args = parser.parse_args(["stability", "TwoBarTether", "--set", "eps1=0.5"])
    >>> args.func is cmd_stability, args.set
    (True, ['eps1=0.5'])
    """
    p = subparsers.add_parser(
        "stability", formatter_class=formatter,
        help="periodic orbits, Floquet multipliers, fixed points of a model",
        description="Periodic orbits and Floquet multipliers (TwoBarTether, OneBarTether), "
                    "fixed points of the orbit map (SpinPlaneAveraged), Floquet multipliers "
                    "of the spinning formation (TetheredFormation), eigenvalues of the "
                    "linearization (other models). Every argument is checked before any "
                    "work starts.",
        epilog="examples:\n"
               "  spintether stability TwoBarTether --set inclination=45deg "
               "--sweep eps1=0:0.8:9\n"
               "  spintether stability OneBarTether --set inclination=30deg --set eps=0.1\n"
               "  spintether stability SpinPlaneAveraged --set inclination=50deg "
               "--set eccentricity=0.75 --set spin_rate0=-8\n"
               "  spintether stability TetheredFormation --set spin_ratio=-3\n"
               "values take a unit suffix that converts to the variable's unit "
               "(inclination=45deg); 'spintether list -v' lists the names and units")
    p.add_argument("model", help="model identifier (spintether list)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="parameter or input, optionally with a unit (45deg); repeatable")
    p.add_argument("--sweep", action="append", metavar="NAME=START:STOP:COUNT",
                   help="grid axis of COUNT >= 1 points (TwoBarTether, OneBarTether); "
                        "repeatable")
    p.add_argument("--along", default=None,
                   help="continuation axis, one of the --sweep names (default: the last)")
    p.add_argument("--workers", type=_counting(0), default=None,
                   help="worker processes (0: in this process; default: the CPUs)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address")
    p.add_argument("--timeout", type=_positive_seconds, default=None,
                   help="seconds per point (default: no limit)")
    p.add_argument("--scheme", default="central", choices=["central", "forward"],
                   help="finite differences of the monodromy")
    p.add_argument("--step", type=_positive_seconds, default=None,
                   help="fixed internal step (cs_fixed_step) of the shooting runs "
                        "(default: the model's)")
    p.add_argument("--orbits", type=_counting(1), default=1,
                   help="SpinPlaneAveraged: map over N orbits")
    p.add_argument("--starts", type=_counting(1), default=60,
                   help="SpinPlaneAveraged: Newton starting points on the sphere")
    p.add_argument("--steps", type=_counting(1), default=360,
                   help="TetheredFormation: exponential steps per spin period")
    p.add_argument("--out", default=None, help="also write the results as JSON")
    p.set_defaults(func=cmd_stability)

    from .report import SECTIONS

    listing = "\n".join(f"  {s.name:22s}{s.summary}" for s in SECTIONS)
    p = subparsers.add_parser(
        "reproduce", help="regenerate the reproduction report (Markdown + PNG) against the "
        "papers", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Compute every comparison with the published numbers and write "
        "report.md and its figures.",
        epilog=f"sections:\n{listing}\n\nexample:\n  spintether reproduce --out "
        "out/reproduce --sections frequencies one-bar")
    p.add_argument("--out", default="out/reproduce",
                   help="output folder (default: %(default)s)")
    p.add_argument("--full", action="store_true",
                   help="the papers' full grids (minutes; default: the reduced CI grid, "
                   "under a minute)")
    p.add_argument("--sections", nargs="+", default=None, metavar="NAME",
                   choices=[s.name for s in SECTIONS],
                   help="only these sections (listed below; default: all)")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress bars on stderr")
    p.set_defaults(func=cmd_reproduce)
