"""What a user must set to run a model's FMU in the tools it is tested with (FMPy, libcosim,
Ecos, CVode-based Model Exchange importers): a Markdown section generated from the
declaration, appended to the model's README in the FMU's ``documentation/index.html``.

The model-specific advice (which tolerance a model needs, what it costs) is in each model's
README; this section says what holds for every model of the project, with this model's
numbers (time unit, default experiment, event indicators, the Co-Simulation settings). The
claims are those of ``tests/test_interop_*.py``.
"""

from __future__ import annotations

from .declaration import ModelDeclaration

__all__ = ["tool_notes_markdown"]


def _g(x: float) -> str:
    return f"{x:.10g}"


def _whole_nanoseconds(step: float) -> bool:
    return float(round(step * 1e9)) == step * 1e9


def tool_notes_markdown(decl: ModelDeclaration, fmi_version: int) -> str:
    """The section "Importing this FMU into other tools" for ``decl``'s FMU of
    ``fmi_version`` (2 or 3).

    Parameters
    ----------
    decl : ModelDeclaration
    fmi_version : int

    Returns
    -------
    str
        Markdown (a heading, a table, notes).
    """
    exp = decl.default_experiment
    unit = decl.time_unit
    tolerance = exp.get("tolerance")
    step = exp.get("step")
    cs_tolerance = next(v.start for v in decl.variables if v.name == "cs_tolerance")
    tol_text = f"the default experiment's {_g(tolerance)}" if tolerance else "none"
    if step is None:
        ns_text = "a step that is a whole number of nanoseconds (e.g. 1/16)"
    elif _whole_nanoseconds(step):
        ns_text = f"the default experiment's step {_g(step)} is a whole number of nanoseconds"
    else:
        ns_text = (f"the default experiment's step {_g(step)} is not a whole number of "
                   "nanoseconds: libcosim truncates it (use e.g. 1/16, or "
                   f"{round(step * 1e9) / 1e9:.9f} and accept the shorter step)")
    events = (f"{decl.n_event_indicators} event indicator(s); the FMU never changes a "
              "state at an event, so no integrator restart is needed"
              if decl.n_event_indicators else "no event indicators")
    libcosim = ("not supported: libcosim 0.0.6 imports FMI 2.0 only (adding an FMI 3.0 FMU "
                "crashes it); use the FMI 2.0 FMU" if fmi_version == 3 else
                f"time is integer nanoseconds of the FMU time unit ({unit}): {ns_text}. "
                "libcosim passes no tolerance, so the integrator uses `cs_tolerance` "
                f"(default {_g(cs_tolerance)}): set it as an initial value")
    rows = [
        ("FMPy `simulate_fmu`", "CS, ME",
         "`relative_tolerance` is the FMU's integrator tolerance in Co-Simulation (unless "
         f"`cs_tolerance` is set) and CVode's in Model Exchange; default {tol_text}. In "
         "Model Exchange FMPy ignores the experiment's step size (output interval "
         "10^(round(log10(stop − start)) − 3)) and lets CVode take at most 500 steps per "
         "output interval: on 'mxstep steps taken before reaching tout' pass a smaller "
         "`output_interval`"),
        ("libcosim (`libcosimpy`)", "CS", libcosim),
        ("Ecos (`ecospy`)", "CS", "a fixed `step_size`; start values as a parameter set "
         "(`instance::variable`); it passes no tolerance either: set `cs_tolerance`"),
        ("CVode-based importers (fmusim, SUNDIALS)", "ME", f"{events}; a relative tolerance "
         "as for FMPy (`atol = rtol · nominal`); fmusim's CVode too takes at most 500 steps "
         "per output interval (`--output-interval`)"),
    ]
    lines = ["## Importing this FMU into other tools", "",
             f"Tested in the project's CI with FMI {fmi_version}.0 (the interop tests of "
             "spintether-fmu): in each tool at equal settings the results equal FMPy's bit for bit (Co-"
             "Simulation) or to the tolerance (Model Exchange).", "",
             "| tool | interface | what to set |", "|---|---|---|"]
    lines += [f"| {tool} | {interface} | {text} |" for tool, interface, text in rows]
    lines += ["",
              f"- **Time** is {decl.time_description} (unit `{unit}`): a tool that labels "
              "the time axis in seconds shows this quantity.",
              "- **Co-Simulation integrator**: `cs_tolerance` set by the importer wins; else "
              "the experiment's tolerance (`fmi2SetupExperiment`, "
              "`fmi3EnterInitializationMode`); else its default "
              f"{_g(cs_tolerance)}. With debug logging on, category `logIntegrator` says "
              "which integrator and tolerance a run uses, and where the tolerance came from.",
              f"- **A step past stopTime** by more than 1e-9 of it is refused "
              f"(fmi{fmi_version}Error).",
              ""]
    return "\n".join(lines)
