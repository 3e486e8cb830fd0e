"""FMI 2.0 behaviour of every FMU we build (issue: foundation, "FMI behaviour" and
validation). Parametrized over the registry, so a new model is tested by adding its folder."""

from __future__ import annotations

import ctypes
import math
import subprocess
import sys
import textwrap
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from spintether_fmu.fmi import ExtractedFMU, FMIError
from fmu_cases import ALL_FMUS, declaration, fmu_file, horizon, output_sensitivity

pytestmark = pytest.mark.parametrize("case", ALL_FMUS)


def _experiment(case):
    md = fmpy.read_model_description(str(fmu_file(case)))
    start, stop = horizon(case)
    return md, start, stop


def _perturbed_point(inst, decl, seed=7, size=1e-2):
    """Move the states a little off the start point so that no term vanishes by symmetry."""
    rng = np.random.default_rng(seed)
    x = inst.states()
    nominal = np.array([s.nominal for s in decl.states])
    inst.set_states(x + size * nominal * rng.standard_normal(len(x)))


def test_validate_fmu_reports_no_problem(case):
    """fmpy.validation.validate_fmu returns an empty list."""
    assert validate_fmu(str(fmu_file(case))) == []


@pytest.mark.long
def test_fmutool_check_reports_no_error(case):
    """The FMU Manipulation Toolbox checker finds no conformity or semantic error."""
    result = subprocess.run([sys.executable, "-m", "fmu_manipulation_toolbox.cli.fmutool",
                             "-input", str(fmu_file(case)), "-check"],
                            capture_output=True, text=True)
    if result.returncode != 0 and "No module named" in result.stderr:
        result = subprocess.run(["fmutool", "-input", str(fmu_file(case)), "-check"],
                                capture_output=True, text=True)
    out = result.stdout + result.stderr
    assert result.returncode == 0, out
    assert "No semantic error" in out, out
    assert "ERROR" not in out.upper().replace("NO SEMANTIC ERROR", ""), out


def test_archive_layout(case):
    """modelDescription.xml, binaries/linux64/<id>.so, sources/ and documentation/index.html."""
    decl = declaration(case)
    with zipfile.ZipFile(fmu_file(case)) as zf:
        names = set(zf.namelist())
        assert {"modelDescription.xml", f"binaries/linux64/{decl.name}.so",
                "documentation/index.html", "sources/config.h", "sources/model.c",
                "sources/fmi2_layer.c"} <= names
        doc = zf.read("documentation/index.html").decode()
    for var in decl.variables:      # the documentation's variable table is complete
        assert f"<td>{var.name}</td>" in doc.replace("&#x27;", "'")


def test_value_references_in_c_match_xml(case):
    """config.h (compiled into the binary) and modelDescription.xml agree on every VR."""
    import re

    with zipfile.ZipFile(fmu_file(case)) as zf:
        header = zf.read("sources/config.h").decode()
    md = fmpy.read_model_description(str(fmu_file(case)))
    in_c = {m.group(1): int(m.group(2)) for m in re.finditer(r"VR_(\w+) = (\d+),", header)}
    for var in md.modelVariables:
        key = var.name[4:-1] if var.name.startswith("der(") else var.name
        key = ("der_" + key) if var.name.startswith("der(") else key
        assert in_c[key] == var.valueReference, var.name
    assert len(in_c) == len(md.modelVariables)


