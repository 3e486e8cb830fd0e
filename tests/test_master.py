"""The co-simulation master (issue: co-simulation master, "Tests that must pass")."""

from __future__ import annotations

import math
import subprocess
import sys

import fmpy
import numpy as np
import pytest
import scipy.linalg as sl
from scipy.integrate import solve_ivp

from spintether_fmu.cosim.master import ConfigurationError, Master, SimulationError
from spintether_fmu.cosim.results import Result
from spintether_fmu.cosim.scenario import ScenarioError, load_scenario, run_scenario
from fmu_cases import ALL_FMUS, declaration, fmu_file, horizon, output_sensitivity


@pytest.fixture(scope="module")
def harmonic():
    return fmu_file("test:harmonic")


# -- agreement with FMPy and with the FMU's own Co-Simulation -------------------------------

@pytest.mark.parametrize("case", ALL_FMUS)
def test_master_model_exchange_matches_fmpy_cvode_and_co_simulation(case):
    """The master's ME run (CVode, FMU Jacobian), fmpy.simulate_fmu (CVode) and the
    master's CS run agree on every state to 1e-6 of (|value| + nominal), and on every output
    to 1e-6 of (|value| + 1) plus what the state difference explains (|dy/dx| |dx|)."""
    path = fmu_file(case)
    md = fmpy.read_model_description(str(path))
    stop = horizon(case)[1]
    dt = stop / 40
    params = declaration(case).test_parameters
    recorded = [d.variable.derivative.name for d in md.derivatives] + \
        [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    ref = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=stop,
                            output_interval=dt, relative_tolerance=1e-10, start_values=params,
                            output=recorded)
    runs = {}
    for kind in ("ModelExchange", "CoSimulation"):
        with Master() as m:
            m.add_fmu("m", path, kind=kind, parameters=params)
            runs[kind] = m.run(stop_time=stop, output_interval=dt, rtol=1e-10)
    decl = declaration(case)
    states = [v.name for v in decl.states]
    me_run = runs["ModelExchange"]
    dx = {}
    for other_name, other in (("fmpy", lambda v: np.interp(me_run.time, ref["time"], ref[v])),
                              ("CS", lambda v: runs["CoSimulation"][f"m.{v}"])):
        dx[other_name] = np.array([np.abs(me_run[f"m.{s}"] - other(s)) for s in states])
        for k, var in enumerate(decl.states):
            bound = 1e-6 * (np.abs(me_run[f"m.{var.name}"]) + var.nominal)
            assert np.all(dx[other_name][k] <= bound), (other_name, var.name)
    outputs = [n.split(".", 1)[1] for n in me_run.names
               if n.split(".", 1)[1] not in states and n.split(".", 1)[1] in ref.dtype.names
               and me_run.units[n] is not None]
    outputs = [o for o in outputs if fmpy_var(md, o).causality == "output"]
    _, sens = output_sensitivity(case, {s: me_run.final(f"m.{s}") for s in states}, outputs,
                                 params)
    for i, var in enumerate(outputs):
        for other_name, other in (("fmpy", np.interp(me_run.time, ref["time"], ref[var])),
                                  ("CS", runs["CoSimulation"][f"m.{var}"])):
            diff = np.abs(me_run[f"m.{var}"] - other)
            if me_run.units[f"m.{var}"] == "rad":
                diff = np.minimum(diff, np.abs(diff - 2 * np.pi))
            bound = 1e-6 * (np.abs(other) + 1.0) + 2.0 * sens[i] @ dx[other_name]
            assert np.all(diff <= bound), (other_name, var, float(np.max(diff)))


# -- controllers: sampling, zero-order hold, delay -----------------------------------------

def fmpy_var(md, name):
    return next(v for v in md.modelVariables if v.name == name)


def _discrete_closed_loop(omega, gain, period, n, delay):
    """Exact sampled-data solution of x'' = -omega^2 x + u, u = -gain x(kT) (ZOH),
    optionally applied one sample late."""
    a = np.array([[0.0, 1.0], [-omega ** 2, 0.0]])
    big = sl.expm(np.block([[a, np.array([[0.0], [1.0]])], [np.zeros((1, 3))]]) * period)
    phi, gamma = big[:2, :2], big[:2, 2]
    x = np.array([1.0, 0.0])
    xs, u_prev = [x.copy()], 0.0
    for _ in range(n):
        u_now = -gain * x[0]
        u = u_prev if delay else u_now
        x = phi @ x + gamma * u
        u_prev = u_now
        xs.append(x.copy())
    return np.array(xs)


