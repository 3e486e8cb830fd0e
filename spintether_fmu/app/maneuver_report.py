"""The reproduction report's section on orbital maneuvering with spinning electrodynamic
tethers (``orbital_maneuvering.md`` of the specs; the report itself cites only what ships): the performance table and figures (hanging vs
spin plane = orbit plane vs optimal spin plane), the map of ``R_a(k)`` at 60°, and the
closed-loop table of the maneuver scenarios."""

from __future__ import annotations

import time

from ..cosim.progress import Progress
from .markdown import MarkdownDocument

__all__ = ["write_maneuvering"]

#: the reduced report's closed loop: the free-plane scenarios for a few orbits (the full
#: report runs every scenario for the files' 50 orbits)
REDUCED_ORBITS = 2
REDUCED_SCENARIOS = ("maneuver_deorbit", "maneuver_reboost", "maneuver_inclination")


def write_maneuvering(doc: MarkdownDocument, full: bool, progress: Progress
                      ) -> dict[str, float]:
    """The orbital-maneuvering section: the optimal spin plane's rate map, the spec's
    performance table and the closed-loop maneuvers against their predictions.

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: every closed-loop scenario for the files' 50 orbits (else the
        free-plane scenarios for 2 orbits); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Wall times [s] of the performance table and of the closed-loop scenarios.
    """
    from ..cosim.maneuvering import (optimal_spin_plane, performance_cells, performance_table,
                                     plot_performance, plot_rate_map)
    from ..spinning_orbit import spinning_orbit_parameters
    from .maneuver import MANEUVER_SCENARIOS, closed_loop, closed_loop_cells

    timings = {}
    doc.heading(2, "Orbital maneuvering with spinning EDTs (first principles; the slides' "
                "future work)")
    doc.paragraph(
        "The example tether (m_S = 100, m_B = 20, m_t = 10 kg, L = 5 km), peak current "
        "I1 = 1 A, circular "
        "orbits at 700 km. Best change per orbit of each strategy (`spintether maneuver "
        "table`): the hanging EDT along the local vertical, the spin plane in the orbit "
        "plane, the optimal spin plane k* (L-BFGS-B from the best point of a 2° grid of the "
        "hemisphere, confirmed by it), and the best plane containing the orbit normal (the "
        "planes that the orbit-averaged gravity gradient does not turn). k* is given in the "
        "orbital frame: azimuth from the node in the orbit plane, elevation toward the "
        "orbit normal (90° = the orbit plane).")
    progress("performance table (0-90 deg)")
    t0 = time.perf_counter()
    rows = performance_table()
    timings["maneuvering: performance table (20 optima)"] = time.perf_counter() - t0
    doc.table(*performance_cells(rows))
    doc.figure(plot_performance(rows), "maneuver_performance",
               "best |Δa| and |Δi| per orbit: hanging EDT, spin plane = orbit plane, optimal "
               "spin plane, against the inclination (700 km, 1 A)")
    opt = optimal_spin_plane(spinning_orbit_parameters(inclination_deg=60.0), "a")
    doc.figure(plot_rate_map(opt).figure, "maneuver_rate_map_a_60",
               "R_a(k): best |Δa| per orbit over the spin-plane normals at i = 60°, 700 km")
    progress("closed-loop maneuvers")
    t0 = time.perf_counter()
    loops = closed_loop(MANEUVER_SCENARIOS, log=progress) if full else \
        closed_loop(REDUCED_SCENARIOS, REDUCED_ORBITS, log=progress)
    timings["maneuvering: closed-loop scenarios"] = time.perf_counter() - t0
    doc.paragraph(
        f"Closed loop (`spintether maneuver closed-loop`, {50 if full else REDUCED_ORBITS} "
        "orbits" + ("" if full else ", the free spin plane only; the full report runs 50 "
                    "orbits and the held plane too") + "): the FMU's change per orbit "
        "against the predictions on the same trajectory (the law with the measured spin "
        "plane; the optimal plane k* held, i.e. R_q(k*) along the actual orbit; the hanging "
        "EDT at the same peak current, analytical rate), the thrust's share of the peak "
        "bound and the largest peak current.")
    doc.table(*closed_loop_cells(loops))
    return timings