def test_model_exchange_and_co_simulation_agree(case):
    """fmpy.simulate_fmu as ME (CVode, rtol 1e-10) and as CS (the FMU's own integrator at
    cs_tolerance 1e-10) agree on every state to 1e-6 of (|value| + nominal) over the test
    horizon, and on every output to 1e-6 of (|value| + 1) plus what the state difference
    explains (|dy/dx| |dx|: a stiff tether's tension amplifies position differences)."""
    md, start, stop = _experiment(case)
    decl = declaration(case)
    n_out = 50
    common = dict(start_time=start, stop_time=stop, output_interval=(stop - start) / n_out)
    states = [s.name for s in decl.states]
    outputs = [v.name for v in md.modelVariables
               if v.causality == "output" and v.type == "Real"]
    common["start_values"] = dict(decl.test_parameters)
    me = fmpy.simulate_fmu(str(fmu_file(case)), fmi_type="ModelExchange",
                           relative_tolerance=1e-10, output=states + outputs, **common)
    cs = fmpy.simulate_fmu(str(fmu_file(case)), fmi_type="CoSimulation",
                           output=states + outputs, **common)
    assert me["time"][-1] == pytest.approx(stop) and cs["time"][-1] == pytest.approx(stop)
    dx = np.array([np.abs(np.interp(cs["time"], me["time"], me[s]) - cs[s]) for s in states])
    for k, var in enumerate(decl.states):
        bound = 1e-6 * (np.abs(cs[var.name]) + var.nominal)
        assert np.all(dx[k] <= bound), (var.name, float(np.max(dx[k])))
    _, sens = output_sensitivity(case, {s: float(cs[s][-1]) for s in states}, outputs,
                                 decl.test_parameters)
    worst = 0.0
    for i, name in enumerate(outputs):
        diff = np.abs(np.interp(cs["time"], me["time"], me[name]) - cs[name])
        unit = next(v.unit for v in md.modelVariables if v.name == name)
        if unit == "rad":        # angles in canonical ranges may wrap
            diff = np.minimum(diff, np.abs(diff - 2 * np.pi))
        bound = 1e-6 * (np.abs(cs[name]) + 1.0) + 2.0 * sens[i] @ dx
        worst = max(worst, float(np.max(diff / bound)))
        assert np.all(diff <= bound), (name, float(np.max(diff)))
    print(f"{case}: worst output difference {worst:.2f} of its bound")


def test_directional_derivatives_match_central_differences(case):
    """fmi2GetDirectionalDerivative (d derivatives, d outputs / d states, d inputs) equals
    Richardson-extrapolated central differences of fmi2GetDerivatives/GetReal to 1e-6 of
    (|entry| + 1e-3 |largest entry of its row|), plus the differences' rounding error."""
    decl = declaration(case)
    fmu = ExtractedFMU(fmu_file(case))
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize()
        _perturbed_point(inst, decl)
        states = [s.name for s in decl.states]
        inputs = [v.name for v in decl.by_kind("input")]
        unknowns = [d.name for d in decl.derivatives] + \
            [v.name for v in decl.by_kind("output") if v.type == "Real"]
        jac = inst.jacobian(unknowns, states + inputs)
        x0 = inst.states()
        u0 = inst.get(inputs) if inputs else np.zeros(0)

        def f(x, u):
            inst.set_states(x)
            if inputs:
                inst.set(dict(zip(inputs, u)))
            return inst.get(unknowns)

        y0 = f(x0, u0)
        fd = np.zeros_like(jac)
        rounding = np.zeros_like(jac)
        for j in range(len(states) + len(inputs)):
            if j < len(states):
                h = 1e-4 * decl.states[j].nominal
                e = np.zeros(len(states)); e[j] = 1.0
                g = lambda s: f(x0 + s * e, u0)
            else:
                k = j - len(states)
                h = 1e-4 * (abs(u0[k]) + 1.0)
                e = np.zeros(len(inputs)); e[k] = 1.0
                g = lambda s: f(x0, u0 + s * e)
            d1 = (g(h) - g(-h)) / (2 * h)
            d2 = (g(h / 2) - g(-h / 2)) / h
            fd[:, j] = (4 * d2 - d1) / 3          # Richardson: error O(h^4)
            # rounding of the quotients, and their observed spread (an output that is a
            # small difference of large terms has a rounding floor above eps |y|)
            rounding[:, j] = 10 * np.finfo(float).eps * (np.abs(y0) + 1.0) / h \
                + 2.0 * np.abs(d1 - d2)
        f(x0, u0)
    tol = 1e-6 * (np.abs(fd) + 1e-3 * np.max(np.abs(fd), axis=1, keepdims=True)) + rounding
    bad = np.argwhere(np.abs(jac - fd) > tol)
    assert bad.size == 0, [(unknowns[i], (states + inputs)[j], jac[i, j], fd[i, j])
                           for i, j in bad[:5]]


