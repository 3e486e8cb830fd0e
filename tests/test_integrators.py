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
