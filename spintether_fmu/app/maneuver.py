"""``spintether maneuver``: the optimal spin plane of a spinning electrodynamic tether, the
spec's performance table (hanging vs spin plane = orbit plane vs optimal), and the
closed-loop maneuvers of ``scenarios/maneuver_*.toml`` against their predictions.

    spintether maneuver optimal --inclination 60 --element a --plot map.png
    spintether maneuver table --plot table.png
    spintether maneuver closed-loop --orbits 50
"""

from __future__ import annotations

import argparse

import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..checks import number

__all__ = ["MANEUVER_SCENARIOS", "scenario_path", "closed_loop", "closed_loop_cells",
           "format_closed_loop",
           "add_command"]

#: the closed-loop scenario files (shipped with the package; scenarios/ of a checkout)
MANEUVER_SCENARIOS = ("maneuver_deorbit", "maneuver_deorbit_held", "maneuver_reboost",
                      "maneuver_inclination")


def scenario_path(name: str | Path) -> Path:
    """The file of a maneuver scenario.

    Parameters
    ----------
    name : str or pathlib.Path
        A path ending in ``.toml``, or the name of a scenario shipped with the package
        (``maneuver_deorbit``; ``scenarios/`` of a checkout).

    Returns
    -------
    pathlib.Path
        The path as given, or the shipped file.

    Raises
    ------
    FileNotFoundError
        No shipped scenario has that name (the message lists the shipped ones).
    """
    from ..cosim.scenario import shipped_scenarios

    if str(name).endswith(".toml"):
        return Path(name)
    shipped = shipped_scenarios()
    if str(name) not in shipped:
        raise FileNotFoundError(f"no shipped scenario {str(name)!r}; shipped: "
                                f"{', '.join(shipped) or 'none'}")
    return shipped[str(name)]


def _change_text(element: str, value: float) -> str:
    return f"{value / 1e3:+.3f} km" if element == "a" else f"{math.degrees(value):+.5f}°"


def closed_loop(names: Sequence[str] = MANEUVER_SCENARIOS, orbits: float | None = None,
                log=print) -> list[dict]:
    """Run the maneuver scenarios and compare each controller's result with the predictions.

    Parameters
    ----------
    names : scenario names (files ``scenarios/<name>.toml``) or paths
    orbits : float, optional
        Run this many orbits instead of the file's stop time (50).
    log : callable
        Progress messages.

    Returns
    -------
    list of dict
        Per controlled FMU: the element's change per orbit achieved (FMU), and predicted on
        the actual trajectory by the law with the measured spin plane, by the optimal plane
        ``k*`` held and by the hanging tether at the same peak current; ``R_q(k*)`` of the
        initial orbit; the mean thrust and the largest peak current (fractions of
        ``I_max``), the largest ``current_peak`` the FMU reported, the spin plane's angle
        from ``k*`` at the end, the wall time of the scenario.
    """
    from ..cosim.scenario import load_scenario

    rows = []
    for name in names:
        path = scenario_path(name)
        scenario = load_scenario(path)
        try:
            options = dict(scenario.run_options)
            if orbits is not None:
                options["stop_time"] = 2 * math.pi * float(orbits)
            n_orbits = options["stop_time"] / (2 * math.pi)
            fmus = [s.name for s in scenario.master.slots]
            options["outputs"] = [f"{f}.{v}" for f in fmus
                                  for v in ("semi_major_axis", "inclination", "kB_x", "kB_y",
                                            "kB_z", "raan", "current_peak")]
            log(f"maneuver: {path.stem} ({n_orbits:g} orbits) ...")
            t0 = time.perf_counter()
            result = scenario.master.run(**options)
            wall = time.perf_counter() - t0
            for slot in scenario.master.slots:
                c, f = slot.controller, slot.name
                q = result[f"{f}.semi_major_axis" if c.element == "a" else f"{f}.inclination"]
                pred = c.predicted_changes()
                k = np.array([result[f"{f}.kB_{a}"][-1] for a in "xyz"])
                raan = result[f"{f}.raan"][-1]
                ks = np.array([math.cos(raan) * c.normal[0] - math.sin(raan) * c.normal[1],
                               math.sin(raan) * c.normal[0] + math.cos(raan) * c.normal[1],
                               c.normal[2]])
                use = c.thrust_use()
                rows.append(dict(
                    scenario=path.stem, fmu=f, element=c.element, sign=c.sign,
                    hold=c.hold or "free", inclination_deg=math.degrees(
                        c.orbit_parameters.get("inclination0", math.radians(60.0))),
                    orbits=n_orbits, achieved=(q[-1] - q[0]) / n_orbits,
                    law=pred["law"] / n_orbits, optimal=pred["optimal"] / n_orbits,
                    hanging=pred["hanging"] / n_orbits,
                    initial_prediction=c.sign * c.optimum.per_orbit(c.optimum.rate),
                    mean_thrust=use["mean_thrust"], max_peak=use["max_peak"],
                    fmu_peak=float(np.max(result[f"{f}.current_peak"])) / c.current_limit,
                    plane_error_deg=math.degrees(math.acos(min(1.0, abs(float(k @ ks))))),
                    wall_seconds=wall))
        finally:
            scenario.close()
    return rows


