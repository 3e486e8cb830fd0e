"""The FMU-internal Co-Simulation integrators (issue: foundation, "Co-Simulation stepping
with an FMU-internal adaptive integrator with error control")."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

import spintether_fmu
from spintether_fmu.build import build_fmu
from spintether_fmu.fmi import ExtractedFMU

from fmu_cases import TEST_MODELS

METHODS = ["dopri5", "gbs"]


@pytest.fixture(scope="module", params=METHODS)
def harmonic_with(request, tmp_path_factory):
    """The harmonic test model built with one of the integrators."""
    root = tmp_path_factory.mktemp(request.param)
    shutil.copytree(spintether_fmu.source_root() / "common", root / "common")
    shutil.copytree(TEST_MODELS / "harmonic", root / "harmonic")
    toml = root / "harmonic" / "variables.toml"
    toml.write_text(toml.read_text().replace('time_unit = "s"',
                                             f'time_unit = "s"\ncs_integrator = "{request.param}"'))
    return request.param, build_fmu(root / "harmonic", root / "out", root)


def _run(path, tol, step, stop=20.0, omega=3.0):
    fmu = ExtractedFMU(path)
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize({"omega": omega, "cs_tolerance": tol, "x_event": 10.0})
        t = 0.0
        n = int(round(stop / step))
        for _ in range(n):
            inst.do_step(t, step)
            t += step
        return inst.get(["x", "v"])


@pytest.mark.parametrize("step", [0.01, 1.0])
def test_error_is_controlled_by_the_tolerance(harmonic_with, step):
    """x'' = -omega^2 x from x = 1: the error against cos(omega t) after 20 s is within
    300 x cs_tolerance for small and large communication steps; with large steps (where
    the tolerance, not the step, limits the error) it falls at least 10x per 100x tighter
    tolerance."""
    method, path = harmonic_with
    exact = np.array([math.cos(60.0), -3.0 * math.sin(60.0)])
    errors = []
    for tol in (1e-6, 1e-8, 1e-10):
        err = float(np.max(np.abs(_run(path, tol, step) - exact)))
        errors.append(err)
        assert err < 300 * tol, (method, tol, err)
    if step >= 1.0:
        assert errors[1] < errors[0] / 10 and errors[2] < errors[1] / 10, (method, errors)


def test_forcing_input_is_held_over_a_step(harmonic_with):
    """A constant input u over a step: x = u/w^2 + (1 - u/w^2) cos(w t) exactly."""
    method, path = harmonic_with
    fmu = ExtractedFMU(path)
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize({"omega": 2.0, "cs_tolerance": 1e-11, "x_event": 10.0})
        inst.set({"u": 2.0})
        inst.do_step(0.0, 3.0)
        assert inst.get("x") == pytest.approx(0.5 + 0.5 * math.cos(6.0), abs=1e-8)


# ---- fixed steps (cs_fixed_step): no error control, a smooth map -------------------------

def _fixed_run(path, h, stop=2.0, omega=3.0, x0=1.0, **settings):
    """x, v after one fmi2DoStep over [0, stop] with cs_fixed_step = h, and the number of
    internal steps the FMU reports (integrator log)."""
    fmu = ExtractedFMU(path)
    with fmu.instantiate("CoSimulation", logging_on=True) as inst:
        inst.setDebugLogging(True, ["logIntegrator"])
        inst.initialize({"omega": omega, "x_event": 10.0, "x": x0, "cs_fixed_step": h,
                         **settings})
        inst.do_step(0.0, stop)
        text = [m.text for m in inst.messages if m.category == "logIntegrator"][-1]
        return inst.get(["x", "v"]), int(text.split(": ")[1].split(" steps")[0])


def _exact(stop=2.0, omega=3.0):
    return np.array([math.cos(omega * stop), -omega * math.sin(omega * stop)])


def test_fixed_steps_divide_the_step_and_converge_at_the_order_of_the_method(harmonic_with):
    """cs_fixed_step = h: ceil(2/h) equal steps over a communication step of 2, and halving
    h divides the error by about 2^p: DOPRI5 p = 5 (ratio 32), GBS p = its
    cs_extrapolation_order (4: 16; 8: 256)."""
    method, path = harmonic_with
    orders = [None] if method == "dopri5" else [4, 8]
    for order in orders:
        settings = {} if order is None else {"cs_extrapolation_order": order}
        p = 5 if order is None else order
        errors = []
        for h in (0.1, 0.05):
            x, steps = _fixed_run(path, h, **settings)
            assert steps == math.ceil(2.0 / h - 1e-9), (method, h, steps)
            errors.append(float(np.max(np.abs(x - _exact()))))
        ratio = errors[0] / errors[1]
        assert 0.6 * 2**p < ratio < 1.6 * 2**p, (method, order, errors)


def test_fixed_steps_ignore_the_error_control_and_give_a_linear_map_for_a_linear_ode(
        harmonic_with):
    """With fixed steps cs_tolerance and cs_max_step play no part (bit-identical results),
    and the computed map of the linear oscillator is linear in the start point to
    rounding (1e-12; measured ≤ 4e-14 relative): the same arithmetic runs from every start point, so finite differences of
    runs are not polluted by step-size decisions."""
    method, path = harmonic_with
    base, _ = _fixed_run(path, 0.07, cs_tolerance=1e-4)
    other, _ = _fixed_run(path, 0.07, cs_tolerance=1e-12, cs_max_step=0.001)
    assert np.array_equal(base, other)
    for scale in (1e-3, 0.37, 5.0):
        scaled, _ = _fixed_run(path, 0.07, x0=scale)
        assert np.max(np.abs(scaled - scale * base)) < 1e-12 * max(scale, 1.0)


def test_fixed_step_refusals_name_the_reason_and_keep_the_state(harmonic_with):
    """An odd or out-of-range extrapolation order is refused by fmi2SetReal with the
    variable's name; a step that needs more than 10^6 fixed steps, or a fixed step into
    the model's domain guard (|x| > x_limit), is fmi2Discard with the reason, the state
    kept at the last accepted time."""
    from spintether_fmu.fmi import FMIError

    method, path = harmonic_with
    fmu = ExtractedFMU(path)
    if method == "gbs":
        for bad in (7.0, 20.0, 0.0):
            with fmu.instantiate("CoSimulation") as inst:
                with pytest.raises(FMIError, match="cs_extrapolation_order"):
                    inst.set({"cs_extrapolation_order": bad})
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize({"omega": 3.0, "x_event": 10.0, "cs_fixed_step": 1e-9})
        with pytest.raises(FMIError, match="more than 1000000 steps") as info:
            inst.do_step(0.0, 10.0)
        assert info.value.status == 2
        assert inst.get("x") == 1.0
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize({"omega": 3.0, "x_event": 10.0, "cs_fixed_step": 0.01,
                         "x_limit": 0.5, "x": 0.4, "v": 2.0})     # amplitude 0.78
        with pytest.raises(FMIError, match="refused a point after t = ") as info:
            inst.do_step(0.0, 1.0)
        assert info.value.status == 2
        kept = inst.get("x")
        assert abs(kept) <= 0.5 and kept != 0.4
