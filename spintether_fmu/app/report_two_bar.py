"""Sections 1-5 of the reproduction report (two-bar and one-bar tethers): the tables and
figures of the analyses in :mod:`spintether_fmu.cosim.free_oscillations`,
:mod:`spintether_fmu.cosim.periodic_solutions` and :mod:`spintether_fmu.cosim.tether_floquet`,
with the findings of :mod:`spintether_fmu.app.findings`.

Each ``write_*`` function runs its analysis, appends its section to the document and
returns the wall times of its timed sub-steps.
"""

from __future__ import annotations

import math

import numpy as np

from ..cosim.progress import Progress
from ..cosim.published import (APPENDIX_SOURCE, FIG2A_CRITICAL, FIG2A_MASS_RATIOS,
                               FIG7_MASS_RATIO, FIG9_INCLINATION_DEG, ONE_BAR_SOURCE,
                               PERIODIC_SOLUTION_RANGE, PROSEDS_CRITICAL,
                               PROSEDS_LATERAL_FREQUENCIES, PROSEDS_MASS_RATIOS,
                               RIGID_LIBRATION_FREQUENCIES, UNIFORM_FREQUENCY_SOURCE)
from . import findings
from .markdown import MarkdownDocument, format_number
from .report_figures import coarse_grid_note, grid_style, plain_log_ticks, style_legend

__all__ = ["write_free_oscillations", "write_periodic_solutions", "write_proseds_multipliers",
           "write_uniform_multipliers", "write_one_bar", "write_extensions"]



def write_free_oscillations(doc: MarkdownDocument, full: bool, progress: Progress
                            ) -> dict[str, float]:
    """Section 1: free frequencies and the critical length ratio (paper Fig. 2).

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: 43 values of Λ and 40 of δ (else 22 and 16); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Empty: no sub-step of section 1 is timed.
    """
    import matplotlib.pyplot as plt

    from ..cosim.free_oscillations import free_oscillations

    r = free_oscillations(full, progress)
    doc.heading(2, "1. Two-bar free oscillations and the critical length ratio (paper Fig. 2)")
    doc.paragraph("Frequencies (per orbital rate) of the unforced linearization at the local "
                  "vertical, from the FMU's exact Jacobian; Λ* by minimizing ω2(Λ) "
                  "numerically (not from eq. 10).")
    f, pc, fc = r.proseds_frequencies, r.proseds_critical, r.fig2a_critical
    d1, d2 = PROSEDS_MASS_RATIOS.values
    a1, a2 = FIG2A_MASS_RATIOS.values
    rows = [[f"ProSEDS (δ {d1}, {d2}): ω2, ω4", PROSEDS_LATERAL_FREQUENCIES.printed(),
             f"{f[2]:.4f}, {f[3]:.4f}"],
            ["ProSEDS Λ*, ω2*, ω4*", PROSEDS_CRITICAL.printed(),
             f"{pc.length_ratio:.4f}, {pc.omega2:.4f}, {pc.omega4:.4f}"],
            [f"δ1 = {a1}, δ2 = {a2}: Λ*, ω2*, ω4* (Fig. 2a)", FIG2A_CRITICAL.printed(),
             f"{fc.length_ratio:.4f}, {fc.omega2:.3f}, {fc.omega4:.3f}"],
            ["in-plane and out-of-plane librations", "√3, 2", f"{f[0]:.6f}, {f[1]:.6f}"]]
    rows += [[f"uniform δ = {u.delta}: ω2 (formula after Fig. 2)", f"{u.paper:.5f}",
              f"{u.ours:.5f}"] for u in r.uniform]
    doc.table(["quantity", "paper", "ours (FMU)"], rows)
    sources = (PROSEDS_LATERAL_FREQUENCIES, PROSEDS_CRITICAL, FIG2A_CRITICAL,
               RIGID_LIBRATION_FREQUENCIES)
    doc.paragraph("Sources: " + "; ".join(f"{p.meaning}: {p.source.cite()}" for p in sources)
                  + f"; uniform ω2: {UNIFORM_FREQUENCY_SOURCE.cite()}.")
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(r.fig2a_length_ratios, r.fig2a_lateral[:, 0], label="ω2")
    ax[0].plot(r.fig2a_length_ratios, r.fig2a_lateral[:, 1], "--", label="ω4")
    ax[0].plot([fc.length_ratio], [fc.omega2], "o", label=f"Λ* = {fc.length_ratio:.3f}")
    ax[0].set(xlabel="Λ = L1/L", ylabel="ω / ω_orbit", ylim=(0, 40),
              title=f"a) δ1 = {a1}, δ2 = {a2}")
    ax[0].legend()
    ax[1].loglog(r.uniform_mass_ratios, r.uniform_lateral[:, 0], label="ω2")
    ax[1].loglog(r.uniform_mass_ratios, r.uniform_lateral[:, 1], "--", label="ω4")
    ax[1].set(xlabel="δ = m_T/m_B", ylabel="ω / ω_orbit", title="b) uniform tether")
    plain_log_ticks(ax[1], "x")
    plain_log_ticks(ax[1], "y")
    ax[1].legend()
    doc.figure(fig, "fig2_frequencies", "Fig. 2 reproduced: lateral frequencies vs Λ and δ.")
    return {}