@pytest.mark.parametrize("delay", [False, True])
@pytest.mark.parametrize("kind", ["ModelExchange", "CoSimulation"])
def test_sampled_proportional_controller_matches_exact_sampled_data_solution(harmonic, kind,
                                                                              delay):
    """A controller with period T sees x exactly at kT and its command holds from kT (or
    from (k+1)T with delay); the closed loop equals the exact discrete-time solution
    to 1e-7."""
    omega, gain, period, n = 2.0, 1.5, 0.1, 50
    seen = []

    def control(t, y):
        seen.append((t, y["x"]))
        return {"u": -gain * y["x"]}

    with Master() as m:
        m.add_fmu("osc", harmonic, kind=kind, parameters={"omega": omega})
        m.add_controller(control, measurements={"x": "osc.x"}, commands={"u": "osc.u"},
                         period=period, delay=delay, name="p")
        result = m.run(stop_time=n * period, output_interval=period, rtol=1e-11)
    exact = _discrete_closed_loop(omega, gain, period, n, delay)
    times = np.array([t for t, _ in seen])
    assert np.allclose(times, np.arange(n + 1) * period, rtol=0, atol=1e-12)
    np.testing.assert_allclose([x for _, x in seen], exact[:, 0], atol=1e-7)
    np.testing.assert_allclose(result["osc.x"], exact[:, 0], atol=1e-7)
    np.testing.assert_allclose(result["osc.v"], exact[:, 1], atol=1e-7)
    log = result.controllers["p"]
    assert len(log.times) == n + 1 and log.commands["u"][0] == -gain


def test_unchanged_commands_do_not_restart_the_solver(harmonic):
    """CVode is re-initialized only where an input changes: a constant command costs one
    restart, not one per sample."""
    with Master() as m:
        m.add_fmu("osc", harmonic, parameters={"x_event": 10.0})   # no state events
        m.add_controller(lambda t, y: {"u": 0.25}, ["osc.x"], ["osc.u"], period=0.01)
        result = m.run(stop_time=5.0, output_interval=0.5)
    assert result.metadata["fmus"]["osc"]["cvode_restarts"] == 1
    assert result.metadata["controllers"]["controller"]["samples"] == 501


# -- state events ---------------------------------------------------------------------------

@pytest.mark.parametrize("c", [0.5, -0.3])
def test_state_events_are_located_to_tolerance(harmonic, c):
    """x = cos(omega t) crosses x_event = c at t = (±acos(c) + 2 pi k)/omega: every
    crossing is found, located to 1e-8."""
    omega, stop = 1.3, 20.0
    with Master() as m:
        m.add_fmu("osc", harmonic, parameters={"omega": omega, "x_event": c})
        result = m.run(stop_time=stop, output_interval=1.0, rtol=1e-10)
    found = np.array([e.time for e in result.events if e.kind.startswith("state event")])
    base = math.acos(c)
    expected = sorted(t for k in range(10) for t in ((base + 2 * math.pi * k) / omega,
                                                      (2 * math.pi * (k + 1) - base) / omega)
                      if t < stop)
    assert len(found) == len(expected)
    np.testing.assert_allclose(found, expected, atol=1e-8)


# -- connected FMUs -------------------------------------------------------------------------

@pytest.mark.long
def test_connected_fmus_converge_to_the_coupled_solution_at_first_order(harmonic):
    """osc1.x_out -> osc2.u with inputs held over each communication step: the error
    against the monolithic coupled ODE falls like the communication step (ZOH)."""
    w1, w2, stop = 1.0, 1.7, 6.0
    exact = solve_ivp(lambda t, y: [y[1], -w1 ** 2 * y[0], y[3], -w2 ** 2 * y[2] + y[0]],
                      (0, stop), [1, 0, 1, 0], rtol=1e-12, atol=1e-12).y[2, -1]
    errors = []
    for step in (0.02, 0.01, 0.005):
        with Master() as m:
            m.add_fmu("a", harmonic, kind="CoSimulation", parameters={"omega": w1})
            m.add_fmu("b", harmonic, parameters={"omega": w2})
            m.connect("a.x_out", "b.u")
            r = m.run(stop_time=stop, output_interval=0.5, communication_step=step, rtol=1e-11)
        errors.append(abs(r.final("b.x") - exact))
    ratios = [errors[k] / errors[k + 1] for k in range(2)]
    assert all(1.8 < q < 2.2 for q in ratios), (errors, ratios)


