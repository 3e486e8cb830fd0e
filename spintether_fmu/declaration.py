"""Read a model's one declaration of its variables (``fmu_src/<model>/variables.toml``).

Everything generated for a model -- the C value-reference header, ``modelDescription.xml``,
the documentation's variable table, the Python variable descriptions -- is derived from the
:class:`ModelDeclaration` returned by :func:`read_declaration`, so C and XML cannot drift.

Variables that several models share are declared once, in the ``variables.toml`` fragment
of a shared module ``fmu_src/shared/<module>/``, which a model takes in with
``include = ["<module>"]`` in its ``[model]`` table; physical constants are declared once,
in ``fmu_src/common/constants.toml``, and a declaration refers to them by name.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .constants import Constant, ConstantsError, read_constants, substitute
from .units import per_time

__all__ = ["Variable", "ModelDeclaration", "DeclarationError", "DependencyPoint",
           "read_declaration", "SHARED_DIR"]

#: the folder of the shared modules, relative to the FMU sources' root (``fmu_src/``)
SHARED_DIR = "shared"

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
         "max_exclusive", "multiple_of", "type", "initial"}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_MODEL_KEYS = {"name", "description", "time", "time_unit", "cs_integrator", "cs_integrators",
               "event_indicators", "default_experiment", "test_stop_time", "test_parameters",
               "include"}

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
#: and GBS work for every model; "taylor" needs the model's generated Taylor coefficients,
#: "splitting" the model's exact sub-flows.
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
         multiple_of=2.0,
         description="Co-Simulation only, with cs_fixed_step > 0 and the GBS integrator: "
                     "order of the Gragg-Bulirsch-Stoer extrapolation (an even integer 2k: "
                     "k columns, 1 + k^2 right-hand-side evaluations per step)"),
]


def _integrator_parameter(names: list[str]) -> dict:
    """The ``cs_integrator`` parameter: the model's integrators by code (an integer; the
    FMI layer also refuses the codes the model does not have), the first the default."""
    codes = [CS_INTEGRATORS[n][0] for n in names]
    listing = "; ".join(f"{CS_INTEGRATORS[n][0]} = {n} ({CS_INTEGRATORS[n][1]})"
                        for n in sorted(names, key=lambda n: CS_INTEGRATORS[n][0]))
    return dict(name="cs_integrator", start=float(codes[0]), unit="1", min=float(min(codes)),
                max=float(max(codes)), multiple_of=1.0,
                description=f"Co-Simulation only: the FMU-internal integrator, by code: "
                            f"{listing}. Default: {names[0]}")


#: where the Co-Simulation settings come from, in error messages
GENERATOR_PARAMETERS = "spintether_fmu.declaration (Co-Simulation settings)"


class DeclarationError(ValueError):
    """A ``variables.toml`` that cannot describe a model; the message names file and entry."""


@dataclass(frozen=True)
class Variable:
    """One FMI scalar variable of a model, as declared in ``variables.toml``.

    Examples
    --------
    >>> from spintether_fmu.registry import describe
    >>> var = describe("TwoBarTether").variable("der(theta1)")
    >>> var.kind, var.causality, var.derivative_of
    ('derivative', 'local', 'theta1')
    """

    #: the FMI name (a C identifier; ``der(x)`` for the derivative of state ``x``)
    name: str
    #: the FMI value reference (numbered in declaration order, from 0)
    value_reference: int
    #: the declaration table: parameter, calculated_parameter, input, state, derivative,
    #: output or local
    kind: str
    #: the FMI causality: parameter, calculatedParameter, input, output or local
    causality: str
    #: the FMI variability: fixed, continuous, or discrete (Integer outputs)
    variability: str
    #: the FMI ``initial`` attribute (exact, approx, calculated), None for inputs
    initial: str | None
    #: the unit, in the FMI unit syntax of :mod:`spintether_fmu.units` (``"1"``: none)
    unit: str
    #: what the variable is, with its physics (constants' ``${NAME}`` substituted)
    description: str
    #: the FMI type: Real or Integer (only outputs may be Integer)
    type: str = "Real"
    #: the start value, in ``unit`` (parameters, inputs and exact states have one)
    start: float | None = None
    #: the nominal magnitude, in ``unit`` (every state has one; error scaling)
    nominal: float | None = None
    #: the lower bound of the allowed range, in ``unit`` (None: unbounded)
    min: float | None = None
    #: the upper bound of the allowed range, in ``unit`` (None: unbounded)
    max: float | None = None
    #: whether ``min`` itself is outside the range
    min_exclusive: bool = False
    #: whether ``max`` itself is outside the range
    max_exclusive: bool = False
    #: a parameter's value must be an integer multiple of this (e.g. 1.0: a whole number)
    multiple_of: float | None = None
    #: for ``der(x)``: the state ``x``
    derivative_of: str | None = None

    @property
    def c_name(self) -> str:
        """The identifier used in C: ``VR_<c_name>``."""
        if self.derivative_of is not None:
            return "der_" + self.derivative_of
        return self.name

    def range_text(self) -> str:
        """The allowed range in interval notation, e.g. ``(0, 1]``.

        Returns
        -------
        str
            ``[min, max]`` with round brackets on an exclusive or missing bound (``-inf``,
            ``inf``), the bounds in ``%g`` format.

        Examples
        --------
        >>> Variable("mass_ratio", 0, "parameter", "parameter", "fixed", "exact", "1", "m",
        ...          min=0.0, min_exclusive=True).range_text()
        '(0, inf)'
        """
        lo = "-inf" if self.min is None else f"{self.min:g}"
        hi = "inf" if self.max is None else f"{self.max:g}"
        left = "(" if self.min is None or self.min_exclusive else "["
        right = ")" if self.max is None or self.max_exclusive else "]"
        return f"{left}{lo}, {hi}{right}"


@dataclass(frozen=True)
class DependencyPoint:
    """A point at which the build evaluates the model's dependencies (``[[dependency_point]]``
    of variables.toml): the start point with ``parameters`` set before initialization, in
    a branch region of the model that the default start point does not reach.

    Parameters
    ----------
    why : str
        The region the point reaches, as the declaration says it (for error messages).
    parameters : dict of str to float
        Values set before initialization (parameters, inputs, exact states), in their
        declared units.
    """

    why: str
    parameters: dict[str, float]


@dataclass
class ModelDeclaration:
    """A model as declared in its folder under ``fmu_src/`` (:func:`read_declaration`).

    Examples
    --------
    >>> from spintether_fmu.registry import describe
    >>> decl = describe("TwoBarTether")
    >>> decl.cs_integrator, [v.name for v in decl.states][:2]
    ('gbs', ['theta1', 'phi1'])
    """

    #: the FMI ``modelIdentifier`` (``[model] name``)
    name: str
    #: the model's source folder
    folder: Path
    #: what the model is, the ``description`` of modelDescription.xml
    description: str
    #: what the FMU's independent variable is (e.g. a dimensionless orbital time)
    time_description: str
    #: the unit of the FMU's time (``"1"`` when dimensionless)
    time_unit: str
    #: the default Co-Simulation integrator (a name of :data:`CS_INTEGRATORS`)
    cs_integrator: str
    #: the number of event indicators (zero-crossing functions) of Model Exchange
    n_event_indicators: int
    #: the ``DefaultExperiment`` (``start``, ``stop``, ``tolerance``, ``step``), in FMU time
    default_experiment: dict[str, float]
    #: the Co-Simulation integrators the FMU has, the default first
    cs_integrators: list[str] = field(default_factory=list)
    #: the generic tests of every FMU stop at it if it is before the DefaultExperiment's
    #: stop, in FMU time (None: they run to that stop)
    test_stop_time: float | None = None
    #: parameter values the generic tests set, by name, in declared units
    test_parameters: dict[str, float] = field(default_factory=dict)
    #: every variable, in value-reference order
    variables: list[Variable] = field(default_factory=list)
    #: the folder holding ``common/`` and ``shared/`` (``fmu_src/``)
    src_root: Path | None = None
    #: the shared modules the model includes (folders under ``fmu_src/shared/``)
    shared: list[Path] = field(default_factory=list)
    #: every file the declaration was read from: variables.toml, the included fragments,
    #: constants.toml
    files: list[Path] = field(default_factory=list)
    #: the physical constants of ``common/constants.toml``, by name
    constants: dict[str, Constant] = field(default_factory=dict)
    #: where the dependency analysis evaluates the model, besides the start point
    dependency_points: list[DependencyPoint] = field(default_factory=list)

    def by_kind(self, *kinds: str) -> list[Variable]:
        """The variables of the given declaration tables, in value-reference order.

        Parameters
        ----------
        *kinds : str
            Kinds of :attr:`Variable.kind` (parameter, calculated_parameter, input, state,
            derivative, output, local).

        Returns
        -------
        list of Variable
            The variables whose kind is one of ``kinds`` (empty for an unknown kind).

        Examples
        --------
        >>> from spintether_fmu.registry import describe
        >>> [v.name for v in describe("TwoBarTether").by_kind("input")]
        ['eps1', 'eps2']
        """
        return [v for v in self.variables if v.kind in kinds]

    @property
    def states(self) -> list[Variable]:
        """The continuous states, in value-reference order (``by_kind("state")``)."""
        return self.by_kind("state")

    @property
    def derivatives(self) -> list[Variable]:
        """The ``der(x)`` variables, one per state in the states' order (``by_kind("derivative")``)."""
        return self.by_kind("derivative")

    def variable(self, name: str) -> Variable:
        """The variable named ``name``.

        Parameters
        ----------
        name : str
            An FMI variable name, e.g. ``"theta1"`` or ``"der(theta1)"``.

        Returns
        -------
        Variable
            The declared variable.

        Raises
        ------
        KeyError
            The model has no variable of that name (the message lists its variables).

        Examples
        --------
        >>> from spintether_fmu.registry import describe
        >>> describe("TwoBarTether").variable("theta1").kind
        'state'
        """
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"{self.name} has no variable {name!r}; its variables are "
                       f"{', '.join(v.name for v in self.variables)}")


