"""Read a model's one declaration of its variables (``fmu_src/<model>/variables.toml``).

Everything generated for a model -- the C value-reference header, ``modelDescription.xml``,
the documentation's variable table, the Python variable descriptions -- is derived from the
:class:`ModelDeclaration` returned by :func:`read_declaration`, so C and XML cannot drift.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .units import per_time

__all__ = ["Variable", "ModelDeclaration", "DeclarationError", "read_declaration"]

# The tables of a declaration, in value-reference order, with the FMI attributes they imply.
_KINDS = {
    "parameter": dict(causality="parameter", variability="fixed", initial="exact"),
    "calculated_parameter": dict(causality="calculatedParameter", variability="fixed",
                                 initial="calculated"),
    "input": dict(causality="input", variability="continuous", initial=None),
    "state": dict(causality="local", variability="continuous", initial="exact"),
    "output": dict(causality="output", variability="continuous", initial="calculated"),
    "local": dict(causality="local", variability="continuous", initial="calculated"),
}
_KEYS = {"name", "start", "unit", "description", "nominal", "min", "max", "min_exclusive",
         "max_exclusive", "type", "initial"}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")

# Appended to every model: the settings of the Co-Simulation integrator.
_COMMON_PARAMETERS = [
    dict(name="cs_tolerance", start=1e-10, unit="1", min=1e-14, max=1e-2,
         description="Co-Simulation only: relative tolerance of the FMU-internal integrator "
                     "(local error per step <= cs_tolerance * (|x| + nominal))"),
    dict(name="cs_max_step", start=0.0, unit="1", min=0.0,
         description="Co-Simulation only: largest internal step in FMU time units "
                     "(0: no limit)"),
    dict(name="cs_fixed_step", start=0.0, unit="1", min=0.0,
         description="Co-Simulation only: > 0 makes each fmi2DoStep take equal internal "
                     "steps of at most this size (FMU time units) that divide the "
                     "communication step, with no error control (cs_tolerance and "
                     "cs_max_step unused): the result is then a smooth function of the "
                     "start state and the parameters, for finite-difference sensitivities; "
                     "0: adaptive steps"),
]

#: The Co-Simulation integrators, by the value of the ``cs_integrator`` parameter: DOPRI5
#: and GBS work for every model; "taylor" needs the model's generated Taylor coefficients.
CS_INTEGRATORS = {
    "dopri5": (0, "Dormand-Prince 5(4) with PI step-size control"),
    "gbs": (1, "Gragg-Bulirsch-Stoer extrapolation with order control"),
    "taylor": (2, "Taylor series of the model's generated coefficients, order from "
                  "cs_tolerance"),
    "splitting": (3, "symplectic 4th-order splitting into the model's exact free motion and "
                     "kicks, equal steps from cs_tolerance or cs_fixed_step"),
}

#: Appended to models integrated by extrapolation ("gbs" among their integrators).
_EXTRAPOLATION_PARAMETERS = [
    dict(name="cs_extrapolation_order", start=12.0, unit="1", min=2.0, max=18.0,
         description="Co-Simulation only, with cs_fixed_step > 0 and the GBS integrator: "
                     "order of the Gragg-Bulirsch-Stoer extrapolation (an even integer 2k: "
                     "k columns, 1 + k^2 right-hand-side evaluations per step)"),
]


def _integrator_parameter(names: list[str]) -> dict:
    """The ``cs_integrator`` parameter: the model's integrators by code, the first the
    default."""
    codes = [CS_INTEGRATORS[n][0] for n in names]
    listing = "; ".join(f"{CS_INTEGRATORS[n][0]} = {n} ({CS_INTEGRATORS[n][1]})"
                        for n in sorted(names, key=lambda n: CS_INTEGRATORS[n][0]))
    return dict(name="cs_integrator", start=float(codes[0]), unit="1", min=float(min(codes)),
                max=float(max(codes)),
                description=f"Co-Simulation only: the FMU-internal integrator, by code: "
                            f"{listing}. Default: {names[0]}")


class DeclarationError(ValueError):
    """A ``variables.toml`` that cannot describe a model; the message names file and entry."""


@dataclass(frozen=True)
class Variable:
    """One FMI scalar variable of a model."""

    name: str
    value_reference: int
    kind: str                 # parameter, calculated_parameter, input, state, derivative, output, local
    causality: str
    variability: str
    initial: str | None
    unit: str
    description: str
    type: str = "Real"        # Real or Integer
    start: float | None = None
    nominal: float | None = None
    min: float | None = None
    max: float | None = None
    min_exclusive: bool = False
    max_exclusive: bool = False
    derivative_of: str | None = None   # for der(x): the state x

    @property
    def c_name(self) -> str:
        """The identifier used in C: ``VR_<c_name>``."""
        if self.derivative_of is not None:
            return "der_" + self.derivative_of
        return self.name

    def range_text(self) -> str:
        """The allowed range in interval notation, e.g. ``(0, 1)``."""
        lo = "-inf" if self.min is None else f"{self.min:g}"
        hi = "inf" if self.max is None else f"{self.max:g}"
        left = "(" if self.min is None or self.min_exclusive else "["
        right = ")" if self.max is None or self.max_exclusive else "]"
        return f"{left}{lo}, {hi}{right}"


@dataclass
class ModelDeclaration:
    """A model as declared in its folder under ``fmu_src/``."""

    name: str
    folder: Path
    description: str
    time_description: str
    time_unit: str
    cs_integrator: str          # the default Co-Simulation integrator
    n_event_indicators: int
    default_experiment: dict[str, float]
    cs_integrators: list[str] = field(default_factory=list)   # all of them, default first
    test_stop_time: float | None = None
    test_parameters: dict[str, float] = field(default_factory=dict)
    variables: list[Variable] = field(default_factory=list)

    def by_kind(self, *kinds: str) -> list[Variable]:
        return [v for v in self.variables if v.kind in kinds]

    @property
    def states(self) -> list[Variable]:
        return self.by_kind("state")

    @property
    def derivatives(self) -> list[Variable]:
        return self.by_kind("derivative")

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"{self.name} has no variable {name!r}; its variables are "
                       f"{', '.join(v.name for v in self.variables)}")


def _number(entry: dict, key: str, where: str) -> float | None:
    value = entry.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DeclarationError(f"{where}: {key} = {value!r} is not a number")
    if not math.isfinite(value):
        raise DeclarationError(f"{where}: {key} = {value!r} is not finite")
    return float(value)


def _make(kind: str, entry: dict, vr: int, where: str) -> Variable:
    unknown = set(entry) - _KEYS
    if unknown:
        raise DeclarationError(f"{where}: unknown keys {sorted(unknown)}")
    name = entry.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise DeclarationError(f"{where}: name {name!r} is not a C identifier")
    for key in ("unit", "description"):
        if not isinstance(entry.get(key), str) or not entry[key]:
            raise DeclarationError(f"{where} ({name}): '{key}' is required")
    attrs = dict(_KINDS[kind])
    vtype = entry.get("type", "Real")
    if vtype not in ("Real", "Integer"):
        raise DeclarationError(f"{where} ({name}): type must be Real or Integer")
    if vtype == "Integer" and kind != "output":
        raise DeclarationError(f"{where} ({name}): only outputs may be Integer")
    if vtype == "Integer":
        attrs["variability"] = "discrete"
    if "initial" in entry:
        if kind != "state" or entry["initial"] not in ("exact", "calculated"):
            raise DeclarationError(f"{where} ({name}): 'initial' is for states, "
                                   "'exact' or 'calculated'")
        attrs["initial"] = entry["initial"]
    start = _number(entry, "start", where)
    needs_start = kind in ("parameter", "input") or (kind == "state"
                                                     and attrs["initial"] == "exact")
    if needs_start and start is None:
        raise DeclarationError(f"{where} ({name}): a start value is required")
    if not needs_start and start is not None:
        raise DeclarationError(f"{where} ({name}): a {kind} with initial="
                               f"{attrs['initial']} takes no start value")
    nominal = _number(entry, "nominal", where)
    if kind == "state" and nominal is None:
        raise DeclarationError(f"{where} ({name}): every state needs a nominal")
    if nominal is not None and not nominal > 0:
        raise DeclarationError(f"{where} ({name}): nominal must be > 0")
    lo, hi = _number(entry, "min", where), _number(entry, "max", where)
    if lo is not None and hi is not None and lo > hi:
        raise DeclarationError(f"{where} ({name}): min > max")
    var = Variable(name=name, value_reference=vr, kind=kind, unit=entry["unit"],
                   description=entry["description"], type=vtype, start=start,
                   nominal=nominal, min=lo, max=hi,
                   min_exclusive=bool(entry.get("min_exclusive", False)),
                   max_exclusive=bool(entry.get("max_exclusive", False)), **attrs)
    if start is not None and not _in_range(var, start):
        raise DeclarationError(f"{where} ({name}): start {start:g} outside {var.range_text()}")
    return var


def _in_range(var: Variable, value: float) -> bool:
    if var.min is not None and (value < var.min or (var.min_exclusive and value == var.min)):
        return False
    if var.max is not None and (value > var.max or (var.max_exclusive and value == var.max)):
        return False
    return True


def read_declaration(folder: str | Path) -> ModelDeclaration:
    """Read and check ``variables.toml`` in a model folder.

    Parameters
    ----------
    folder : path
        A folder under ``fmu_src/`` holding ``variables.toml`` and ``model.c``.

    Returns
    -------
    ModelDeclaration
        Variables with value references assigned in declaration order, a ``der(x)``
        local for each state, and the common Co-Simulation parameters appended.
    """
    folder = Path(folder)
    path = folder / "variables.toml"
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DeclarationError(f"{path}: {exc}") from exc
    model = data.get("model")
    if not isinstance(model, dict) or "name" not in model:
        raise DeclarationError(f"{path}: a [model] table with a name is required")
    unknown = set(data) - set(_KINDS) - {"model"}
    if unknown:
        raise DeclarationError(f"{path}: unknown tables {sorted(unknown)}")
    experiment = dict(model.get("default_experiment", {}))
    decl = ModelDeclaration(
        name=model["name"], folder=folder, description=model.get("description", ""),
        time_description=model.get("time", "time"),
        time_unit=model.get("time_unit", "1"),
        cs_integrator=model.get("cs_integrator", "dopri5"),
        n_event_indicators=int(model.get("event_indicators", 0)),
        default_experiment=experiment,
        test_stop_time=model.get("test_stop_time"),
        test_parameters=dict(model.get("test_parameters", {})))
    available = list(model.get("cs_integrators", ["dopri5", "gbs"]))
    unknown = sorted(set(available + [decl.cs_integrator]) - set(CS_INTEGRATORS))
    if unknown:
        raise DeclarationError(f"{path}: unknown integrators {unknown}; the integrators are "
                               f"{sorted(CS_INTEGRATORS)}")
    decl.cs_integrators = [decl.cs_integrator] + [n for n in available
                                                  if n != decl.cs_integrator]

    entries: dict[str, list[dict]] = {k: list(data.get(k, [])) for k in _KINDS}
    entries["parameter"] += _COMMON_PARAMETERS + [_integrator_parameter(decl.cs_integrators)]
    if "gbs" in decl.cs_integrators:
        entries["parameter"] += _EXTRAPOLATION_PARAMETERS
    vr = 0
    variables: list[Variable] = []
    for kind in ("parameter", "calculated_parameter", "input", "state"):
        for k, entry in enumerate(entries[kind]):
            variables.append(_make(kind, entry, vr, f"{path}: [[{kind}]] #{k + 1}"))
            vr += 1
    for state in [v for v in variables if v.kind == "state"]:
        variables.append(Variable(
            name=f"der({state.name})", value_reference=vr, kind="derivative",
            causality="local", variability="continuous", initial="calculated",
            unit=per_time(state.unit, decl.time_unit),
            description=f"Derivative of {state.name} with respect to FMU time",
            derivative_of=state.name))
        vr += 1
    for kind in ("output", "local"):
        for k, entry in enumerate(entries[kind]):
            variables.append(_make(kind, entry, vr, f"{path}: [[{kind}]] #{k + 1}"))
            vr += 1
    names = [v.name for v in variables]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise DeclarationError(f"{path}: duplicate variable names {duplicates}")
    decl.variables = variables
    return decl