# -- bad input fails clearly ----------------------------------------------------------------

def test_unknown_names_fail_naming_the_problem(harmonic):
    m = Master()
    m.add_fmu("osc", harmonic)
    with pytest.raises(ConfigurationError, match="no variable 'xx'"):
        m.add_controller(lambda t, y: {}, ["osc.xx"], ["osc.u"], period=0.1)
    with pytest.raises(ConfigurationError, match="no variable 'nope'"):
        m.add_fmu("osc2", harmonic, parameters={"nope": 1.0})
    with pytest.raises(ConfigurationError, match="neither an FMU file nor one of our models"):
        m.add_fmu("x", "NoSuchModel")
    with pytest.raises(ConfigurationError, match="not an input"):
        m.add_controller(lambda t, y: {}, ["osc.x"], ["osc.energy"], period=0.1)
    m.close()


def test_connecting_output_to_output_is_refused(harmonic):
    m = Master()
    m.add_fmu("a", harmonic)
    m.add_fmu("b", harmonic)
    with pytest.raises(ConfigurationError, match="b.energy is output, not an input"):
        m.connect("a.x_out", "b.energy")
    with pytest.raises(ConfigurationError, match="is an input, not an output"):
        m.connect("a.u", "b.u")
    m.close()


def test_parameter_out_of_range_names_variable_and_range(harmonic):
    with Master() as m:
        m.add_fmu("osc", harmonic, parameters={"omega": -2.0})
        with pytest.raises(ConfigurationError, match=r"omega = -2 is invalid.*\(0, 1e\+150\]"):
            m.run(stop_time=1.0)


def test_controller_that_raises_keeps_the_partial_result(harmonic):
    def control(t, y):
        if t > 0.55:
            raise ValueError("sensor saturated")
        return {"u": 0.0}

    with Master() as m:
        m.add_fmu("osc", harmonic)
        m.add_controller(control, ["osc.x"], ["osc.u"], period=0.1, name="flaky")
        with pytest.raises(SimulationError, match="controller 'flaky' raised at t = 0.6") as err:
            m.run(stop_time=2.0, output_interval=0.1)
    partial = err.value.result
    assert partial.status == "failed" and partial.failure["source"] == "flaky"
    assert partial.time[-1] == pytest.approx(0.5) and len(partial.time) == 6
    np.testing.assert_allclose(partial["x"], np.cos(partial.time), atol=1e-6)


def test_controller_returning_nan_or_unknown_command_is_reported(harmonic):
    with Master() as m:
        m.add_fmu("osc", harmonic)
        m.add_controller(lambda t, y: {"u": float("nan")}, ["osc.x"], ["osc.u"], period=0.1)
        r = m.run(stop_time=1.0, on_failure="return")
        assert r.status == "failed" and "u = nan" in r.failure["reason"]
    with Master() as m:
        m.add_fmu("osc", harmonic)
        m.add_controller(lambda t, y: {"current": 1.0}, ["osc.x"], ["osc.u"], period=0.1)
        r = m.run(stop_time=1.0, on_failure="return")
        assert "unknown commands ['current']" in r.failure["reason"]


@pytest.mark.long
def test_fmu_failing_midway_keeps_partial_result_and_reports_time(harmonic):
    """A state leaving the model's domain (|x| > x_limit) stops the run with the FMU's
    reason, the time reached, and everything recorded before it."""
    with Master() as m:
        m.add_fmu("osc", harmonic, parameters={"x_limit": 2.0})
        m.add_controller(lambda t, y: {"u": 5.0}, ["osc.x"], ["osc.u"], period=0.5)
        r = m.run(stop_time=10.0, output_interval=0.1, on_failure="return")
    assert r.status == "failed" and r.failure["source"] == "osc"
    assert "x_limit" in r.failure["reason"]
    # x = 1.25 - 0.25 cos t? no: x'' = -x + 5 -> x = 5 - 4 cos t reaches 2 at t = acos(3/4)
    t_limit = math.acos(0.75)
    assert r.failure["time"] == pytest.approx(t_limit, abs=1e-3)
    assert r.time[-1] <= t_limit and len(r.time) >= 7