def _number(entry: dict, key: str, where: str,
            constants: dict[str, Constant]) -> float | None:
    value = entry.get(key)
    if value is None:
        return None
    if isinstance(value, str):          # the name of a constant of constants.toml
        if value not in constants:
            raise DeclarationError(f"{where}: {key} = {value!r} is neither a number nor a "
                                   f"constant (known: {', '.join(sorted(constants))})")
        return constants[value].value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DeclarationError(f"{where}: {key} = {value!r} is not a number")
    if not math.isfinite(value):
        raise DeclarationError(f"{where}: {key} = {value!r} is not finite")
    return float(value)


def _make(kind: str, entry: dict, vr: int, where: str,
          constants: dict[str, Constant]) -> Variable:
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
    start = _number(entry, "start", where, constants)
    needs_start = kind in ("parameter", "input") or (kind == "state"
                                                     and attrs["initial"] == "exact")
    if needs_start and start is None:
        raise DeclarationError(f"{where} ({name}): a start value is required")
    if not needs_start and start is not None:
        raise DeclarationError(f"{where} ({name}): a {kind} with initial="
                               f"{attrs['initial']} takes no start value")
    nominal = _number(entry, "nominal", where, constants)
    if kind == "state" and nominal is None:
        raise DeclarationError(f"{where} ({name}): every state needs a nominal")
    if nominal is not None and not nominal > 0:
        raise DeclarationError(f"{where} ({name}): nominal must be > 0")
    lo, hi = _number(entry, "min", where, constants), _number(entry, "max", where, constants)
    if lo is not None and hi is not None and lo > hi:
        raise DeclarationError(f"{where} ({name}): min > max")
    multiple = _number(entry, "multiple_of", where, constants)
    if multiple is not None and not (multiple > 0 and kind == "parameter"):
        raise DeclarationError(f"{where} ({name}): multiple_of must be > 0, for a parameter")
    try:
        description = substitute(entry["description"], constants, f"{where} ({name})")
    except ConstantsError as exc:
        raise DeclarationError(str(exc)) from exc
    var = Variable(name=name, value_reference=vr, kind=kind, unit=entry["unit"],
                   description=description, type=vtype, start=start,
                   nominal=nominal, min=lo, max=hi,
                   min_exclusive=bool(entry.get("min_exclusive", False)),
                   max_exclusive=bool(entry.get("max_exclusive", False)),
                   multiple_of=multiple, **attrs)
    if start is not None and not _in_range(var, start):
        raise DeclarationError(f"{where} ({name}): start {start:g} outside {var.range_text()}")
    return var


