"""Issue 9: model domain guards, and what the master does when a run leaves the domain.

Where a model's coordinates become singular (the out-of-plane angles phi of the one-bar and
two-bar tethers at +-90 deg) or the state leaves the model's domain, the FMU returns
fmi2Discard/fmi2Error with a message and keeps its last valid state; the master stops the
run, keeps the partial result and reports the time and the reason.

The run that leaves its domain mid-way uses the test model tests/models/harmonic, whose
guard |x| > x_limit has an exact crossing time: x'' = -x + u, x(0) = 1, x'(0) = 0 and a
constant u = 2 give x(t) = 2 - cos t, which reaches x_limit = 1.5 at t = pi/3.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from spintether_fmu.cosim.master import ConfigurationError, Master, SimulationError
from spintether_fmu.cosim.results import Result
from spintether_fmu.fmi import ExtractedFMU, FMIError
import spintether_fmu
from fmu_cases import fmu_file

KINDS = ["ModelExchange", "CoSimulation"]
T_CROSS = math.pi / 3          # x(t) = 2 - cos t = 1.5
HARMONIC = {"u": 2.0, "x_limit": 1.5}

#: the out-of-plane angles that are singular at +-pi/2, per model
SINGULAR_ANGLES = {"OneBarTether": ["phi"], "TwoBarTether": ["phi1", "phi2"]}


@pytest.mark.parametrize("kind", KINDS)
def test_master_stops_at_the_domain_guard_with_time_reason_and_partial_result(kind, tmp_path):
    """on_failure='return': status 'failed', the failure time is the exact crossing time
    pi/3 within 1e-3 (ME: where CVode stopped; CS: the FMU's last accepted point), the reason is the FMU's message, every recorded
    value is finite and recorded before the failure, and the result saves and loads with
    its status and failure."""
    dt = 0.05
    with Master() as m:
        m.add_fmu("osc", fmu_file("test:harmonic"), kind=kind, parameters=HARMONIC)
        result = m.run(stop_time=3.0, output_interval=dt, on_failure="return")
    assert result.status == "failed"
    failure = result.failure
    assert failure["source"] == "osc"
    assert "x_limit" in failure["reason"]
    # ME: where CVode stopped; CS: the FMU's fmi2LastSuccessfulTime (the kept state)
    assert failure["time"] == pytest.approx(T_CROSS, abs=1e-3)
    if kind == "CoSimulation":       # the kept state is inside the domain
        assert failure["time"] <= T_CROSS + 1e-9
    assert len(result.time) > 10 and result.time[-1] <= failure["time"] + 1e-12
    for name, series in result.series.items():
        assert np.all(np.isfinite(series)), name
    # the partial trajectory is the exact one
    np.testing.assert_allclose(result["osc.x"], 2 - np.cos(result.time), atol=1e-5)
    assert any(e.kind == "failure" for e in result.events)
    path = result.save(tmp_path / "partial.npz")
    loaded = Result.load(path)
    assert loaded.status == "failed" and loaded.failure == failure
    np.testing.assert_array_equal(loaded.time, result.time)


@pytest.mark.parametrize("kind", KINDS)
def test_master_raises_simulation_error_carrying_the_partial_result(kind):
    """on_failure='raise' (the default): SimulationError names the time and the FMU's reason
    and carries the same partial result."""
    with Master() as m:
        m.add_fmu("osc", fmu_file("test:harmonic"), kind=kind, parameters=HARMONIC)
        with pytest.raises(SimulationError) as info:
            m.run(stop_time=3.0, output_interval=0.05)
    message = str(info.value)
    assert "run failed at t = 1" in message and "x_limit" in message
    assert info.value.result.status == "failed"
    assert info.value.result.time[-1] < T_CROSS


def test_discarded_co_simulation_step_keeps_the_last_valid_state():
    """fmi2DoStep across the guard returns fmi2Discard with the message; the FMU keeps the
    last accepted point (finite, |x| <= x_limit, on the exact solution) and reports its time
    as fmi2LastSuccessfulTime."""
    fmu = ExtractedFMU(fmu_file("test:harmonic"))
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize(parameters=HARMONIC)
        with pytest.raises(FMIError) as info:
            inst.do_step(0.0, 2.0)
        assert info.value.status == 2            # fmi2Discard
        assert "x_limit" in str(info.value)
        t_kept = inst.getRealStatus(2)           # fmi2LastSuccessfulTime
        assert 0.0 < t_kept <= T_CROSS + 1e-12
        x, v = inst.get(["x", "v"])
        assert np.isfinite([x, v]).all() and abs(x) <= 1.5
        assert x == pytest.approx(2 - math.cos(t_kept), abs=1e-6)
        assert v == pytest.approx(math.sin(t_kept), abs=1e-6)
    fmu.close()


def _registered(models):
    return [m for m in models if m in spintether_fmu.models()]


@pytest.mark.parametrize("model", _registered(SINGULAR_ANGLES))
@pytest.mark.parametrize("kind", KINDS)
def test_start_at_the_coordinate_singularity_is_refused_with_the_angle_named(model, kind):
    """phi = pi/2 (bar along the orbit normal) as a start value: the master refuses the run
    with the FMU's message naming the angle and the singularity; no run, no NaN."""
    for angle in SINGULAR_ANGLES[model]:
        with Master() as m:
            m.add_fmu("tether", model, kind=kind, parameters={angle: math.pi / 2})
            with pytest.raises(ConfigurationError) as info:
                m.run(stop_time=1.0)
        assert angle in str(info.value) and "singularity" in str(info.value)


@pytest.mark.parametrize("model", _registered(SINGULAR_ANGLES))
def test_model_exchange_state_at_the_singularity_is_discarded_and_kept(model):
    """ME: fmi2SetContinuousStates with phi = -pi/2 is accepted (a finite state), the next
    fmi2GetDerivatives returns fmi2Discard naming the angle; the states read back as set and
    a valid state afterwards evaluates again (the instance is not broken)."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path(model))
    decl = spintether_fmu.describe(model)
    names = [s.name for s in decl.states]
    with fmu.instantiate("ModelExchange") as inst:
        inst.initialize()
        x0 = inst.states()
        for angle in SINGULAR_ANGLES[model]:
            x = x0.copy()
            x[names.index(angle)] = -math.pi / 2
            inst.set_states(x)
            with pytest.raises(FMIError) as info:
                inst.derivatives()
            assert info.value.status == 2 and angle in str(info.value)
            np.testing.assert_array_equal(inst.states(), x)
        inst.set_states(x0)
        assert np.all(np.isfinite(inst.derivatives()))
    fmu.close()
