"""Section 7 of the reproduction report: the tethered formation about the Likins-Pringle
equilibrium (thesis), from :func:`spintether_fmu.cosim.formation_stability.formation_study`."""

from __future__ import annotations

import numpy as np

from ..cosim.progress import Progress
from ..cosim.published import (FORMATION_HALF_CONE_ANGLE_DEG, FORMATION_INERTIA_RATIO,
                               FORMATION_INERTIAS_KG_KM2)
from . import findings
from .markdown import MarkdownDocument

__all__ = ["write_formation"]


def _map_figure(doc: MarkdownDocument, grid) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    c = grid.criterion_deg
    colors = ["#dddddd", "#f4a582", "#fddbc7", "#92c5de", "#2166ac"]
    names = ["no equilibrium", "rigid unstable", "stable, slack tether",
             f"stable, taut, Φ < {c:g}°", f"stable, taut, Φ ≥ {c:g}°"]
    present = sorted({int(v) for v in np.unique(grid.code)})   # only what the map shows
    index = np.searchsorted(present, grid.code)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    im = ax.pcolormesh(grid.spin_ratios, grid.size_ratios, index,
                       cmap=ListedColormap([colors[k] for k in present]), vmin=-0.5,
                       vmax=len(present) - 0.5, shading="nearest")
    cb = fig.colorbar(im, ticks=range(len(present)))
    cb.ax.set_yticklabels([names[k] for k in present], fontsize=7)
    ax.set(xlabel="ν_s/ω_c (spin relative to the orbit frame)", ylabel="L/D (D = 10 km)",
           title="m_s = 200 kg, m_e = 100 kg")
    doc.figure(fig, "formation_stability_map", "Stability map over spin rate and L/D: rigid "
               "linear stability (b1 > 0, b2 > 0, b1² > 4b2), tautness of all nine tethers at "
               f"the equilibrium (five-body statics), and the thesis's {c:g}° criterion (axis "
               f"within {90 - c:g}° of nadir, §4.5).")


def write_formation(doc: MarkdownDocument, full: bool, progress: Progress
                    ) -> dict[str, float]:
    """Section 7: half-cone angles, five-body Floquet multipliers, stability map.

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: 360 exponential steps, a 36 × 19 stability map and all four
        thesis cases (else 180 steps and a 15 × 10 map); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Empty: no sub-step of section 7 is timed.
    """
    from ..cosim.formation_stability import formation_study

    r = formation_study(full, progress)
    ref = r.reference
    i_t, i_a = FORMATION_INERTIAS_KG_KM2.values
    doc.heading(2, "7. Tethered formation about the Likins–Pringle equilibrium (thesis)")
    doc.paragraph(
        "Half-cone angle Φ of the equilibrium, from the FMU's calculated parameters "
        f"(I_t = {ref['inertia_transverse'] / 1e6:,.0f} kg·km², I_a = "
        f"{ref['inertia_axial'] / 1e6:,.0f} kg·km²; thesis {i_t:,.0f} and {i_a:,.0f}; "
        f"k_t = {ref['k_t']:.4f}, thesis {FORMATION_INERTIA_RATIO.value}):")
    doc.table(["case", "thesis Φ [°]", "ours Φ [°]", "k_t"],
              [[h.case, f"{h.thesis_deg:.4f}", f"{h.ours_deg:.4f}", f"{h.inertia_ratio:.4f}"]
               for h in r.half_cone])
    doc.paragraph("Thesis values: " + "; ".join(f"{name}, {p.source.location}" for name, p
                                                 in FORMATION_HALF_CONE_ANGLE_DEG.items())
                  + ".",
                  findings.half_cone_finding(r.half_cone, ref))
    doc.paragraph(f"Φ(ν̂_s) + Φ(−ν̂_s) = {r.mirrored_sum_deg:.10f}° (eq. (3.96) makes cos Φ "
                  "odd in ν̂_s: 180°).",
                  findings.minimum_spin_finding(r.approximate_minimum_spin,
                                                r.five_body_minimum_spin))
    fl = r.floquet
    doc.paragraph(
        "**Rigid-body modes among the five-body Floquet multipliers** (reference case, one "
        "spin period T = 2π/|ν_s|; monodromy of the 30-state FMU by the exponential midpoint "
        "rule on its exact Jacobian along the Likins–Pringle motion, "
        f"{fl.steps} steps, in coordinates spinning with the formation). The rigid "
        f"polynomial's b1 = {fl.calculated['stability_b1']:.4f}, b2 = "
        f"{fl.calculated['stability_b2']:.4f} give modal frequencies ω_k (per ω_c) and "
        "multipliers exp(±2πi ω_k/|ν̂_s|):")
    doc.table(["rigid-body multiplier", "nearest five-body multiplier", "distance",
               "ω_k (polynomial)", "ω_k (five-body)"],
              [[f"{m.predicted:.5f}", f"{m.nearest:.5f}", f"{m.distance:.1e}",
                f"{m.frequency_predicted:.5f}", f"{m.frequency_five_body:.5f}"]
               for m in r.rigid_modes])
    doc.paragraph(findings.five_body_finding(r.largest_modulus_away, r.near_one,
                                             r.near_one_alignment, fl.steps,
                                             len(fl.multipliers)))
    _map_figure(doc, r.map)
    doc.paragraph(findings.stability_map_finding(r.map.good_spans(), r.map.slack_after_spans()))
    if r.cases:
        doc.paragraph("Five-body Floquet analysis of the thesis's four cases:")
        doc.table(["case", "max distance rigid ↔ five-body", "max |λ| away from +1"],
                  [[name, f"{d:.1e}", f"{m:.6f}"] for name, d, m in r.cases])
    return {}