def _run_cs(inst, t, h, n):
    for _ in range(n):
        inst.do_step(t, h)
        t += h
    return t


def test_fmu_state_round_trip_is_bit_identical(case):
    """Co-Simulation: get FMU state, step, restore, step again: identical to the bit;
    the same through serialize/deserialize."""
    md, start, stop = _experiment(case)
    fmu = ExtractedFMU(fmu_file(case))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    states = [s.name for s in declaration(case).states]
    h = (stop - start) / 20
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize(start_time=start)
        t = _run_cs(inst, start, h, 3)
        snap = inst.get_state()
        blob = inst.serialize_state(snap)
        _run_cs(inst, t, h, 5)
        first = inst.get(outputs + states)
        inst.set_state(snap)
        _run_cs(inst, t, h, 5)
        second = inst.get(outputs + states)
        restored = inst.deserialize_state(blob)
        inst.set_state(restored)
        _run_cs(inst, t, h, 5)
        third = inst.get(outputs + states)
        inst.free_state(snap)
        inst.free_state(restored)
    assert np.array_equal(first, second) and np.array_equal(first, third)


def test_model_exchange_state_round_trip(case):
    """Model Exchange: an FMU state restores time, states and derivatives exactly."""
    decl = declaration(case)
    fmu = ExtractedFMU(fmu_file(case))
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize()
        _perturbed_point(inst, decl)
        inst.setTime(0.25)
        x, dx = inst.states(), inst.derivatives()
        snap = inst.get_state()
        inst.set_states(x * 0.9 + 0.01)
        inst.setTime(0.5)
        inst.set_state(snap)
        assert np.array_equal(inst.states(), x) and np.array_equal(inst.derivatives(), dx)


def test_serialized_state_continues_in_fresh_process(case, tmp_path):
    """A state serialized here, deserialized in a new Python process, continues exactly as
    the original does here."""
    md, start, stop = _experiment(case)
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    h = (stop - start) / 20
    fmu = ExtractedFMU(fmu_file(case))
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize(start_time=start)
        t = _run_cs(inst, start, h, 4)
        snap = inst.get_state()
        (tmp_path / "state.bin").write_bytes(inst.serialize_state(snap))
        inst.free_state(snap)
        _run_cs(inst, t, h, 6)
        here = inst.get(outputs)
    script = textwrap.dedent(f"""
        import sys, numpy as np
        from spintether_fmu.fmi import ExtractedFMU
        fmu = ExtractedFMU({str(fmu_file(case))!r})
        inst = fmu.instantiate("CoSimulation")
        inst.initialize(start_time={start!r})
        inst.set_state(inst.deserialize_state(open({str(tmp_path / 'state.bin')!r}, 'rb').read()))
        t = {t!r}
        for _ in range(6):
            inst.do_step(t, {h!r}); t += {h!r}
        np.save({str(tmp_path / 'there.npy')!r}, inst.get({outputs!r}))
    """)
    subprocess.run([sys.executable, "-c", script], check=True)
    assert np.array_equal(np.load(tmp_path / "there.npy"), here)