def _in_range(var: Variable, value: float) -> bool:
    if var.min is not None and (value < var.min or (var.min_exclusive and value == var.min)):
        return False
    if var.max is not None and (value > var.max or (var.max_exclusive and value == var.max)):
        return False
    return var.multiple_of is None or math.fmod(value, var.multiple_of) == 0.0


def _source_root(folder: Path, src_root: str | Path | None) -> Path:
    if src_root is not None:
        return Path(src_root)
    if (folder.parent / "common").is_dir():
        return folder.parent
    from .registry import source_root     # a model outside fmu_src/ (e.g. a test model)

    return source_root()


def _load(path: Path) -> dict:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise DeclarationError(f"{path}: {exc}") from exc


def _included(path: Path, model: dict, src_root: Path) -> list[Path]:
    """The folders of the shared modules named by ``include``."""
    names = model.get("include", [])
    if not isinstance(names, list) or not all(isinstance(n, str) and _NAME.match(n)
                                              for n in names):
        raise DeclarationError(f"{path}: include must be a list of module names (folders "
                               f"of {SHARED_DIR}/)")
    if len(set(names)) != len(names):
        raise DeclarationError(f"{path}: include names a module twice")
    folders = []
    for name in names:
        module = src_root / SHARED_DIR / name
        if not module.is_dir():
            known = sorted(p.name for p in (src_root / SHARED_DIR).glob("*") if p.is_dir())
            raise DeclarationError(f"{path}: include {name!r}: there is no {SHARED_DIR}/"
                                   f"{name}/ (shared modules: {', '.join(known) or 'none'})")
        folders.append(module)
    return folders


