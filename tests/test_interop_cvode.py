"""Every FMU through an independent Model Exchange importer that integrates as CVode-based
tools do (tests/importers/cvode_me.py: BDF with root finding on the event indicators, no
restart after an event unless the FMU asks for one), beside the fixed-step C importer of
test_c_importer.py (issue 16)."""

from __future__ import annotations

import fmpy
import numpy as np
import pytest

from importers.cvode_me import simulate_me
from interop_cases import ALL_FMUS, fmu_of
from fmu_cases import declaration, horizon


def _cs_reference(fmu, stop, interval, names, parameters, tolerance):
    return fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop,
                             output_interval=interval, output=names,
                             start_values={**parameters, "cs_tolerance": tolerance})


@pytest.mark.long
@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", ALL_FMUS)
def test_cvode_importer_agrees_with_co_simulation(case, version):
    """Over the test horizon (the model's test parameters), the importer's CVode at rtol
    1e-10 and the FMU's own integrator at cs_tolerance 1e-12 agree on every state at 20
    output points to 1e-6 of (|x| + nominal); CVode restarts only where the FMU asked
    (never: no model changes a state at an event)."""
    decl = declaration(case)
    fmu = fmu_of(case, version)
    start, stop = horizon(case)
    names = [s.name for s in decl.states]
    run = simulate_me(fmu, stop, (stop - start) / 20, names, decl.test_parameters,
                      rtol=1e-10, start_time=start)
    ref = _cs_reference(fmu, stop, (stop - start) / 20, names, decl.test_parameters, 1e-12)
    np.testing.assert_allclose(run.time, ref["time"], rtol=1e-12)
    for s in decl.states:
        error = np.abs(run[s.name] - ref[s.name])
        assert np.all(error <= 1e-6 * (np.abs(ref[s.name]) + s.nominal)), (
            s.name, float(np.max(error)))
    assert run.restarts == 0


@pytest.mark.parametrize("version", [2, 3])
def test_state_events_are_located_without_restarts(version):
    """The harmonic oscillator x'' = -x, x(0) = 1, crosses x_event = 0.5 at t = pi/3,
    5 pi/3 and 7 pi/3 within 10 s: the importer reports these 3 roots of the event
    indicator x - x_event, reinitializes CVode at none of them (the FMU changes no state)
    and follows cos t to 1e-7."""
    fmu = fmu_of("test:harmonic", version)
    run = simulate_me(fmu, 10.0, 0.5, ["x_out"], {"omega": 1.0}, rtol=1e-10)
    assert run.events == 3
    assert run.restarts == 0
    np.testing.assert_allclose(run["x_out"], np.cos(run.time), atol=1e-7)


@pytest.mark.long
@pytest.mark.parametrize("version", [2, 3])
def test_formation_default_case_runs_in_a_cvode_importer(version):
    """TetheredFormation as a user runs it (default parameters: the thesis's unstretched
    start, every tether at its rest length, so the nine stretches start at 0 and tethers
    switch slack and taut hundreds of times in 10 s): the CVode importer integrates 10 s
    without stopping (with the former event indicators l - l0 CVode failed at t = 0.0833:
    'Root found at and very near t'), and its positions agree with the FMU's own
    integrator at cs_tolerance 1e-12 to 1e-6 of (|x| + nominal)."""
    decl = declaration("TetheredFormation")
    fmu = fmu_of("TetheredFormation", version)
    positions = [s.name for s in decl.states if s.name.startswith("r_")]
    run = simulate_me(fmu, 10.0, 0.5, [*positions, "n_slack"], rtol=1e-10)
    ref = _cs_reference(fmu, 10.0, 0.5, positions, {}, 1e-12)
    assert run.events == 0 and run.counters["steps"] > 1000
    assert 0 < np.mean(run["n_slack"] > 0) < 1            # it switches slack and taut
    for name in positions:
        error = np.abs(run[name] - ref[name])
        assert np.all(error <= 1e-6 * (np.abs(ref[name]) + 1000.0)), (name, error.max())


