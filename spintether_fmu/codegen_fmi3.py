"""Generate the FMI 3.0 ``modelDescription.xml`` and ``sources/buildDescription.xml`` of a
model from its declaration (the same ``variables.toml`` as the FMI 2.0 FMU).

What FMI 3.0 asks beyond the FMI 2.0 description (:mod:`spintether_fmu.codegen`):

- ``instantiationToken`` instead of ``guid``; typed variable elements (``<Float64>``,
  ``<Int32>``) whose ``derivative`` attribute is the value reference of the state;
- exactly one variable with ``causality="independent"``: ``time`` (value reference
  ``N_VARS``, one past the declared variables), in the model's time unit;
- event indicators are variables (``event_indicator_<k>``, value references
  ``N_VARS + 1 + k``) listed in ``<ModelStructure><EventIndicator>``;
- ``<ModelStructure>`` lists value references. Its ``dependencies`` are left out (meaning:
  every known): in FMI 3.0 the knowns of an output or derivative include the parameters and
  the independent variable, and a listed known must be one the directional derivatives can
  take, while the build's trace (and ``fmi3GetDirectionalDerivative``) covers the states
  and inputs only. The exact state and input dependencies are in the FMI 2.0 FMU;
- the source files are named in ``sources/buildDescription.xml`` (FMI 3.0, section 2.5.1).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Sequence

from .codegen import GENERATOR, LOG_CATEGORIES, _unit_definitions, initial_unknowns
from .declaration import ModelDeclaration, Variable

__all__ = ["model_description_xml_fmi3", "build_description_xml", "time_value_reference",
           "event_indicator_names"]

#: FMI 3.0 capability flags shared by the Model Exchange and Co-Simulation interfaces
_CAPABILITIES = {"needsExecutionTool": "false", "canBeInstantiatedOnlyOncePerProcess": "false",
                 "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
                 "providesDirectionalDerivatives": "true",
                 "providesAdjointDerivatives": "true",
                 "providesPerElementDependencies": "false"}


def time_value_reference(decl: ModelDeclaration) -> int:
    """The value reference of the independent variable ``time`` in an FMI 3.0 FMU (one past
    the declared variables).

    Parameters
    ----------
    decl : spintether_fmu.declaration.ModelDeclaration
        The model's declaration.

    Returns
    -------
    int
        ``len(decl.variables)``.

    Examples
    --------
    >>> from spintether_fmu.registry import describe
    >>> decl = describe("TwoBarTether")
    >>> time_value_reference(decl) == len(decl.variables)
    True
    """
    return len(decl.variables)


def event_indicator_names(decl: ModelDeclaration) -> list[str]:
    """The names of the event-indicator variables of an FMI 3.0 FMU, whose value references
    are ``N_VARS + 1 + k`` (after ``time``).

    Parameters
    ----------
    decl : spintether_fmu.declaration.ModelDeclaration
        The model's declaration.

    Returns
    -------
    list of str
        ``event_indicator_1`` ... ``event_indicator_<n>``, one per declared event indicator.

    Examples
    --------
    >>> from spintether_fmu.registry import describe
    >>> event_indicator_names(describe("SpinningTetherOrbit"))
    ['event_indicator_1']
    """
    return [f"event_indicator_{k + 1}" for k in range(decl.n_event_indicators)]


def _fmt(x: float) -> str:
    return repr(float(x))


def _variable(parent: ET.Element, var: Variable) -> None:
    attrs = {"name": var.name, "valueReference": str(var.value_reference),
             "description": var.description, "causality": var.causality,
             "variability": var.variability}
    if var.initial is not None and var.causality != "input":
        attrs["initial"] = var.initial
    if var.type == "Integer":
        ET.SubElement(parent, "Int32", attrs)
        return
    attrs["unit"] = var.unit
    for key, value in (("min", var.min), ("max", var.max), ("nominal", var.nominal),
                       ("start", var.start)):
        if value is not None:
            attrs[key] = _fmt(value)
    ET.SubElement(parent, "Float64", attrs)


def model_description_xml_fmi3(decl: ModelDeclaration, token: str) -> bytes:
    """``modelDescription.xml`` (FMI 3.0) for Model Exchange and Co-Simulation.

    Parameters
    ----------
    decl : ModelDeclaration
    token : str
        The ``instantiationToken`` (the build's digest, as the FMI 2.0 GUID).

    Returns
    -------
    bytes
        The UTF-8 document.
    """
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": decl.name, "instantiationToken": token,
        "description": decl.description, "generationTool": GENERATOR,
        "variableNamingConvention": "structured"})
    ET.SubElement(root, "ModelExchange", dict(
        modelIdentifier=decl.name, **_CAPABILITIES, needsCompletedIntegratorStep="false"))
    ET.SubElement(root, "CoSimulation", dict(
        modelIdentifier=decl.name, **_CAPABILITIES,
        canHandleVariableCommunicationStepSize="true", maxOutputDerivativeOrder="0",
        hasEventMode="false", providesIntermediateUpdate="false",
        canReturnEarlyAfterIntermediateUpdate="false"))
    units = {v.unit for v in decl.variables if v.type == "Real"} | {decl.time_unit}
    root.append(_unit_definitions(units))
    cats = ET.SubElement(root, "LogCategories")
    for category in LOG_CATEGORIES:
        ET.SubElement(cats, "Category", name=category.name, description=category.text)
    keys = {"start": "startTime", "stop": "stopTime", "tolerance": "tolerance",
            "step": "stepSize"}
    exp = {keys[k]: x for k, x in decl.default_experiment.items() if k in keys}
    if exp:
        ET.SubElement(root, "DefaultExperiment", {k: _fmt(exp[k]) for k in keys.values()
                                                 if k in exp})
    variables = ET.SubElement(root, "ModelVariables")
    t_vr = time_value_reference(decl)
    ET.SubElement(variables, "Float64", {
        "name": "time", "valueReference": str(t_vr), "causality": "independent",
        "variability": "continuous", "unit": decl.time_unit,
        "description": f"The independent variable: {decl.time_description}"})
    vr_of = {v.name: v.value_reference for v in decl.variables}
    for var in decl.variables:
        _variable(variables, var)
        if var.derivative_of is not None:
            variables[-1].set("derivative", str(vr_of[var.derivative_of]))
    indicators = event_indicator_names(decl)
    for k, name in enumerate(indicators):
        ET.SubElement(variables, "Float64", {
            "name": name, "valueReference": str(t_vr + 1 + k), "causality": "local",
            "variability": "continuous", "initial": "calculated",
            "description": f"Event indicator {k + 1}: a state event where it changes sign"})

    structure = ET.SubElement(root, "ModelStructure")
    for var in decl.by_kind("output"):
        ET.SubElement(structure, "Output", valueReference=str(var.value_reference))
    for var in decl.derivatives:
        ET.SubElement(structure, "ContinuousStateDerivative",
                      valueReference=str(var.value_reference))
    for var in initial_unknowns(decl):
        ET.SubElement(structure, "InitialUnknown", valueReference=str(var.value_reference))
    for k in range(len(indicators)):
        ET.SubElement(structure, "EventIndicator", valueReference=str(t_vr + 1 + k))
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def build_description_xml(decl: ModelDeclaration, source_files: Sequence[str]) -> bytes:
    """The FMI 3.0 ``sources/buildDescription.xml``: how an importer compiles the shipped
    sources (C11, the C files of ``sources/``, the math library).

    Parameters
    ----------
    decl : spintether_fmu.declaration.ModelDeclaration
        The model's declaration (its name is the ``modelIdentifier``).
    source_files : sequence of str
        The C files of ``sources/``, by file name.

    Returns
    -------
    bytes
        The UTF-8 XML document, with its declaration.

    Examples
    --------
    >>> from spintether_fmu.registry import describe
    >>> xml = build_description_xml(describe("TwoBarTether"), ["model.c"])
    >>> b'<SourceFile name="model.c" />' in xml
    True
    """
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=decl.name)
    files = ET.SubElement(config, "SourceFileSet", language="C11")
    for name in source_files:
        ET.SubElement(files, "SourceFile", name=name)
    ET.SubElement(config, "Library", name="m")
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"