def read_declaration(folder: str | Path, src_root: str | Path | None = None
                     ) -> ModelDeclaration:
    """Read and check ``variables.toml`` in a model folder.

    Parameters
    ----------
    folder : path
        A folder holding ``variables.toml`` and ``model.c`` (under ``fmu_src/``, or
        elsewhere with ``src_root``).
    src_root : path, optional
        The folder holding ``common/`` and ``shared/`` (default: the parent of ``folder``
        if it has ``common/``, else the installed sources).

    Returns
    -------
    ModelDeclaration
        Variables with value references assigned in declaration order, a ``der(x)``
        local for each state, and the common Co-Simulation parameters appended.

    Notes
    -----
    Value references are numbered table by table (parameters, calculated parameters,
    inputs, states, derivatives, outputs, locals); within a table, the entries of the
    included fragments come first, in the order of ``include`` and each in file order, then
    the model's own entries in file order, then (parameters) the Co-Simulation settings.
    """
    folder = Path(folder)
    src_root = _source_root(folder, src_root)
    try:
        constants = read_constants(src_root)
    except (ConstantsError, OSError) as exc:
        raise DeclarationError(str(exc)) from exc
    path = folder / "variables.toml"
    data = _load(path)
    model = data.get("model")
    if not isinstance(model, dict) or "name" not in model:
        raise DeclarationError(f"{path}: a [model] table with a name is required")
    unknown = set(data) - set(_KINDS) - {"model", "dependency_point"}
    if unknown:
        raise DeclarationError(f"{path}: unknown tables {sorted(unknown)}")
    unknown = set(model) - _MODEL_KEYS
    if unknown:
        raise DeclarationError(f"{path}: unknown keys of [model] {sorted(unknown)}")
    experiment = dict(model.get("default_experiment", {}))
    decl = ModelDeclaration(
        name=model["name"], folder=folder, description=model.get("description", ""),
        time_description=model.get("time", "time"),
        time_unit=model.get("time_unit", "1"),
        cs_integrator=model.get("cs_integrator", "dopri5"),
        n_event_indicators=int(model.get("event_indicators", 0)),
        default_experiment=experiment,
        test_stop_time=model.get("test_stop_time"),
        test_parameters=dict(model.get("test_parameters", {})),
        src_root=src_root, shared=_included(path, model, src_root), constants=constants)
    available = list(model.get("cs_integrators", ["dopri5", "gbs"]))
    unknown = sorted(set(available + [decl.cs_integrator]) - set(CS_INTEGRATORS))
    if unknown:
        raise DeclarationError(f"{path}: unknown integrators {unknown}; the integrators are "
                               f"{sorted(CS_INTEGRATORS)}")
    decl.cs_integrators = [decl.cs_integrator] + [n for n in available
                                                  if n != decl.cs_integrator]

    # (file, its tables): the included fragments, then the model's own declaration
    sources: list[tuple[Path, dict]] = []
    for module in decl.shared:
        fragment = module / "variables.toml"
        if not fragment.is_file():
            continue
        fragment_data = _load(fragment)
        unknown = set(fragment_data) - set(_KINDS)
        if unknown:
            raise DeclarationError(f"{fragment}: a shared fragment holds only variable "
                                   f"tables; unknown tables {sorted(unknown)}")
        sources.append((fragment, fragment_data))
    sources.append((path, data))
    decl.files = [p for p, _ in sources] + [src_root / "common" / "constants.toml"]

    entries: dict[str, list[tuple[dict, str]]] = {k: [] for k in _KINDS}
    for source, tables in sources:
        for kind in _KINDS:
            entries[kind] += [(e, f"{source}: [[{kind}]] #{k + 1}")
                              for k, e in enumerate(tables.get(kind, []))]
    settings = _COMMON_PARAMETERS + [_integrator_parameter(decl.cs_integrators)]
    if "gbs" in decl.cs_integrators:
        settings += _EXTRAPOLATION_PARAMETERS
    entries["parameter"] += [(e, f"{GENERATOR_PARAMETERS}: {e['name']}") for e in settings]
    vr = 0
    variables: list[Variable] = []
    for kind in ("parameter", "calculated_parameter", "input", "state"):
        for entry, where in entries[kind]:
            variables.append(_make(kind, entry, vr, where, constants))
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
        for entry, where in entries[kind]:
            variables.append(_make(kind, entry, vr, where, constants))
            vr += 1
    names = [v.name for v in variables]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise DeclarationError(f"{path}: duplicate variable names {duplicates} (declared "
                               "in the model and in an included fragment?)")
    decl.variables = variables
    decl.dependency_points = _dependency_points(path, data.get("dependency_point", []), decl)
    return decl


