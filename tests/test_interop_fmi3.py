"""FMI 3.0 FMUs from the same declarations and model code as the FMI 2.0 ones (issue 16):
valid against the FMI 3.0 schema and FMPy's checks, the same numbers in Model Exchange and
Co-Simulation, and the FMI 3.0 state machine and semantics where they differ from 2.0."""

from __future__ import annotations

import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from interop_cases import ALL_FMUS, fmu_of, start_values
from fmu_cases import declaration, horizon

pytestmark = pytest.mark.parametrize("case", ALL_FMUS)


def _schema(name: str):
    from pathlib import Path

    from lxml import etree

    path = Path(fmpy.__file__).parent / "schema" / "fmi3" / name
    return etree.XMLSchema(etree.parse(str(path)))


@pytest.mark.long
def test_fmi3_fmu_is_valid(case):
    """fmpy's validate_fmu (the FMI 3.0 XML schema shipped with FMPy, variable names, the
    ModelStructure, start values, causality/variability, units) reports no problem;
    sources/buildDescription.xml is valid against fmi3BuildDescription.xsd and names every
    shipped C file; the binary is under binaries/x86_64-linux/."""
    from lxml import etree

    fmu = fmu_of(case, 3)
    assert validate_fmu(str(fmu)) == []
    with zipfile.ZipFile(fmu) as zf:
        build = etree.fromstring(zf.read("sources/buildDescription.xml"))
        shipped = sorted(n[len("sources/"):] for n in zf.namelist()
                         if n.startswith("sources/") and n.endswith(".c"))
        names = zf.namelist()
    _schema("fmi3BuildDescription.xsd").assertValid(build)
    assert sorted(f.get("name") for f in build.iter("SourceFile")) == shipped
    assert "fmi3_layer.c" in shipped and "fmi2_layer.c" not in shipped
    md = fmpy.read_model_description(str(fmu))
    assert f"binaries/x86_64-linux/{md.modelExchange.modelIdentifier}.so" in names
    assert md.fmiVersion == "3.0" and md.instantiationToken == md.guid


@pytest.mark.long
@pytest.mark.parametrize("interface", ["ModelExchange", "CoSimulation"])
def test_fmi3_and_fmi2_agree_to_1e12(case, interface):
    """fmpy.simulate_fmu of the FMI 3.0 and the FMI 2.0 FMU at equal settings (test
    horizon and parameters, 100 output points (within FMPy's 500 CVode steps per output
    interval); ME: CVode at rtol 1e-10; CS: the experiment's
    tolerance) agree on every state and Real output to 1e-12 of (|value| + 1)."""
    decl = declaration(case)
    start, stop = horizon(case)
    names = [v.name for v in decl.by_kind("state", "output") if v.type == "Real"]
    kwargs = dict(fmi_type=interface, start_time=start, stop_time=stop,
                  output_interval=(stop - start) / 100, start_values=decl.test_parameters,
                  output=names)
    if interface == "ModelExchange":
        kwargs.update(relative_tolerance=1e-10, record_events=False)
    r2 = fmpy.simulate_fmu(str(fmu_of(case, 2)), **kwargs)
    r3 = fmpy.simulate_fmu(str(fmu_of(case, 3)), **kwargs)
    np.testing.assert_array_equal(r2["time"], r3["time"])
    for name in names:
        np.testing.assert_allclose(r3[name], r2[name], rtol=0,
                                   atol=1e-12 * (np.max(np.abs(r2[name])) + 1), err_msg=name)


# -- the FMI 3.0 layer: what it does differently from FMI 2.0 ------------------------------

class _Fmi3:
    """An FMI 3.0 instance through FMPy's classes, keeping the FMU's log messages."""

    def __init__(self, case: str, interface: str = "CoSimulation"):
        from fmpy.fmi3 import FMU3Model, FMU3Slave

        self.md = fmpy.read_model_description(str(fmu_of(case, 3)))
        cls = FMU3Slave if interface == "CoSimulation" else FMU3Model
        self.fmu = cls(guid=self.md.guid, unzipDirectory=fmpy.extract(str(fmu_of(case, 3))),
                       modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="t")
        self.messages: list[str] = []
        self.fmu.instantiate(logMessage=self._log)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}

    def _log(self, env, status, category, message):
        self.messages.append(message.decode())

    def status_of(self, call, *args) -> int:
        try:
            call(*args)
        except FMICallException as exc:
            return exc.status
        return 0

    def initialize(self, **parameters):
        self.fmu.enterInitializationMode(startTime=0.0)
        for name, value in parameters.items():
            self.fmu.setFloat64([self.vr[name]], [value])
        self.fmu.exitInitializationMode()

    def get(self, *names):
        return self.fmu.getFloat64([self.vr[n] for n in names])