@pytest.mark.slow
def test_formation_orbit_in_model_exchange_agrees_with_co_simulation():
    """One orbit (7121 s) of TetheredFormation's default case in Model Exchange, through
    fmpy.simulate_fmu (CVode restarting at events: there are none; output_interval 1 s, so
    that FMPy's 500 CVode steps per output interval suffice) and through the CVode importer,
    both at rtol 1e-6: every body's position agrees with the FMU's own integrator at
    cs_tolerance 1e-12 to 1e-6 of the formation's size (the largest |r_i|, 40 km), the spin
    axis and the triangle's normal to 1e-6. (Velocities carry the tethers' undamped
    elastic ringing, ~5e-4 m/s, whose phase after ~1e5 slack/taut switches no two
    integrators share: they are not compared.) The CPU seconds of each run are printed."""
    decl = declaration("TetheredFormation")
    fmu = fmu_of("TetheredFormation", 2)
    positions = [s.name for s in decl.states if s.name.startswith("r_")]
    attitude = [f"{v}_{k}" for v in ("axis", "normal") for k in (1, 2, 3)]
    orbit = 7121.0
    # 100 s per doStep: at cs_tolerance 1e-12 DOPRI5 takes ~1100 steps per second, and
    # one call may take at most 1e6 steps
    ref = _cs_reference(fmu, orbit, orbit / 71.21, positions + attitude, {}, 1e-12)
    import time

    cpu = time.process_time()
    via_fmpy = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", stop_time=orbit,
                                 output_interval=1.0, relative_tolerance=1e-6,
                                 output=positions + attitude, record_events=False)
    fmpy_cpu = time.process_time() - cpu
    importer = simulate_me(fmu, orbit, orbit / 4, positions + attitude, rtol=1e-6)
    size = max(np.linalg.norm([ref[f"r_{b}_{k}"][-1] for k in (1, 2, 3)])
               for b in ("e1", "e2", "s1", "s2", "s3"))
    for label, final in (("fmpy", {n: via_fmpy[n][-1] for n in positions + attitude}),
                         ("cvode importer", {n: importer[n][-1] for n in positions + attitude})):
        for body in ("e1", "e2", "s1", "s2", "s3"):
            names = [f"r_{body}_{k}" for k in (1, 2, 3)]
            miss = np.linalg.norm([final[n] - ref[n][-1] for n in names])
            assert miss <= 1e-6 * size, (label, body, miss)
        for n in attitude:
            assert abs(final[n] - ref[n][-1]) <= 1e-6, (label, n)
    print(f"one orbit in ME: fmpy {fmpy_cpu:.1f} s, CVode importer {importer.cpu_seconds:.1f} s"
          f" ({importer.counters['steps']} steps) CPU")


@pytest.mark.long
def test_formation_model_exchange_cost_is_bdf_order_not_the_ringing():
    """Why TetheredFormation is expensive in Model Exchange (fmu_src/formation/README.md,
    "Model Exchange"): the tethers' undamped elastic modes sit on the imaginary axis, where
    BDF of orders 3-5 is not stable at large steps. From the pre-tensioned start (no
    initial ringing: the fast velocity part is ~1e-8 m/s, far under the absolute tolerance
    1e-6 m/s) CVode at rtol 1e-6 still fails the error test thousands of times in 600 s;
    with the order held at 2 (A-stable) it fails < 2 % as often and takes under half the
    steps, and both runs end at the same positions (1e-6 of the formation's 40 km) and
    spin axis (1e-6)."""
    decl = declaration("TetheredFormation")
    fmu = fmu_of("TetheredFormation", 2)
    positions = [s.name for s in decl.states if s.name.startswith("r_")]
    names = positions + ["axis_1", "axis_2", "axis_3"]
    runs = {order: simulate_me(fmu, 600.0, 300.0, names, {"pretension_fraction": 1.0},
                               rtol=1e-6, max_order=order) for order in (None, 2)}
    free, held = runs[None].counters, runs[2].counters
    assert free["error_test_failures"] > 5000, free
    assert held["error_test_failures"] < 0.02 * free["error_test_failures"], (free, held)
    assert held["steps"] < 0.5 * free["steps"], (free, held)
    for name in names:
        scale = 4e4 if name in positions else 1.0
        assert abs(runs[2][name][-1] - runs[None][name][-1]) <= 1e-6 * scale, name
