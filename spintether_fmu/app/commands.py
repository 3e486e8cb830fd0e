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
import json
import math
from pathlib import Path

import numpy as np

__all__ = ["add_commands", "cmd_stability", "cmd_reproduce", "parse_value"]


def parse_value(text: str) -> float:
    """A number, optionally with the suffix ``deg`` (converted to rad)."""
    text = text.strip()
    if text.endswith("deg"):
        return math.radians(float(text[:-3]))
    return float(text)


def _assignments(items) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--set {item!r}: use NAME=VALUE")
        name, value = item.split("=", 1)
        out[name.strip()] = parse_value(value)
    return out


def _sweeps(items) -> dict:
    axes = {}
    for item in items or []:
        try:
            name, spec = item.split("=", 1)
            start, stop, count = spec.split(":")
            axes[name.strip()] = np.linspace(parse_value(start), parse_value(stop), int(count))
        except ValueError:
            raise ValueError(f"--sweep {item!r}: use NAME=START:STOP:COUNT") from None
    return axes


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
        Path(out).write_text(text)
        print(f"results written to {out}")


def _periodic(args, model: str, values: dict) -> int:
    from ..cosim.sweep import PeriodicOrbitProblem, sweep
    from ..cosim.tether_stability import (FD_STEP, ONE_BAR_ORDER, ONE_BAR_STEP, ONE_BAR_SYMMETRY,
                                   TWO_BAR_ORDER, TWO_BAR_STEP, TWO_BAR_SYMMETRY, TWO_PI,
                                   one_bar_modes, two_bar_modes)

    two = model == "TwoBarTether"
    inputs = ("eps1", "eps2") if two else ("eps",)
    axes = _sweeps(args.sweep)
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
    print(f"{model}: periodic orbit (half-period shooting) and Floquet multipliers; "
          f"{len(result.points)} points in {result.wall_seconds:.2f} s ({result.backend}, "
          f"{result.workers} workers)")
    for p, r in zip(result.points, result.records):
        where = ", ".join(f"{k} = {v:.6g}" for k, v in p.items())
        if r["status"] != "ok":
            print(f"  [{where}] {r['status']}: {r.get('error', '')}")
            continue
        pairs = []
        for lab in dict.fromkeys(r["labels"]):
            lam = [x for x, l in zip(r["multipliers"], r["labels"]) if l == lab]
            pairs.append(f"{lab} |λ| = {max(abs(x) for x in lam):.8f}")
        print(f"  [{where}] " + "; ".join(pairs) + f"; det M − 1 = {r['determinant'] - 1:.1e}")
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
    values = _assignments(args.set)
    model = args.model
    if model in ("TwoBarTether", "OneBarTether"):
        return _periodic(args, model, values)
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
    """``spintether reproduce``: write the reproduction report; 2 for unknown sections."""
    from .report import check_sections, reproduce

    try:
        check_sections(args.sections)
    except ValueError as exc:
        print(f"spintether reproduce: {exc}", file=sys.stderr)
        return 2
    path = reproduce(args.out, full=args.full, sections=args.sections,
                     progress=not args.no_progress)
    print(f"report written to {path}")
    return 0



def add_commands(subparsers) -> None:
    """Add ``stability`` and ``reproduce`` to the ``spintether`` command's subparsers."""
    p = subparsers.add_parser("stability", help="periodic orbits, Floquet multipliers, "
                              "fixed points of a model")
    p.add_argument("model", help="model identifier")
    p.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="parameter or input (suffix 'deg' for degrees); repeatable")
    p.add_argument("--sweep", action="append", metavar="NAME=START:STOP:COUNT",
                   help="grid axis (two-bar/one-bar); repeatable")
    p.add_argument("--along", default=None, help="continuation axis (default: the last)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (0: none)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address")
    p.add_argument("--timeout", type=float, default=None, help="seconds per point")
    p.add_argument("--scheme", default="central", choices=["central", "forward"],
                   help="finite differences of the monodromy")
    p.add_argument("--step", type=float, default=None,
                   help="fixed internal step (cs_fixed_step) of the shooting runs")
    p.add_argument("--orbits", type=int, default=1, help="SpinPlaneAveraged: map over N orbits")
    p.add_argument("--starts", type=int, default=60,
                   help="SpinPlaneAveraged: Newton starting points on the sphere")
    p.add_argument("--steps", type=int, default=360,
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