def _shape_table(doc: MarkdownDocument, shapes) -> None:
    doc.table(["i [°]", "ε", "θ1(0) [rad]", "tip out-of-plane swing / L",
               "T out-of-plane swing / L", "θ1 range [rad]", "max |θ2|", "max |φ1|",
               "max |φ2|"],
              [[f"{s.inclination_deg:g}", f"{s.eps}", f"{s.theta1_start:.4f}",
                f"{s.tip_swing:.4f}", f"{s.articulation_swing:.4f}", f"{s.theta1_range:.4f}",
                f"{s.theta2_max:.4f}", f"{s.phi1_max:.4f}", f"{s.phi2_max:.4f}"]
               for s in shapes])


def _shape_figure(doc: MarkdownDocument, shapes, n_inc: int, name: str, title: str,
                  figure: str) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, group, key in ((axes[0], shapes[:n_inc], "i"), (axes[1], shapes[n_inc:], "ε")):
        for s in group:
            p = s.projection
            lab = f"i = {s.inclination_deg}°" if key == "i" else f"ε = {s.eps}"
            line, = ax.plot(p[:, 3], -p[:, 2], label=lab)
            ax.plot(p[:, 1], -p[:, 0], ":", color=line.get_color())
        fixed = (f"ε = {group[0].eps}" if key == "i" else f"i = {group[0].inclination_deg:g}°")
        ax.set(xlabel="flight direction z / L", ylabel="orbit normal (−y) / L",
               title=f"{title}: {fixed}")
        style_legend(ax, [("-", "tip B"), (":", "articulation T")], fontsize=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.xaxis.set_major_locator(MaxNLocator(5))     # the equal aspect widens the x range
    fig.tight_layout()
    doc.figure(fig, name, f"{figure} reproduced ({title}): tip B (solid) and articulation T "
               "(dotted) over one orbit, projected on the local horizontal plane.")


def write_periodic_solutions(doc: MarkdownDocument, full: bool, progress: Progress
                             ) -> dict[str, float]:
    """Section 2: the printed ProSEDS coefficients, the Appendix, Figs. 4 and 7.

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: inclinations 15°, 30°, … 75° and ε1 = 0.1, 0.3, 0.5, 0.7
        (else 15°, 45°, 75° and 0.1, 0.5); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Wall times [s] of the study's timed sub-steps, by description.
    """
    from ..cosim import periodic_solutions as ps

    r = ps.periodic_solutions(full, progress)
    i1, i2 = ps.SEPARATING_INCLINATIONS_DEG
    doc.heading(2, "2. Periodic solutions (paper eqs. 12-19, Appendix, Figs. 4 and 7)")
    doc.paragraph(
        "Our periodic orbit is exact (half-period shooting with the mirror symmetry "
        "`x(ν+π) = P x(ν)`, Newton to 1e-13). Its ε-expansion is extracted by computing the "
        f"orbit at {ps.EXPANSION_NODES} Chebyshev values of ε in [−0.2, 0.2], taking Fourier "
        "coefficients in ν (FFT, 64 samples) and interpolating each by a polynomial in ε. The "
        f"s²i and c²i parts of a printed coefficient are separated with the orbits at i = "
        f"{i1}° and {i2}°.")
    doc.paragraph(
        "**ProSEDS, eqs. (12)-(15)** (δ1 = 10/20.4, δ2 = 2/20.4, ε2 = 0): printed value, ours "
        f"(± the spread between the fits through {ps.EXPANSION_NODES} and {ps.CHECK_NODES} "
        "orbits: our uncertainty), and whether ours *truncated* to the printed digits equals "
        "it (for some value within the uncertainty).")
    doc.table(["term", "paper", "ours", "= printed (truncated)"],
              [[c.term.label, f"{c.printed}", f"{c.ours:.6g} ± {c.uncertainty:.1g}",
                "yes" if c.truncated else "**no**"] for c in r.coefficients])
    readings = [None if c.truncated else ps.misprint_reading(c) for c in r.coefficients]
    doc.paragraph("Findings:", findings.printed_digits_finding(r.coefficients,
                                                               r.coefficients_rounded),
                  findings.misprint_finding(r.coefficients, readings, r.scale_checks))
    d, deg = r.appendix_case
    doc.paragraph(f"**Uniform tether, Appendix A0–D2** (δ = {d}, i = {deg:g}°; "
                  f"{APPENDIX_SOURCE.cite()}): the exact formulas against our orbit's ε², ε³ "
                  "coefficients.")
    doc.table(["coefficient", "Appendix", "ours", "relative difference"],
              [[c.name, f"{c.appendix:.10g}", f"{c.ours:.10g}", f"{c.relative_difference:.1e}"]
               for c in r.appendix])
    doc.paragraph(findings.appendix_finding(r.appendix))
    n = len(r.inclination_cases)
    _shape_figure(doc, r.proseds_shapes, n, "fig4_proseds_orbits", "ProSEDS", "Fig. 4")
    _shape_table(doc, r.proseds_shapes)
    _shape_figure(doc, r.uniform_shapes, n, "fig7_uniform_orbits",
                  f"uniform δ = {FIG7_MASS_RATIO.value:g}", "Fig. 7")
    _shape_table(doc, r.uniform_shapes)
    doc.paragraph(findings.orbit_shape_finding(r.proseds_shapes, r.uniform_shapes,
                                               r.inclination_cases, r.current_cases))
    return r.wall_seconds


def write_proseds_multipliers(doc: MarkdownDocument, full: bool, progress: Progress
                              ) -> dict[str, float]:
    """Section 3: ProSEDS multipliers (paper Figs. 5, 6).

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: Fig. 5's grid, 8 inclinations × 61 values of ε (else 5 × 7); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        The wall time [s] of the multiplier sweep, by its description.
    """
    import matplotlib.pyplot as plt

    from ..cosim.tether_floquet import LATERAL, RIGID, proseds_multipliers
    from ..cosim.tether_stability import TWO_BAR_ORDER, TWO_BAR_STEP

    r = proseds_multipliers(full, progress)
    range_end = PERIODIC_SOLUTION_RANGE.value
    doc.heading(2, "3. Floquet multipliers of the two-bar tether (paper Figs. 5, 6, 8-10)")
    doc.paragraph(
        "Monodromy matrices by central differences of the FMU's fixed-step Co-Simulation runs "
        f"over half an orbit (fixed steps π/{math.pi / TWO_BAR_STEP:.0f}, GBS extrapolation "
        f"of order {TWO_BAR_ORDER}), at every grid point of a continuation in ε (grid: "
        f"{r.points_in_range} values of ε up to ε sin i = {range_end:g}, the paper's range "
        f"({PERIODIC_SOLUTION_RANGE.source.cite()}), and on to ε sin i = {r.beyond:g} with "
        "our exact orbits). Multipliers are named after the unforced normal mode their "
        "eigenvector continues.")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    fig6, axes6 = plt.subplots(1, 2, figsize=(11, 4.2))
    style = grid_style(full)
    for k, (deg, (eps, mods)) in enumerate(r.curves.items()):
        ax = axes[0] if deg >= 30 else axes[1]
        color = f"C{k % 10}"
        for lab in RIGID + LATERAL:
            ax.plot(eps * math.sin(math.radians(deg)), mods[lab][:, 0],
                    "-" if lab in LATERAL else ":", color=color,
                    label=f"i = {deg}°" if lab == LATERAL[1] else None, **style)
        if deg <= 30:
            sel = eps > 0
            for ax6, group in ((axes6[0], RIGID), (axes6[1], LATERAL)):
                for lab in group:
                    s = (mods[lab][sel, 0] - 1) / eps[sel] ** 3
                    ax6.plot(eps[sel], s, "-" if "out" in lab else "--", color=color,
                             label=f"i = {deg}°" if "out" in lab else None, **style)
    for ax, title in ((axes[0], "a) high inclination"), (axes[1], "b) low inclination")):
        ax.axvline(range_end, color="k", lw=0.6)
        ax.set(xlabel="ε1 sin i", ylabel="|λ|", title=f"Fig. 5{title}", yscale="log")
        style_legend(ax, [("-", "lateral pairs"), (":", "rigid pairs")], fontsize=7)
    points = len(next(iter(r.curves.values()))[0])
    doc.figure(fig, "fig5_proseds_moduli", "Fig. 5 reproduced (ProSEDS): moduli of the "
               "multipliers, lateral pairs solid, rigid pairs dotted (each pair's larger "
               f"modulus); the paper's range ends at ε1 sin i = {range_end:g} (vertical line)."
               + coarse_grid_note(full, points))
    axes6[0].set(xlabel="ε1", ylabel="σ = (|λ| − 1)/ε1³", title="Fig. 6a: rigid-body pairs")
    axes6[1].set(xlabel="ε1", ylabel="σ", title="Fig. 6b: lateral pairs")
    for a in axes6:
        style_legend(a, [("-", "out-of-plane"), ("--", "in-plane")], fontsize=7)
    doc.figure(fig6, "fig6_proseds_sigma", "Fig. 6 reproduced (ProSEDS): σ of each pair "
               "(out-of-plane solid, in-plane dashed)." + coarse_grid_note(full, points))
    rows = []
    for s in r.summaries:
        si = math.sin(math.radians(s.inclination_deg))
        rows.append([f"{s.inclination_deg}", ", ".join(map(str, s.pairs_inside)),
                     ", ".join(map(str, s.pairs_beyond)) or "—",
                     ", ".join(f"{x:+.3g}" for x in s.sigma_rigid),
                     ", ".join(f"{x:+.3g}" for x in s.sigma_lateral),
                     f"{s.peak_inside.eps * si:.2f} ({s.peak_inside.modulus:.4g})",
                     f"{s.peak_all.eps * si:.2f} ({s.peak_all.modulus:.4g})",
                     ("yes" if s.real_inside else "no") + " / "
                     + ("yes" if s.real_beyond else "no")])
    doc.table(["i [°]", f"pairs with |λ|>1, ε sin i ≤ {range_end:g}", f"beyond, to {r.beyond:g}",
               "σ rigid (in, out), median", "σ lateral (in, out), median",
               f"max lateral |λ| for ε sin i ≤ {range_end:g} at (value)",
               f"max for ε sin i ≤ {r.beyond:g} at (value)", "real pairs (inside / beyond)"],
              rows)
    doc.paragraph(findings.unstable_pairs_finding(
        r.summaries, r.reciprocal_error, r.finer_step_error, r.variational_error,
        r.max_determinant_error, r.check_rigid_distance, r.beyond))
    doc.paragraph(findings.lateral_maximum_finding(r.summaries, r.beyond))
    doc.paragraph(findings.failures_finding(r.failures))
    return {f"ProSEDS multiplier sweep, {sum(len(c[0]) for c in r.curves.values())} points, "
            "2 workers": r.sweep_seconds}


def write_uniform_multipliers(doc: MarkdownDocument, full: bool, progress: Progress
                              ) -> dict[str, float]:
    """Section 3, uniform conductive tether (paper Figs. 8-10).

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: 61 values of ε, two Fig. 8 cases, five of Fig. 9 and of Fig. 10
        (else 7 values; 1, 2, 2 cases); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        The wall time [s] of the uniform-tether sweeps, by their description.
    """
    import matplotlib.pyplot as plt

    from ..cosim.tether_floquet import LATERAL, RIGID, uniform_multipliers

    r = uniform_multipliers(full, progress)
    doc.heading(3, "Uniform conductive tether (Figs. 8-10)")
    fig8 = [r.chains[c] for c in r.fig8]
    fig, axes = plt.subplots(1, len(fig8), figsize=(5.5 * len(fig8), 4), squeeze=False)
    style = grid_style(full)
    for ax, c in zip(axes[0], fig8):
        mods, split = c.moduli, c.real
        for lab in RIGID + LATERAL:
            ax.plot(c.eps, mods[lab][:, 0], label=lab, **style)
            ax.plot(c.eps, mods[lab][:, 1], ":", color=ax.lines[-1].get_color(), **style)
        if split.any():
            ax.plot(c.eps[split], np.ones(split.sum()), "k|", ms=12, label="real pair")
        ax.set(xlabel="ε", ylabel="|λ|", title=f"δ = {c.delta}, i = {c.inclination_deg:g}°",
               yscale="log")
        plain_log_ticks(ax)
        style_legend(ax, [("-", "larger modulus of the pair"), (":", "smaller modulus")],
                     fontsize=7)
    doc.figure(fig, "fig8_uniform_bifurcations", "Fig. 8 reproduced: moduli for heavy "
               "uniform tethers (both moduli of each pair, solid and dotted: a complex pair's "
               "coincide, a real pair shows two curves)." + coarse_grid_note(full, r.points))
    doc.table(["δ", "i [°]", "real pairs found", "first at ε"],
              [[f"{c.delta}", f"{c.inclination_deg:g}", "yes" if c.real.any() else "no",
                format_number(c.eps[c.real][0] if c.real.any() else None)] for c in fig8])
    doc.paragraph(findings.real_pairs_finding(fig8))
    groups = {}
    for name, cases, title, figure in (
            ("fig9_uniform_delta", r.fig9, f"i = {r.fig9[0][1]:g}°, δ varies", "Fig. 9"),
            ("fig10_uniform_inclination", r.fig10, f"δ = {r.fig10[0][0]:g}, i varies",
             "Fig. 10")):
        chains = groups[name] = [r.chains[c] for c in cases]
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        rows = []
        for c in chains:
            e, s_lat, s_rig = c.sigma_curves()
            lab = f"δ = {c.delta}" if "delta" in name else f"i = {c.inclination_deg:g}°"
            axes[0].plot(e, s_lat, label=lab, **grid_style(full))
            axes[1].plot(e, s_rig, label=lab, **grid_style(full))
            s = c.summary
            if s is None:
                rows.append([lab, "—", "—", "—", "0"])
                continue
            rows.append([lab, f"{s['peak_eps']:.3g}", f"{s['peak_sigma']:.3g}",
                         f"{s['rigid_sigma']:.3g}", f"{s['last_eps']:.3g} ({s['failed']} failed)"])
        axes[0].set(xlabel="ε", ylabel="σ", title=f"lateral (out-of-plane), {title}")
        axes[1].set(xlabel="ε", ylabel="σ", title=f"rigid (out-of-plane), {title}")
        for a in axes:
            a.legend(fontsize=7)
        doc.figure(fig, name, f"{figure} reproduced: σ = (|λ|−1)/ε³ of the unstable lateral "
                   f"and rigid pairs, {title}." + coarse_grid_note(full, r.points))
        doc.table(["case", "ε at the lateral σ peak", "peak σ", "rigid σ (low ε)",
                   "largest ε with an orbit"], rows)
    if r.fig9[0][1] != FIG9_INCLINATION_DEG.value:
        doc.paragraph(f"(Reduced grid: Fig. 9 at i = {r.fig9[0][1]:g}°, the paper's is "
                      f"{FIG9_INCLINATION_DEG.value:g}°.)")
    doc.paragraph(*findings.sigma_peak_findings(groups["fig9_uniform_delta"],
                                                groups["fig10_uniform_inclination"]),
                  "Grid resolution: the ε step of the chain.")
    return {f"uniform-tether sweeps, {len(r.chains)} chains × {r.points} points":
            r.sweep_seconds}


def write_one_bar(doc: MarkdownDocument, full: bool, progress: Progress) -> dict[str, float]:
    """Section 4: the one-bar tether's σ against (π/9) cos i sin²i.

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: not used (the one-bar sweep is the same in both); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Empty: no sub-step of section 4 is timed.
    """
    from ..cosim.tether_floquet import one_bar_sigmas

    progress("one-bar sweep")
    rows = one_bar_sigmas()
    doc.heading(2, "4. One-bar tether: multipliers vs (π/9) cos i sin²i ε³ (Ref. 8)")
    doc.table(["i [°]", "(π/9) ci s²i"] + [f"σ/ref at ε = {e}" for e in rows[0].eps],
              [[f"{r.inclination_deg}", f"{r.reference:.6f}"]
               + [f"{v:.5f}" if math.isfinite(v) else "—" for v in r.out_of_plane]
               for r in rows])
    doc.paragraph(f"σ of the out-of-plane pair divided by the asymptotic value "
                  f"({ONE_BAR_SOURCE.cite()}).", findings.one_bar_finding(rows))
    return {}


def write_extensions(doc: MarkdownDocument, full: bool, progress: Progress
                     ) -> dict[str, float]:
    """Section 5: hinge damping and a current modulated at 2ν.

    A :class:`~spintether_fmu.app.report.SectionWriter` (no example: it runs the section's
    study, FMU runs of seconds to minutes).

    Parameters
    ----------
    doc, full, progress
        ``full``: 31 values of ε per curve (else 7); the rest as
        :meth:`SectionWriter.__call__ <spintether_fmu.app.report.SectionWriter.__call__>`
        says.

    Returns
    -------
    dict of str to float
        Empty: no sub-step of section 5 is timed.
    """
    import matplotlib.pyplot as plt

    from ..cosim.tether_floquet import extensions

    r = extensions(full, progress)
    doc.heading(2, "5. Beyond the paper: hinge damping and a current at twice the orbital "
                "frequency")
    doc.paragraph("Both keep the half-period mirror symmetry, so the same half-period "
                  f"shooting applies. ProSEDS, i = {r.inclination_deg:g}°.")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    rows = []
    for ax, cases, title in ((axes[0], r.damping, "hinge damping c"),
                             (axes[1], r.modulation,
                              "modulation k of ε(1 + k cos 2(ν − π/2))")):
        for c in cases:
            line, = ax.plot(c.eps, c.lateral_out,
                            label=f"{c.parameter.split('_')[-1]} = {c.value}",
                            **grid_style(full))
            ax.plot(c.eps, c.rigid_out, ":", color=line.get_color(), **grid_style(full))
            rows.append([title, f"{c.value}", f"{c.max_modulus:.6f}", f"{c.max_rigid_out:.8f}",
                         "stable" if c.stable else "unstable"])
        ax.set(xlabel="ε1", ylabel="|λ|", title=title, yscale="log")
        style_legend(ax, [("-", "lateral out-of-plane"), (":", "rigid out-of-plane")],
                     fontsize=7)
    plain_log_ticks(axes[1])           # under a decade: 1, 2, 3, not 2 × 10⁰ over the label
    fig.tight_layout()
    doc.figure(fig, "ext_damping_modulation", "Largest modulus of the lateral out-of-plane "
               "pair (solid) and the rigid out-of-plane pair (dotted) with hinge damping "
               "(left) and a 2ν current modulation (right), ProSEDS, "
               f"i = {r.inclination_deg:g}°." + coarse_grid_note(full, len(r.damping[0].eps)))
    doc.table(["case", "value", "max |λ| over ε", "max rigid out-of-plane |λ|",
               "periodic orbit"], rows)
    doc.paragraph(findings.damping_finding(r.damping, r.damped_modes))
    doc.paragraph(findings.modulation_finding(r.modulation))
    return {}