# -- results --------------------------------------------------------------------------------

def test_results_round_trip_through_csv_and_npz(harmonic, tmp_path):
    with Master() as m:
        m.add_fmu("osc", harmonic)
        m.add_controller(lambda t, y: {"u": -y["x"]}, ["osc.x"], ["osc.u"], period=0.2)
        r = m.run(stop_time=2.0, output_interval=0.1)
    csv = fmpy.util.read_csv(str(r.to_csv(tmp_path / "r.csv")))
    np.testing.assert_array_equal(csv["osc.x"], r["osc.x"])
    loaded = Result.load(r.save(tmp_path / "r.npz"))
    np.testing.assert_array_equal(loaded["x"], r["x"])
    assert loaded.units == r.units and loaded.metadata["rtol"] == r.metadata["rtol"]
    assert loaded.controllers["controller"].commands["u"] == \
        r.controllers["controller"].commands["u"]
    assert r.max("x", after=1.0) == pytest.approx(np.max(r["x"][r.time >= 1.0]))


def test_instances_are_reused_across_runs(harmonic):
    """A second run resets the same instance (no new extraction or instantiation) and
    gives the same result."""
    with Master() as m:
        m.add_fmu("osc", harmonic)
        first = m.run(stop_time=3.0)
        inst = m.nodes["osc"].inst
        second = m.run(stop_time=3.0)
        assert m.nodes["osc"].inst is inst
    np.testing.assert_array_equal(first["x"], second["x"])


# -- scenarios ------------------------------------------------------------------------------

SCENARIO = """
[simulation]
stop_time = 4.0
output_interval = 0.1
rtol = 1e-9

[fmu.osc]
path = "{fmu}"
parameters = {{ omega = 2.0 }}

[controller.damper]
class = "spintether_fmu.controllers.baselines:LinearFeedback"
period = 0.05
measurements = {{ v = "osc.v" }}
commands = {{ u = "osc.u" }}
options = {{ gains = {{ v = -1.0 }} }}

[plot]
variables = ["osc.x", "osc.u"]
"""


@pytest.mark.long
def test_scenario_runs_from_the_command_line(harmonic, tmp_path):
    path = tmp_path / "damped.toml"
    path.write_text(SCENARIO.format(fmu=harmonic))
    out = subprocess.run([sys.executable, "-m", "spintether_fmu", "run", str(path),
                          "--out", str(tmp_path / "out"), "--plot"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    for suffix in (".csv", ".npz", ".png"):
        assert (tmp_path / "out" / f"damped{suffix}").is_file()
    r = Result.load(tmp_path / "out" / "damped.npz")
    assert abs(r.final("osc.x")) < 0.5 * abs(r.at("osc.x", 0.0))   # the damping works


@pytest.mark.parametrize("typo, message", [
    ("stop_time = 4.0", "missing stop_time"),
    ("output_interval", "unknown key 'output_intervall' (did you mean 'output_interval'?)"),
    ("class = \"spintether_fmu.controllers.baselines:LinearFeedback\"",
     "has no 'LinearFeedbak' (did you mean 'LinearFeedback'?)"),
    ("measurements = {{ v = \"osc.v\" }}", "no variable 'vv'"),
])
def test_scenario_typos_are_named(harmonic, tmp_path, typo, message):
    text = SCENARIO.format(fmu=harmonic)
    original = typo.replace("{{", "{").replace("}}", "}")
    broken = {"stop_time = 4.0": "",
              "output_interval": "output_intervall",
              "class = \"spintether_fmu.controllers.baselines:LinearFeedback\"":
                  "class = \"spintether_fmu.controllers.baselines:LinearFeedbak\"",
              "measurements = {{ v = \"osc.v\" }}": "measurements = { v = \"osc.vv\" }"}[typo]
    assert original in text
    path = tmp_path / "typo.toml"
    path.write_text(text.replace(original, broken, 1))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path).close()
    assert message in str(err.value) and "typo.toml" in str(err.value)


def test_scenario_from_pytest_helper(harmonic, tmp_path):
    """Scripted controller-in-the-loop test: run a scenario and assert on the result."""
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(fmu=harmonic))
    result = run_scenario(path)
    assert result.max("osc.x", after=3.0, absolute=True) < 0.2