def test_two_instances_are_independent(case):
    """Two instances in one process, stepped alternately with different inputs/states,
    give the same results as each run alone."""
    md, start, stop = _experiment(case)
    decl = declaration(case)
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    h = (stop - start) / 10
    state0 = decl.states[0]
    fmu = ExtractedFMU(fmu_file(case))

    def configure(inst, k):
        inst.setupExperiment(startTime=start)
        inst.enterInitializationMode()
        if state0.initial == "exact":
            inst.set({state0.name: state0.start + 0.01 * k * state0.nominal})
        inst.exitInitializationMode()

    alone = []
    for k in (1, 2):
        with fmu.instantiate("CoSimulation", name=f"alone{k}") as inst:
            configure(inst, k)
            _run_cs(inst, start, h, 10)
            alone.append(inst.get(outputs))
    a = fmu.instantiate("CoSimulation", name="a")
    b = fmu.instantiate("CoSimulation", name="b")
    configure(a, 1)
    configure(b, 2)
    t = start
    for _ in range(10):
        a.do_step(t, h)
        b.do_step(t, h)
        t += h
    together = [a.get(outputs), b.get(outputs)]
    a.free()
    b.free()
    assert np.array_equal(alone[0], together[0]) and np.array_equal(alone[1], together[1])


def _fresh(case, kind="CoSimulation"):
    return ExtractedFMU(fmu_file(case)).instantiate(kind)


def test_non_finite_parameters_are_rejected_by_name(case):
    """Every parameter set to NaN or Inf gives fmi2Error with a message naming it; after
    fmi2Reset the instance works again (nothing is lost)."""
    decl = declaration(case)
    inst = _fresh(case)
    for par in decl.by_kind("parameter"):
        for bad in (math.nan, math.inf):
            inst.reset()
            inst.setupExperiment(startTime=0.0)
            with pytest.raises(FMIError) as err:
                inst.set({par.name: bad})
            assert par.name in str(err.value) and "invalid" in str(err.value)
    inst.reset()
    inst.initialize()
    inst.do_step(0.0, 0.01)
    inst.free()


def _expected_rejection(par, value: float) -> str:
    """The message of a rejected value, from the declaration: function, name, the value to
    17 digits, what it must be, the interval (Variable.range_text) and the unit."""
    rule = f"an integer multiple of {par.multiple_of:g}" if par.multiple_of else "finite"
    return (f"fmi2SetReal: {par.name} = {value:.17g} is invalid: it must be {rule} and in "
            f"{par.range_text()} {par.unit}")


def test_out_of_range_parameters_are_rejected_with_range(case):
    """A parameter just outside its declared range (or, where it must be a multiple of a
    step, between two multiples) gives fmi2Error at fmi2SetReal with exactly the message
    that names the variable, the value, the rule, the allowed interval and the unit; the
    instance is then in the Error state."""
    decl = declaration(case)
    inst = _fresh(case)
    checked = 0
    for par in decl.by_kind("parameter"):
        values = [bound if excl else bound + sign * (abs(bound) * 1e-3 + 1e-3)
                  for bound, sign, excl in ((par.min, -1, par.min_exclusive),
                                            (par.max, 1, par.max_exclusive))
                  if bound is not None]
        if par.multiple_of:
            values.append(par.start + 0.5 * par.multiple_of)
        for value in values:
            inst.reset()
            inst.setupExperiment(startTime=0.0)
            with pytest.raises(FMIError) as err:
                inst.set({par.name: value})
            assert [m.text for m in err.value.messages] == [_expected_rejection(par, value)]
            assert err.value.status == 3
            checked += 1
    inst.free()
    assert checked > 0 or not any(p.min is not None or p.max is not None
                                  for p in decl.by_kind("parameter"))


