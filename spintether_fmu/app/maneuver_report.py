"""The reproduction report's section on orbital maneuvering with spinning electrodynamic
tethers (spec: ``orbital_maneuvering.md``): the performance table and figures (hanging vs
spin plane = orbit plane vs optimal spin plane), the map of ``R_a(k)`` at 60°, and the
closed-loop table of the maneuver scenarios."""

from __future__ import annotations

__all__ = ["maneuver_section"]

#: orbits of the closed-loop runs in the reduced report (the full one runs the files' 50)
REDUCED_ORBITS = 5


def maneuver_section(rep) -> None:
    """Append the section to the report ``rep`` (``add``, ``figure``, ``full``)."""
    from ..cosim.maneuvering import (format_performance, optimal_spin_plane, performance_table,
                                     plot_performance, plot_rate_map)
    from ..spinning_orbit import spinning_orbit_parameters
    from .maneuver import closed_loop, format_closed_loop

    rep.add("## Orbital maneuvering with spinning EDTs (spec: orbital_maneuvering.md)\n")
    rep.add("The spec's example tether (100/20/10 kg, L = 5 km), peak current I1 = 1 A, "
            "circular orbits at 700 km. Best change per orbit of each strategy "
            "(`spintether maneuver table`): the hanging EDT along the local vertical, the "
            "spin plane in the orbit plane, the optimal spin plane k* (L-BFGS-B from the "
            "best point of a 2° grid of the hemisphere, confirmed by it). k* is given in the "
            "orbital frame (azimuth from the node in the orbit plane, elevation toward the "
            "orbit normal; elevation 90° = the orbit plane).\n")
    rows = performance_table()
    rep.add(format_performance(rows) + "\n")
    rep.figure(plot_performance(rows), "maneuver_performance",
               "best |Δa| and |Δi| per orbit: hanging EDT, spin plane = orbit plane, optimal "
               "spin plane, against the inclination (700 km, 1 A)")
    opt = optimal_spin_plane(spinning_orbit_parameters(inclination_deg=60.0), "a")
    rep.figure(plot_rate_map(opt).figure, "maneuver_rate_map_a_60",
               "R_a(k): best |Δa| per orbit over the spin-plane normals at i = 60°, 700 km")
    orbits = None if rep.full else REDUCED_ORBITS
    rows = closed_loop(orbits=orbits, log=rep.log)
    rep.add(f"Closed loop (`spintether maneuver closed-loop`, "
            f"{'50' if rep.full else REDUCED_ORBITS} orbits{'' if rep.full else '; the full report runs 50'}): "
            "the FMU's change per orbit against the predictions on the same trajectory "
            "(the law with the measured spin plane; the optimal plane k* held, i.e. "
            "R_q(k*) along the actual orbit; the hanging EDT at the same peak current, "
            "analytical rate), the thrust's share of the peak bound and the largest peak "
            "current.\n")
    rep.add(format_closed_loop(rows) + "\n")
