"""The symplectic splitting Co-Simulation integrator (cs_integrator = 3) of the tethered
formation (issue: Performance II, "The formation"): exact rotating-frame free flight and
kicks, composed to 4th order (Blanes & Moan S6), equal steps."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spintether_fmu
from spintether_fmu.fmi import ExtractedFMU

SPLITTING, DOPRI5 = 3, 0
PRETENSIONED = {"pretension_fraction": 1.0}
POSITIONS = [f"r_{b}_{k}" for b in ("e1", "e2", "s1", "s2", "s3") for k in (1, 2, 3)]


@pytest.fixture(scope="module")
def formation():
    return ExtractedFMU(spintether_fmu.fmu_path("TetheredFormation"))


def _run(fmu, stop, chunks=1, **settings):
    """(positions, energy change) after ``chunks`` communication steps up to ``stop``."""
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize(dict(PRETENSIONED, **settings), 0.0, stop)
        e0 = inst.get("energy")
        for k in range(chunks):
            inst.do_step(k * stop / chunks, stop / chunks)
        return inst.get(POSITIONS), inst.get("energy") - e0


def test_splitting_is_fourth_order(formation):
    """The error after 100 s with steps h = 0.04, 0.02, 0.01 s (h omega = 2.5 .. 0.6 for the
    fastest tether mode) against steps of 1.25 ms: it falls at least 12-fold per halving
    (a 4th-order method: 16; measured about 45, the error being the slow motion's)."""
    ref = _run(formation, 100.0, cs_integrator=SPLITTING, cs_fixed_step=0.00125)[0]
    err = [float(np.max(np.abs(_run(formation, 100.0, cs_integrator=SPLITTING,
                                    cs_fixed_step=h)[0] - ref))) for h in (0.04, 0.02, 0.01)]
    for coarse, fine in zip(err, err[1:]):
        assert coarse / fine > 12.0, err


def test_splitting_conserves_the_energy_where_dopri5_drifts(formation):
    """2000 s of undamped taut motion (pre-tensioned start): the splitting at its default
    step keeps the energy (the `energy` output, exactly conserved) to 1e-7 J, while DOPRI5
    at cs_tolerance 1e-10 changes it by more (its rounding and dissipation over 10^5 steps
    accumulate; compensated summation keeps the splitting's increments from doing so); the
    positions agree to 1e-6 m."""
    split, de_split = _run(formation, 2000.0, chunks=4, cs_integrator=SPLITTING)
    dopri, de_dopri = _run(formation, 2000.0, chunks=4, cs_integrator=DOPRI5,
                           cs_tolerance=1e-10)
    assert abs(de_split) < 1e-7, de_split
    assert abs(de_dopri) > abs(de_split), (de_dopri, de_split)
    assert float(np.max(np.abs(split - dopri))) < 1e-6


def test_damped_tethers_fall_back_to_dopri5(formation):
    """With damping the splitting does not apply (the forces depend on the velocities):
    the FMU integrates by DOPRI5, and gives DOPRI5's result exactly."""
    damped = dict(damping=50.0, cs_tolerance=1e-9)
    split, _ = _run(formation, 50.0, cs_integrator=SPLITTING, **damped)
    dopri, _ = _run(formation, 50.0, cs_integrator=DOPRI5, **damped)
    assert np.array_equal(split, dopri)


def test_splitting_steps_follow_the_tolerance(formation):
    """The default step is min(3, 700 tol^(1/4))/omega_bound: one 10 s communication step
    takes more internal steps at tighter tolerances, and at most h omega_bound = 3 (71.6
    rad/s the bound of the reference formation: h = 0.0419 s, 239 steps)."""
    counts = []
    for tol in (1e-4, 1e-10, 1e-12):
        with formation.instantiate("CoSimulation", logging_on=True) as inst:
            inst.setDebugLogging(True, ["logIntegrator"])
            inst.initialize(dict(PRETENSIONED, cs_integrator=SPLITTING, cs_tolerance=tol),
                            0.0, 10.0)
            inst.do_step(0.0, 10.0)
            text = [m.text for m in inst.messages if "fmi2DoStep to" in m.text][-1]
            counts.append(int(text.split(": ")[1].split(" steps")[0]))
    assert counts[0] == 239, counts
    assert counts[0] < counts[1] < counts[2], counts