def _dependency_points(path: Path, entries: list, decl: ModelDeclaration
                       ) -> list[DependencyPoint]:
    """``[[dependency_point]]`` tables: ``why`` (the branch region the point reaches) and
    ``parameters`` (values set before initialization: parameters, inputs, exact states)."""
    points = []
    settable = {v.name: v for v in decl.variables if v.kind in ("parameter", "input")
                or (v.kind == "state" and v.initial == "exact")}
    for k, entry in enumerate(entries):
        where = f"{path}: [[dependency_point]] #{k + 1}"
        if not isinstance(entry, dict) or set(entry) - {"why", "parameters"} or \
                not isinstance(entry.get("why"), str) or not entry["why"]:
            raise DeclarationError(f"{where}: needs 'why' (text) and optional 'parameters'")
        values = entry.get("parameters", {})
        if not isinstance(values, dict):
            raise DeclarationError(f"{where}: parameters must be a table name = value")
        checked = {}
        for name, value in values.items():
            if name not in settable:
                raise DeclarationError(f"{where}: {name!r} is not a parameter, input or "
                                       "state with a start value of the model")
            x = _number(values, name, where, decl.constants)
            if not _in_range(settable[name], x):
                raise DeclarationError(f"{where}: {name} = {x:g} outside "
                                       f"{settable[name].range_text()}")
            checked[name] = x
        points.append(DependencyPoint(entry["why"], checked))
    return points
