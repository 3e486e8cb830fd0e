"""Issue 13, the C classes: FMU states of another model or freed states are refused by
every entry point that takes one (1), a trial point outside a model's domain is discarded,
not an error (4), and a step that cannot advance time at a huge time is refused (12).

The C fuzzer (tests/test_reliability_fuzz.py, tests/fuzz/fmi_fuzz.c) covers the same
classes with random calls: other models' blobs and states, deserialization into existing
states, huge start times and the time-advance oracle.
"""

from __future__ import annotations

import ctypes

import pytest

from spintether_fmu.cosim.master import ConfigurationError, Master
from spintether_fmu.fmi import FMIError, open_fmu
from fmu_cases import ALL_FMUS, fmu_file

_P = ctypes.POINTER(ctypes.c_void_p)


def _initialized(case: str):
    inst = open_fmu(fmu_file(case)).instantiate("CoSimulation", name=case)
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    return inst


@pytest.fixture
def pair():
    """A TetheredFormation instance (the large state) and a OneBarTether one (small)."""
    big, small = _initialized("TetheredFormation"), _initialized("OneBarTether")
    yield big, small
    big.free()
    small.free()


def _call(inst, name: str, *args):
    protos = {"fmi2GetFMUstate": (_P,), "fmi2SetFMUstate": (ctypes.c_void_p,),
              "fmi2FreeFMUstate": (_P,),
              "fmi2SerializedFMUstateSize": (ctypes.c_void_p, ctypes.POINTER(ctypes.c_size_t)),
              "fmi2SerializeFMUstate": (ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t),
              "fmi2DeSerializeFMUstate": (ctypes.c_char_p, ctypes.c_size_t, _P)}
    mark = len(inst.messages)
    status = inst.raw(name, *protos[name])(inst.component, *args)
    return status, " ".join(m.text for m in inst.messages[mark:])


@pytest.mark.parametrize("entry", ["fmi2DeSerializeFMUstate", "fmi2GetFMUstate",
                                   "fmi2SetFMUstate", "fmi2FreeFMUstate",
                                   "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate"])
def test_a_state_of_another_model_is_refused_untouched_by_every_entry_point(pair, entry):
    """Class 1: the review's heap overflow (a TetheredFormation blob deserialized into an
    existing OneBarTether state wrote 672 bytes past it and returned fmi2OK), and every
    other entry point taking an fmi2FMUstate: fmi2Error naming the state, the foreign state
    unchanged and still usable by its own model."""
    big, small = pair
    foreign = small.get_state()
    before = small.serialize_state(foreign)
    blob = big.serialize_state(big.get_state())
    ref = ctypes.c_void_p(foreign.value if hasattr(foreign, "value") else foreign)
    args = {"fmi2DeSerializeFMUstate": (blob, len(blob), ctypes.byref(ref)),
            "fmi2GetFMUstate": (ctypes.byref(ref),), "fmi2SetFMUstate": (ref,),
            "fmi2FreeFMUstate": (ctypes.byref(ref),),
            "fmi2SerializedFMUstateSize": (ref, ctypes.byref(ctypes.c_size_t())),
            "fmi2SerializeFMUstate": (ref, ctypes.create_string_buffer(100000), 100000)}
    status, said = _call(big, entry, *args[entry])
    assert status == 3 and "not a live FMU state of this model" in said
    assert ref.value == (foreign.value if hasattr(foreign, "value") else foreign)
    assert small.serialize_state(foreign) == before      # not written into
    small.set_state(foreign)                             # and still its model's state
    small.free_state(foreign)


def test_a_freed_state_is_refused_instead_of_freed_twice():
    """Class 1: a double free is an fmi2Error (was glibc's abort)."""
    inst = _initialized("OneBarTether")
    try:
        state = inst.get_state()
        stale = ctypes.c_void_p(state.value if hasattr(state, "value") else state)
        inst.free_state(state)
        status, said = _call(inst, "fmi2FreeFMUstate", ctypes.byref(stale))
        assert status == 3 and "not a live FMU state" in said
        status, said = _call(inst, "fmi2SetFMUstate", stale)
        assert status == 3
    finally:
        inst.free()


def test_a_state_deserializes_into_an_existing_state_of_its_model():
    """Class 1, the legal use: deserializing into an existing state of the same model
    (another instance's) reuses it."""
    a, b = _initialized("OneBarTether"), _initialized("OneBarTether")
    try:
        sa, sb = a.get_state(), b.get_state()
        blob = a.serialize_state(sa)
        ref = ctypes.c_void_p(sb.value if hasattr(sb, "value") else sb)
        status, said = _call(b, "fmi2DeSerializeFMUstate", blob, len(blob), ctypes.byref(ref))
        assert status == 0, said
        assert ref.value == (sb.value if hasattr(sb, "value") else sb)
        assert b.serialize_state(sb) == blob
        a.free_state(sa)
        b.free_state(sb)
    finally:
        a.free()
        b.free()


@pytest.mark.parametrize("parameters", [{"spin_rate0": 1e4}, pytest.param(
    {"eccentricity": 0.9999}, marks=pytest.mark.long)])
def test_spinning_tether_cs_accepts_physical_inputs_its_me_runs(parameters):
    """Class 4: SpinningTether CS failed its first step with fmi2Error '|iB| must be a
    unit vector' (an integrator trial point checked as an error); the check now discards
    the trial and the step shrinks. The CS run completes; where ME completes too the end
    states agree to 1e-5 of their scale."""
    runs = {}
    for kind in ("CoSimulation", "ModelExchange"):
        with Master() as m:
            m.add_fmu("t", "SpinningTether", kind=kind, parameters=parameters)
            runs[kind] = m.run(stop_time=0.02, output_interval=0.01, rtol=1e-9,
                               on_failure="return")
    cs, me = runs["CoSimulation"], runs["ModelExchange"]
    assert cs.status == "completed", cs.failure
    if me.status == "completed":
        for name in ("t.iB_x", "t.iB_y", "t.iB_z"):
            assert abs(cs.final(name) - me.final(name)) < 1e-5


@pytest.mark.parametrize("case", [c for c in ALL_FMUS])
def test_a_step_that_cannot_advance_a_huge_time_is_refused(case):
    """Class 12: at t = 1e16 a step of 0.01 is below the spacing of doubles (2): fmi2DoStep
    refuses it naming the resolution (it returned fmi2OK without advancing); the master
    refuses such a grid before the run."""
    inst = open_fmu(fmu_file(case)).instantiate("CoSimulation", name=case)
    try:
        inst.setupExperiment(startTime=1e16)
        inst.enterInitializationMode()
        inst.exitInitializationMode()
        with pytest.raises(FMIError, match="below the resolution of time"):
            inst.do_step(1e16, 0.01)
    finally:
        inst.free()
    with Master() as m:
        m.add_fmu("f", fmu_file(case), kind="CoSimulation")
        with pytest.raises(ConfigurationError, match="below the resolution of time"):
            m.run(start_time=1e16, stop_time=1e16 + 100.0, output_interval=0.01)