def test_calls_in_the_wrong_state_return_error(case):
    """Calls the FMI 2.0 state machine forbids give fmi2Error with a message, never a
    crash; fmi2Reset recovers."""
    decl = declaration(case)
    out = next(v for v in decl.by_kind("output"))
    cs = _fresh(case, "CoSimulation")
    with pytest.raises(FMIError, match="not allowed in state Instantiated"):
        cs.do_step(0.0, 0.1)
    cs.reset()
    with pytest.raises(FMIError, match="not allowed"):
        cs.exitInitializationMode()
    cs.reset()
    cs.initialize()
    with pytest.raises(FMIError, match="is an output"):
        cs.set({out.name: 1.0}) if out.type == "Real" else cs.setInteger(cs.vr(out.name), [1])
    cs.reset()
    cs.initialize()
    with pytest.raises(FMIError, match="differs from the FMU's time"):
        cs.do_step(1.0, 0.1)
    cs.reset()
    cs.initialize()
    with pytest.raises(FMIError, match="communicationStepSize"):
        cs.do_step(0.0, -0.1)
    cs.reset()
    cs.initialize()
    with pytest.raises(FMIError, match="not the value reference"):
        cs.getReal([10_000])
    cs.reset()
    cs.initialize()
    with pytest.raises(FMIError, match="NULL"):
        cs.fmi2GetReal(cs.component, None, 3, None)
    cs.reset()
    cs.initialize()
    cs.do_step(0.0, 0.01)
    cs.free()

    me = _fresh(case, "ModelExchange")
    x = (ctypes.c_double * (me.n_states + 2))()
    with pytest.raises(FMIError, match="not allowed in state Instantiated"):
        me.getDerivatives(x, me.n_states)
    me.reset()
    me.initialize()
    with pytest.raises(FMIError, match="the model has"):
        me.fmi2SetContinuousStates(me.component, x, me.n_states + 1)
    me.reset()
    me.initialize()
    do_step = me._fmu.dll.fmi2DoStep       # not part of FMPy's ME class: call it raw
    do_step.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    assert do_step(me.component, 0.0, 0.1, 1) == 3
    assert "not allowed in state ContinuousTimeMode" in me.messages[-1].text
    me.reset()
    me.initialize()
    bad = np.full(me.n_states, np.nan)
    x_before = me.states()
    with pytest.raises(FMIError, match="not finite"):
        me.set_states(bad)
    assert np.array_equal(me.states(), x_before)   # the state was not overwritten
    me.free()


def test_corrupted_or_foreign_serialized_states_are_rejected(case):
    """Truncated, bit-flipped or foreign serialized states give fmi2Error with a reason."""
    inst = _fresh(case)
    inst.initialize()
    snap = inst.get_state()
    blob = bytearray(inst.serialize_state(snap))
    flipped = bytearray(blob)
    flipped[-9] ^= 0x40
    foreign = bytearray(blob)
    foreign[16] ^= 0xFF      # the model hash
    for data, reason in ((blob[:-1], "truncated"), (flipped, "checksum"),
                         (foreign, "another model"), (b"\0" * len(blob), "not a serialized")):
        inst.reset()
        inst.initialize()
        with pytest.raises(FMIError, match=reason):
            inst.deserialize_state(bytes(data))
    inst.reset()
    inst.initialize()
    inst.free_state(snap)
    inst.free()


def test_wrong_guid_is_refused_with_a_message(case):
    """fmi2Instantiate with another GUID returns NULL and logs why."""
    fmu = ExtractedFMU(fmu_file(case))
    fmu.model_description.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(FMIError, match="GUID does not match"):
        fmu.instantiate("ModelExchange")


def test_an_instantiation_that_fails_without_a_message_names_the_importers_cause(
        case, monkeypatch):
    """When fmi2Instantiate fails and the FMU logged nothing (here FMPy's instantiate is
    made to raise), the FMIError still says what went wrong instead of only "the FMU
    logged no reason"."""
    from fmpy.fmi2 import FMU2Model

    def fail(self, *args, **kwargs):
        raise RuntimeError("the shared library could not be loaded")

    # the FMU built (its build instantiates it through FMPy) before FMPy is broken
    fmu = ExtractedFMU(fmu_file(case))
    monkeypatch.setattr(FMU2Model, "instantiate", fail)
    with pytest.raises(FMIError, match=r"logged no reason \(RuntimeError: the shared "
                                       r"library could not be loaded\)"):
        fmu.instantiate("ModelExchange")