def test_fmi3_state_machine_refuses_with_the_reason(case):
    """The FMI 3.0 table of the shared guard: fmi3GetFloat64 before initialization, a
    Co-Simulation function on a Model Exchange instance and a call after an error are
    refused with fmi3Error and a message naming the function and the state; an error leaves
    the instance in Terminated (section 2.3.1: getters and fmi3Reset allowed), and
    fmi3Reset brings it back to Instantiated."""
    me = _Fmi3(case, "ModelExchange")
    assert me.status_of(me.fmu.getFloat64, [0]) == 3
    assert me.messages[-1] == "fmi3GetFloat64: not allowed in state Instantiated"
    me.fmu.reset()
    me.initialize()
    assert me.status_of(me.fmu.fmi3DoStep, me.fmu.component, 0.0, 0.1, True, None, None,
                        None, None) == 3
    assert me.messages[-1] == ("fmi3DoStep: not allowed in state EventMode (a Co-Simulation "
                               "function; this is a Model Exchange instance)")
    assert me.status_of(me.fmu.enterInitializationMode) == 3     # now in Terminated
    assert me.status_of(me.fmu.enterContinuousTimeMode) == 3
    assert me.messages[-1] == "fmi3EnterContinuousTimeMode: not allowed in state Terminated"
    me.get(declaration(case).states[0].name)                       # getters still answer
    me.fmu.reset()
    me.initialize()
    me.fmu.enterContinuousTimeMode()
    me.fmu.freeInstance()


def test_fmi3_time_and_event_indicators_are_variables(case):
    """FMI 3.0 needs exactly one independent variable: `time` (value reference N_VARS, the
    model's time unit) reads the instance's time and cannot be set; the event indicators
    are the Float64 variables event_indicator_k, equal to fmi3GetEventIndicators."""
    import ctypes

    decl = declaration(case)
    independent = [v for v in fmpy.read_model_description(str(fmu_of(case, 3))).modelVariables
                   if v.causality == "independent"]
    assert [(v.name, v.valueReference, v.unit) for v in independent] == [
        ("time", len(decl.variables), decl.time_unit)]
    me = _Fmi3(case, "ModelExchange")
    me.initialize(**decl.test_parameters)
    me.fmu.enterContinuousTimeMode()
    me.fmu.setTime(0.25)
    assert me.get("time") == [0.25]
    assert me.status_of(me.fmu.setFloat64, [me.vr["time"]], [1.0]) == 3
    assert "time is the independent variable" in me.messages[-1]
    n = decl.n_event_indicators
    assert [v.name for v in me.md.modelVariables if v.name.startswith("event_indicator")] == [
        f"event_indicator_{k + 1}" for k in range(n)]
    if n:
        me.fmu.reset()
        me.initialize(**decl.test_parameters)
        z = (ctypes.c_double * n)()
        me.fmu.getEventIndicators(z, n)
        assert me.get(*[f"event_indicator_{k + 1}" for k in range(n)]) == list(z)
    me.fmu.freeInstance()


def test_fmi3_adjoint_is_the_transposed_directional_derivative(case):
    """fmi3GetAdjointDerivative(seed w) = w^T J with J the Jacobian of the derivatives and
    Real outputs by the states and inputs that fmi3GetDirectionalDerivative gives column by
    column (both exact by complex step: equal to rounding, 1e-12 of |w| |J|)."""
    decl = declaration(case)
    unknowns = [v.value_reference for v in decl.by_kind("derivative", "output")
                if v.type == "Real"]
    knowns = [v.value_reference for v in decl.by_kind("state", "input")]
    cs = _Fmi3(case)
    cs.initialize(**decl.test_parameters)
    jac = np.array([cs.fmu.getDirectionalDerivative(unknowns, [k], [1.0]) for k in knowns]).T
    w = np.random.default_rng(3).normal(size=len(unknowns))
    adjoint = np.array(cs.fmu.getAdjointDerivative(unknowns, knowns, list(w),
                                                   nSensitivity=len(knowns)))
    np.testing.assert_allclose(adjoint, w @ jac, rtol=0,
                               atol=1e-12 * np.linalg.norm(w) * (np.abs(jac).max() + 1))
    cs.fmu.freeInstance()