def closed_loop_cells(rows: Sequence[dict]) -> tuple[list[str], list[list[str]]]:
    """The header and cells of the closed-loop table (a row per controlled FMU): changes in
    km (semi-major axis) or degrees (inclination, RAAN) per orbit, thrust and peak current
    as fractions of ``I_max``.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`closed_loop` (changes per orbit in m or rad).

    Returns
    -------
    header : list of str
    cells : list of list of str
        One list per row, formatted.

    Examples
    --------
    >>> row = dict(scenario="maneuver_deorbit", fmu="edt", element="a", hold="free",
    ...            inclination_deg=60.0, achieved=-2000.0, law=-2010.0, optimal=-2100.0,
    ...            hanging=-1500.0, mean_thrust=0.9, max_peak=1.0, fmu_peak=0.9999,
    ...            plane_error_deg=3.2)
    >>> header, cells = closed_loop_cells([row])
    >>> cells[0][:6]
    ['maneuver_deorbit (edt)', '60', 'a', 'free', '-2.000 km', '-2.010 km']
    >>> format_closed_loop([row]).splitlines()[2][:40]
    '| maneuver_deorbit (edt) | 60 | a | free'
    """
    header = ["scenario", "i [deg]", "element", "spin plane", "Δq per orbit (FMU)",
              "law's prediction", "k* held (R_q(k*) on the trajectory)", "achieved / k*",
              "hanging EDT", "mean thrust / I_max", "peak / I_max",
              "plane from its target at end [deg]"]
    cells = []
    for r in rows:
        e = r["element"]
        cells.append([f"{r['scenario']} ({r['fmu']})", f"{r['inclination_deg']:.0f}", e,
                      r["hold"], *(_change_text(e, r[k]) for k in ("achieved", "law",
                                                                  "optimal")),
                      f"{r['achieved'] / r['optimal']:.3f}", _change_text(e, r["hanging"]),
                      f"{r['mean_thrust']:.3f}", f"{max(r['max_peak'], r['fmu_peak']):.4f}",
                      f"{r['plane_error_deg']:.1f}"])
    return header, cells


def format_closed_loop(rows: Sequence[dict]) -> str:
    """The closed-loop table (:func:`closed_loop_cells`) as Markdown.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`closed_loop`.

    Returns
    -------
    str
        A Markdown table, one line per row after the header and its rule.

    Examples
    --------
    See :func:`closed_loop_cells`.
    """
    from ..cosim.maneuvering import markdown_table

    return markdown_table(*closed_loop_cells(rows))


# ---- the command ----------------------------------------------------------------------------

def _cmd_optimal(args) -> int:
    from ..cosim.maneuvering import optimal_spin_plane, plot_rate_map, sample_orbit
    from ..spinning_orbit import spinning_orbit_parameters
    from .commands import _check_out_file

    _check_out_file(args.plot, "--plot", "map.png")
    orbit = sample_orbit(spinning_orbit_parameters(altitude_km=args.altitude,
                                                   inclination_deg=args.inclination,
                                                   length_km=args.length))
    opt = optimal_spin_plane(orbit, args.element, args.current)
    az, el = opt.orbital_angles
    theta, beta = opt.angles
    unit = ("km", 1e-3) if args.element == "a" else ("deg", 180 / math.pi)
    print(f"optimal spin plane of {args.element} at {args.altitude:g} km, i = "
          f"{args.inclination:g} deg, I1 = {args.current:g} A:")
    print(f"  k* = {np.round(opt.normal, 6).tolist()} (theta0 = {math.degrees(theta):.3f} deg, "
          f"beta0 = {math.degrees(beta):.3f} deg; azimuth {math.degrees(az):.1f} deg from the "
          f"node, elevation {math.degrees(el):.1f} deg toward the orbit normal)")
    for label, rate in (("optimal spin plane", opt.rate), ("grid's best", opt.grid_rate),
                        ("spin plane = orbit plane", opt.rate_orbit_plane),
                        ("hanging EDT", opt.rate_hanging)):
        print(f"  {label:26s} {opt.per_orbit(rate) * unit[1]:10.5f} {unit[0]} per orbit")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        ax = plot_rate_map(opt)
        ax.figure.savefig(args.plot, dpi=120, bbox_inches="tight")
        print(f"map: {args.plot}")
    return 0