def test_log_categories_are_declared_once(case):
    """The log categories of codegen.LOG_CATEGORIES are, in order, the C enumerators and
    names of the FMU's generated config.h and the categories of modelDescription.xml;
    fmi2_layer.c writes none by hand. Behaviour: with debug logging off an error is still
    reported (logStatusError); logCalls messages come only once enabled."""
    import re

    from spintether_fmu.codegen import LOG_CATEGORIES

    with zipfile.ZipFile(fmu_file(case)) as zf:
        header = zf.read("sources/config.h").decode()
        layer = zf.read("sources/fmi2_layer.c").decode()
    enum = re.search(r"enum \{ (LOG_\w+(?:, LOG_\w+)*), N_LOG_CATEGORIES \};", header)
    assert enum.group(1).split(", ") == [c.c_name for c in LOG_CATEGORIES]
    names = re.search(r"LOG_CATEGORY\[N_LOG_CATEGORIES\] = \{(.*)\};", header).group(1)
    assert re.findall(r'"(\w+)"', names) == [c.name for c in LOG_CATEGORIES]
    always = int(re.search(r"#define LOG_ALWAYS_MASK (0x[0-9a-f]+)u", header).group(1), 16)
    assert always == sum(1 << k for k, c in enumerate(LOG_CATEGORIES) if c.always)
    with zipfile.ZipFile(fmu_file(case)) as zf:
        xml = zf.read("modelDescription.xml").decode()
    assert re.findall(r'<Category name="(\w+)"', xml) == [c.name for c in LOG_CATEGORIES]
    assert not re.search(r'"log[A-Z]\w*"', layer) and "enum { LOG_" not in layer

    inst = _fresh(case)
    with pytest.raises(FMIError):
        inst.do_step(0.0, 0.1)
    assert inst.messages[-1].category == "logStatusError"
    inst.reset()
    inst.initialize()
    inst.getReal([0])                                  # not logged: debug logging is off
    assert not any(m.category == "logCalls" for m in inst.messages)
    inst.setDebugLogging(True, ["logCalls"])
    inst.getReal([0])
    assert [m.text for m in inst.messages if m.category == "logCalls"][-1] == "fmi2GetReal"
    assert not any(m.category == "logEvents" for m in inst.messages)
    inst.free()


def _raw(inst, function, call):
    """Call an FMI function of the instance's library directly with ``call`` = (argument
    types, arguments) after the component; returns the status and the last message logged
    by the call (or None)."""
    argtypes, args = call
    f = getattr(inst._fmu.dll, function)
    f.argtypes, f.restype = [ctypes.c_void_p, *argtypes], ctypes.c_int
    before = len(inst.messages)
    status = f(inst.component, *args)
    new = inst.messages[before:]
    return status, (new[-1].text if new else None)


_ME_ONLY = {  # the four Model Exchange entry points that checked the interface by hand
    "fmi2EnterEventMode": ([], ()),
    "fmi2EnterContinuousTimeMode": ([], ()),
    "fmi2SetTime": ([ctypes.c_double], (0.0,)),
    "fmi2SetContinuousStates": ([ctypes.c_void_p, ctypes.c_size_t], (None, 0)),
}
_DO_STEP = ([ctypes.c_double, ctypes.c_double, ctypes.c_int], (0.0, 0.1, 1))


def _me_in(inst, state):
    inst.reset()
    if state == "Instantiated":
        return
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    if state == "InitializationMode":
        return
    inst.exitInitializationMode()                          # EventMode
    if state == "ContinuousTimeMode":
        inst.event_update()
        inst.enterContinuousTimeMode()
    elif state == "Terminated":
        inst.terminate()