def test_fmi3_fmu_state_and_serialized_state_continue_bit_identically(case):
    """Co-Simulation: an FMU state taken after one step and set back, or serialized and
    deserialized into a fresh instance, continues two more steps to the same bits as the
    uninterrupted run."""
    decl = declaration(case)
    _, stop = horizon(case)
    h = stop / 8
    names = [s.name for s in decl.states]
    a = _Fmi3(case)
    a.initialize(**decl.test_parameters)
    a.fmu.doStep(0.0, h)
    state = a.fmu.getFMUState()
    blob = a.fmu.serializeFMUState(state)
    a.fmu.doStep(h, h)
    a.fmu.doStep(2 * h, h)
    straight = a.get(*names)
    a.fmu.setFMUState(state)
    a.fmu.doStep(h, h)
    a.fmu.doStep(2 * h, h)
    assert a.get(*names) == straight
    b = _Fmi3(case)
    b.initialize(**decl.test_parameters)
    b.fmu.setFMUState(b.fmu.deserializeFMUState(blob))
    b.fmu.doStep(h, h)
    b.fmu.doStep(2 * h, h)
    assert b.get(*names) == straight
    a.fmu.freeFMUState(state)
    a.fmu.freeInstance()
    b.fmu.freeInstance()


def test_fmi3_tolerance_of_the_experiment_drives_co_simulation(case):
    """fmi3EnterInitializationMode's tolerance is the Co-Simulation integrator's unless
    cs_tolerance is set; the FMU logs the integrator, the tolerance and where it came from
    (logIntegrator), and the two tolerances give different results."""
    decl = declaration(case)
    _, stop = horizon(case)
    names = [s.name for s in decl.states]
    moved = {k: v for k, v in start_values(case).items() if k != "cs_tolerance"}
    finals = {}
    for label, tolerance, explicit in [("experiment", 1e-4, None), ("explicit", 1e-4, 1e-12),
                                       ("fine", 1e-12, None)]:
        cs = _Fmi3(case)
        cs.fmu.setDebugLogging(True, ["logIntegrator"])
        cs.fmu.enterInitializationMode(tolerance=tolerance, startTime=0.0)
        for name, value in moved.items():
            cs.fmu.setFloat64([cs.vr[name]], [value])
        if explicit is not None:
            cs.fmu.setFloat64([cs.vr["cs_tolerance"]], [explicit])
        cs.fmu.exitInitializationMode()
        used = explicit if explicit is not None else tolerance
        said = [m for m in cs.messages if "Co-Simulation integrator" in m]
        assert said and f"relative tolerance {used:g} from" in said[0], said
        assert ("cs_tolerance, as set" if explicit else "experiment's tolerance") in said[0]
        cs.fmu.doStep(0.0, stop)
        finals[label] = cs.get(*names)
        cs.fmu.freeInstance()
    assert finals["explicit"] == finals["fine"] != finals["experiment"]


@pytest.mark.parametrize("version", [2, 3])
def test_documentation_says_what_to_set_in_each_tool(case, version):
    """documentation/index.html of every FMU carries the generated section "Importing this
    FMU into other tools": one row per tested tool, the model's time unit, cs_tolerance's
    default, the FMU's event indicators, and for FMI 3.0 that libcosim cannot import it."""
    decl = declaration(case)
    with zipfile.ZipFile(fmu_of(case, version)) as zf:
        page = zf.read("documentation/index.html").decode()
    assert "<h2>Importing this FMU into other tools</h2>" in page
    for tool in ("FMPy", "libcosim", "Ecos", "CVode-based importers (fmusim"):
        assert f"<td>{tool}" in page, tool
    assert f"(unit <code>{decl.time_unit}</code>)" in page
    assert ("imports FMI 2.0 only" in page) == (version == 3)
    events = (f"{decl.n_event_indicators} event indicator(s)" if decl.n_event_indicators
              else "no event indicators")
    assert events in page