def _cmd_table(args) -> int:
    from ..cosim.maneuvering import format_performance, performance_table, plot_performance
    from .commands import _check_out_file

    _check_out_file(args.plot, "--plot", "table.png")
    rows = performance_table(args.inclinations, args.elements, args.current,
                             altitude_km=args.altitude, length_km=args.length)
    print(format_performance(rows))
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        plot_performance(rows, args.plot)
        print(f"figure: {args.plot}")
    return 0


def _cmd_closed_loop(args) -> int:
    rows = closed_loop(args.scenarios or MANEUVER_SCENARIOS, args.orbits)
    print(format_closed_loop(rows))
    return 0


def add_command(subparsers: argparse._SubParsersAction,
                formatter: type[argparse.HelpFormatter] = argparse.ArgumentDefaultsHelpFormatter
                ) -> None:
    """Add ``maneuver`` (``optimal``, ``table``, ``closed-loop``) to the ``spintether``
    command's subparsers; every number is checked when the arguments are parsed.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The subcommands of the ``spintether`` parser (from ``add_subparsers``).
    formatter : type of argparse.HelpFormatter
        Formats the help of ``maneuver`` and its three subcommands.

    Examples
    --------
    >>> from spintether_fmu.app.cli import build_parser     # which calls add_command
    >>> build_parser().parse_args(["maneuver", "closed-loop", "--orbits", "5"]).orbits
    5.0
    """
    from .commands import _type

    angle = _type(lambda x: number("the value", x, low=0.0, high=180.0), "float")
    positive = _type(lambda x: number("the value", x, positive=True), "float")
    p = subparsers.add_parser(
        "maneuver", formatter_class=formatter,
        help="orbital maneuvering with a spinning EDT: optimal spin plane, performance "
             "table, closed loop",
        epilog="examples:\n  spintether maneuver optimal --inclination 60 --element a "
               "--plot map.png\n  spintether maneuver table --inclinations 0 30 60 90\n"
               "  spintether maneuver closed-loop --orbits 5")
    sub = p.add_subparsers(dest="maneuver", required=True)
    q = sub.add_parser("optimal", formatter_class=formatter,
                       help="the optimal spin plane of one orbit and element")
    q.add_argument("--inclination", type=angle, default=60.0, help="orbit inclination, deg")
    q.add_argument("--element", default="a", choices=["a", "i", "raan"],
                   help="the element to change")
    q.add_argument("--plot", default=None, help="write the map R_q(k) here (PNG)")
    q.set_defaults(func=_cmd_optimal)
    t = sub.add_parser("table", formatter_class=formatter,
                       help="hanging vs orbit plane vs optimal, over inclinations")
    t.add_argument("--inclinations", type=angle, nargs="+",
                   default=[float(x) for x in range(0, 91, 10)], help="deg")
    t.add_argument("--elements", nargs="+", default=["a", "i"], choices=["a", "i", "raan"],
                   help="the elements to tabulate")
    t.add_argument("--plot", default=None, help="write the figure here (PNG)")
    t.set_defaults(func=_cmd_table)
    for s in (q, t):
        s.add_argument("--altitude", type=positive, default=700.0,
                       help="circular orbit altitude, km")
        s.add_argument("--length", type=positive, default=5.0, help="tether length, km")
        s.add_argument("--current", type=positive, default=1.0, help="peak current I1, A")
    c = sub.add_parser("closed-loop", formatter_class=formatter,
                       help="run the maneuver scenarios, compare with the predictions")
    c.add_argument("--orbits", type=positive, default=None,
                   help="orbits (default: each scenario file's own)")
    c.add_argument("--scenarios", nargs="+", default=None,
                   help=f"scenario names or paths (default: {', '.join(MANEUVER_SCENARIOS)})")
    c.set_defaults(func=_cmd_closed_loop)