def test_entry_points_that_bypassed_the_guard_refuse_wrong_states(case):
    """fmi2EnterEventMode, fmi2EnterContinuousTimeMode, fmi2SetTime,
    fmi2SetContinuousStates and fmi2DoStep (once guarded by the states only, the interface
    checked by hand) return fmi2Error in every state the standard forbids them, with the
    message "<function>: not allowed in state <state>", naming the interface the function
    belongs to when called on an instance of the other one."""
    me_forbidden = {"fmi2EnterEventMode": ["Instantiated", "InitializationMode", "Terminated"],
                    "fmi2EnterContinuousTimeMode": ["Instantiated", "InitializationMode",
                                                    "ContinuousTimeMode", "Terminated"],
                    "fmi2SetTime": ["Instantiated", "InitializationMode", "Terminated"],
                    "fmi2SetContinuousStates": ["Instantiated", "InitializationMode",
                                                "Terminated"]}
    me = _fresh(case, "ModelExchange")
    for function, states in me_forbidden.items():
        for state in states:
            _me_in(me, state)
            assert _raw(me, function, _ME_ONLY[function]) == (
                3, f"{function}: not allowed in state {state}"), (function, state)
    for state in ("Instantiated", "EventMode", "ContinuousTimeMode", "Terminated"):
        _me_in(me, state)
        assert _raw(me, "fmi2DoStep", _DO_STEP) == (
            3, f"fmi2DoStep: not allowed in state {state} (a Co-Simulation function; this "
               "is a Model Exchange instance)"), state
    me.free()

    cs = _fresh(case, "CoSimulation")
    for state in ("Instantiated", "InitializationMode", "StepComplete", "Terminated"):
        for function, call in _ME_ONLY.items():
            cs.reset()
            if state != "Instantiated":
                cs.setupExperiment(startTime=0.0)
                cs.enterInitializationMode()
            if state in ("StepComplete", "Terminated"):
                cs.exitInitializationMode()
            if state == "Terminated":
                cs.terminate()
            assert _raw(cs, function, call) == (
                3, f"{function}: not allowed in state {state} (a Model Exchange function; "
                   "this is a Co-Simulation instance)"), (function, state)
    for state in ("Instantiated", "InitializationMode", "Terminated", "Error"):
        cs.reset()
        if state != "Instantiated":
            cs.setupExperiment(startTime=0.0)
            cs.enterInitializationMode()
        if state == "Terminated":
            cs.exitInitializationMode()
            cs.terminate()
        if state == "Error":
            _raw(cs, "fmi2SetTime", _ME_ONLY["fmi2SetTime"])
        assert _raw(cs, "fmi2DoStep", _DO_STEP) == (
            3, f"fmi2DoStep: not allowed in state {state}"), state
    cs.free()


def test_every_entry_point_passes_the_guard_of_the_table(case):
    """Each fmi2* function of the shipped fmi2_layer.c that takes an instance starts with
    the guard of its own row of the state-machine table (one row per such function, no
    other), and no function checks the interface by hand."""
    import re

    with zipfile.ZipFile(fmu_file(case)) as zf:
        layer = zf.read("sources/fmi2_layer.c").decode()
    table = layer[layer.index("#define FMI2_ENTRY_POINTS(X)"):]
    table = table[:table.index("\n\n")]
    rows = re.findall(r"^    X\((\w+),", table, re.M)
    defined = re.findall(r"^(?:fmi2Status|void) fmi2(\w+)\(fmi2Component c\b", layer, re.M)
    assert sorted(rows) == sorted(defined) and len(rows) == len(set(rows)) == 41
    for name in defined:
        body = layer[layer.index(f" fmi2{name}(fmi2Component c"):]
        body = body[body.index("{"):body.index("\n}\n")]
        code = [line.split("/*")[0].strip() for line in body.splitlines()[1:]]
        first = [line for line in code                               # not: unused arguments
                 if line and not re.fullmatch(r"(\(void\)\w+; ?)+", line)]
        expected = (f"(void)instance_enter(inst, FN_{name});" if name == "FreeInstance"
                    else f"GUARD(c, {name});")
        assert expected in first[:3], (name, first[:3])
    assert "s.type != fmi2" not in layer and "only for" not in layer
