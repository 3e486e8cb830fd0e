"""Section 6 of the reproduction report: the spin plane of a spinning tether (slides), from
:mod:`spintether_fmu.cosim.spin_plane_equilibria`."""

from __future__ import annotations


from ..cosim.progress import Progress
from ..cosim.published import SLIDES_CASES
from . import findings
from .markdown import MarkdownDocument

__all__ = ["write_spin_plane"]


def _case_verdict(c) -> str:
    fp = c.fixed_point
    if fp is None:
        return "no fixed point of the one- or two-orbit map within 5°"
    return (f"fixed point of the {'one' if c.orbits == 1 else 'two'}-orbit map at "
            f"θ = {fp.theta_deg:.2f}°, β = {fp.beta_deg:.2f}° ({c.distance_deg:.2f}° from the "
            f"start): {fp.kind}, multipliers {fp.multipliers[0]:.4f}, {fp.multipliers[1]:.4f}")


def write_spin_plane(doc: MarkdownDocument, full: bool, progress: Progress
                     ) -> dict[str, float]:
    """Section 6: orbit-normal equilibria, the one-orbit map's fixed points, the slides'
    three cases and how far the full model follows the averaged one.

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: Newton from 60 points on the sphere (else 30); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Empty: no sub-step of section 6 is timed.
    """
    from ..cosim.spin_plane_equilibria import spin_plane_study

    r = spin_plane_study(full, progress)
    doc.heading(2, "6. Spinning tether: averaged spin-plane dynamics (slides)")
    doc.paragraph("**Orbit-normal equilibria.** `±k_O` are equilibria of the averaged model "
                  "for any eccentricity (`k_B·i_O = 0` for all ν makes `dk_B/dν = 0`): Newton "
                  "from ±k_O at six true anomalies; largest residual or displacement:")
    doc.table(["e", "max |f| or |k − k_O|"], [[f"{e}", f"{w:.1e}"] for e, w in r.normal_residuals])
    doc.paragraph(findings.orbit_normal_finding(r.normal_residuals))
    doc.paragraph("**Circular orbit (e = 0, Ω = 8)**: multipliers of the one-orbit map at ±k_O "
                  "against exp(±2πi sqrt(1 ± 3/(2Ω))) (the linearized averaged model about "
                  "±k_O):")
    doc.table(["fixed point", "expected", "ours", "difference"],
              [[("+" if c.sign > 0 else "−") + "k_O", f"exp(±2πi·{c.frequency:.6f})",
                f"{c.multipliers[1]:.8f}", f"{c.difference:.1e}"] for c in r.circular])
    for spin, points in r.fixed_points.items():
        doc.paragraph(f"**One-orbit map, i = {r.inclination_deg:g}°, e = {r.eccentricity:g}, "
                      f"Ω = {spin:+g}** (started at perigee; Newton from {r.starts} points "
                      "spread on the sphere plus ±k_O): fixed points, Lefschetz index sign "
                      "det(I − DP); " + findings.index_sum_finding(points))
        doc.table(["θ [°]", "β [°]", "type", "λ1", "λ2", "index"],
                  [[f"{p.theta_deg:.2f}", f"{p.beta_deg:.2f}", p.kind,
                    f"{p.multipliers[0]:.5f}", f"{p.multipliers[1]:.5f}", f"{p.index:+d}"]
                   for p in points])
    doc.paragraph("**The slides' three cases, classified from the model** (nearest fixed point "
                  "of the one- or two-orbit map; slides, spin-plane evolution, cases "
                  f"{', '.join(SLIDES_CASES)}):")
    doc.table(["case", "start", "slides", "ours"],
              [[c.name, f"θ0 = {c.case.theta0_deg}°, β0 = {c.case.beta0_deg}°, "
                        f"Ω = {c.case.spin_rate:+g}", c.case.behaviour, _case_verdict(c)]
               for c in r.cases])
    doc.paragraph(*(findings.slides_case_finding(c) for c in r.cases),
                  findings.fast_spin_finding(r.fast_spin))
    return {}
