"""A model's reference page (Markdown), generated from what the FMU is generated from.

The page of the documentation site for each model of :func:`spintether_fmu.models`: the
model's README (equations, frames, the published numbers it reproduces) with its constants
substituted, the FMU's capabilities as its built `modelDescription.xml` declares them,
and every variable of the declaration (`variables.toml`) with causality, unit, start
value, range and description, the Co-Simulation settings last. Nothing on the page is
written by hand twice, so it cannot drift from the FMU.
"""

from __future__ import annotations

import re

from ..constants import substitute
from ..declaration import ModelDeclaration, Variable
from ..registry import describe, fmu_path

__all__ = ["model_reference", "plain_markdown", "KIND_TITLES"]

#: the declaration's variable kinds, in value-reference order, with their section titles
KIND_TITLES = {
    "parameter": "Parameters",
    "calculated_parameter": "Calculated parameters",
    "input": "Inputs",
    "state": "Continuous states",
    "derivative": "State derivatives",
    "output": "Outputs",
    "local": "Locals",
}

_INTEGRATORS = {
    "dopri5": "Dormand–Prince 5(4), adaptive steps with error control "
              "(`cs_tolerance`, `cs_max_step`); with `cs_fixed_step > 0` equal steps "
              "without error control",
    "gbs": "Gragg–Bulirsch–Stoer extrapolation, adaptive order and steps with error control "
           "(`cs_tolerance`, `cs_max_step`); with `cs_fixed_step > 0` equal steps "
           "extrapolated to the fixed order `cs_extrapolation_order`",
}
_MARKUP = re.compile(r"([\\`*_\[\]<>|#~{}$])")


def plain_markdown(text: str) -> str:
    """Text shown as written in Markdown (and in a table cell): markup characters escaped,
    line breaks joined.

    Parameters
    ----------
    text : str
        Plain text, e.g. a variable's description.

    Returns
    -------
    str
    """
    return " ".join(_MARKUP.sub(r"\\\1", text).split())


def _code(text: str) -> str:
    return f"`{text}`"


def _number(x: float | None) -> str:
    return "" if x is None else f"{x:.10g}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines + [""]


def _attributes(v: Variable) -> str:
    return ", ".join(f"{key} `{value}`" for key, value in (
        ("causality", v.causality), ("variability", v.variability), ("initial", v.initial),
        ("type", v.type)) if value)


def _variable_table(variables: list[Variable]) -> list[str]:
    """The FMI attributes shared by all the variables (one sentence), then a table with
    the rest: value reference, name, unit, start, nominal (states), range, description,
    and the attributes where they differ."""
    shared = {_attributes(v) for v in variables}
    nominal = any(v.nominal is not None for v in variables)
    header = ["VR", "name", "unit", "start"] + (["nominal"] if nominal else []) + \
        ["range", "description"] + (["FMI attributes"] if len(shared) > 1 else [])
    rows = []
    for v in variables:
        bounded = v.min is not None or v.max is not None
        row = [str(v.value_reference), _code(v.name), _code(v.unit), _number(v.start)]
        if nominal:
            row.append(_number(v.nominal))
        row += [_code(v.range_text()) if bounded else "", plain_markdown(v.description)]
        if len(shared) > 1:
            row.append(_attributes(v))
        rows.append(row)
    lead = [f"All of them: {shared.pop()}.", ""] if len(shared) == 1 else []
    return lead + _table(header, rows)


def _readme(decl: ModelDeclaration) -> tuple[str | None, str]:
    """(title of the README's first heading, the README after it), constants substituted."""
    path = decl.folder / "README.md"
    if not path.is_file():
        return None, ""
    text = substitute(path.read_text(encoding="utf-8"), decl.constants, str(path))
    first, _, rest = text.partition("\n")
    if first.startswith("# "):
        return first[2:].strip(), rest
    return None, text


def _split_intro(readme: str) -> tuple[str, str]:
    """(the README's text before its first section, its sections)."""
    lines = readme.strip().splitlines()
    first = next((k for k, line in enumerate(lines) if line.startswith("## ")), len(lines))
    return "\n".join(lines[:first]).strip(), "\n".join(lines[first:]).strip()


def _capabilities(name: str) -> list[list[str]]:
    import fmpy

    md = fmpy.read_model_description(str(fmu_path(name)))
    rows = [["FMI version", md.fmiVersion], ["GUID", _code(md.guid)],
            ["generation tool", plain_markdown(md.generationTool or "")]]
    for label, kind in (("Model Exchange", md.modelExchange), ("Co-Simulation",
                                                               md.coSimulation)):
        if kind is None:
            rows.append([label, "no"])
            continue
        flags = [f for f in ("providesDirectionalDerivative", "canGetAndSetFMUstate",
                             "canSerializeFMUstate", "canHandleVariableCommunicationStepSize",
                             "canInterpolateInputs", "needsExecutionTool")
                 if getattr(kind, f, False)]
        rows.append([label, "yes; " + ", ".join(_code(f) for f in flags)])
    experiment = md.defaultExperiment
    if experiment is not None:
        rows.append(["default experiment", ", ".join(
            f"{key} = {value}" for key in ("startTime", "stopTime", "tolerance", "stepSize")
            if (value := getattr(experiment, key, None)) is not None)])
    return rows


def model_reference(name: str) -> str:
    """The reference page of model `name`, in Markdown (MyST).

    Parameters
    ----------
    name : str
        A model identifier of :func:`spintether_fmu.models`; its FMU is built if missing or
        stale (the page shows what the built FMU declares).

    Returns
    -------
    str
        The page: title, description, FMU facts, the model's README, the variables by
        kind, the Co-Simulation settings.
    """
    decl = describe(name)
    title, readme = _readme(decl)
    out = [f"({name}-reference)=", "", f"# {plain_markdown(title or name)}", "",
           plain_markdown(decl.description), ""]
    cs = [v for v in decl.by_kind("parameter") if v.name.startswith("cs_")]
    facts = [["model identifier", _code(name)],
             ["FMU time", plain_markdown(decl.time_description)],
             ["unit of FMU time", _code(decl.time_unit)],
             ["continuous states", str(len(decl.states))],
             ["event indicators", str(decl.n_event_indicators)],
             ["Co-Simulation integrator", f"{_code(decl.cs_integrator)}: "
                                          f"{_INTEGRATORS.get(decl.cs_integrator, '')}"]]
    intro, sections = _split_intro(readme)
    if intro:
        out += [intro, ""]
    out += ["## The FMU", ""] + _table(["attribute", "value"], facts + _capabilities(name))
    out += [f"Declared in `fmu_src/{decl.folder.name}/variables.toml`; the physics is "
            f"`fmu_src/{decl.folder.name}/model.c`. Load it with "
            f"`spintether_fmu.fmu_path(\"{name}\")` (built on first use).", ""]
    if sections:
        out += [sections, ""]
    out += ["## Variables", "",
            "VR is the value reference; the range is checked by the FMU, which rejects a "
            "value outside it with `fmi2Error` and a message naming the variable.", ""]
    for kind, section in KIND_TITLES.items():
        variables = [v for v in decl.by_kind(kind) if v not in cs]
        if not variables:
            continue
        out += [f"### {section}", ""] + _variable_table(variables)
    out += ["## Co-Simulation settings", "",
            "Parameters the build appends to every model: the FMU-internal integrator of "
            f"`fmi2DoStep` ({_INTEGRATORS.get(decl.cs_integrator, decl.cs_integrator)}).", ""]
    out += _variable_table(cs)
    return "\n".join(out) + "\n"
