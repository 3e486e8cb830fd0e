"""Issue 13 ("How to work"): every public entry fuzzed with hostile values — wrong types,
NaN/Inf, huge/negative/zero values, empty strings, numpy oddities — one keyword at a time
(the others valid), and combinations of command-line arguments.

Oracle (tests/fuzz/hostile_values.py): within a time bound the call returns, or raises one
of the entry's documented error types with a message naming the bad input; a hang, any
other exception or a message that does not name the input fails. The command line must
exit 0, 1, 2 or 130 with no traceback.

Default suite: a few dozen examples per entry (marked ``long``); scripts/fuzz_long.py
--api runs thousands (``SPINTETHER_FUZZ_EXAMPLES``).
"""

from __future__ import annotations

import json
import math
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz.hostile_values import cli_value, check_call, examples, hostile
from spintether_fmu.cosim.master import ConfigurationError, Master, SimulationError
from spintether_fmu.cosim.stability import ConvergenceError, FlowError, linearize, \
    periodic_orbit
from spintether_fmu.cosim.sweep import sweep
from fmu_cases import fmu_file

HARMONIC = fmu_file("test:harmonic")
pytestmark = pytest.mark.long
_SETTINGS = dict(deadline=None, suppress_health_check=list(HealthCheck), derandomize=False)


# ---- Master ---------------------------------------------------------------------------------

_ADD_FMU = {"name": ("osc", ("name",)), "fmu": (HARMONIC, ("fmu", "FMU", "model")),
            "kind": ("CoSimulation", ("kind",)), "solver": ("bdf", ("solver",)),
            "jacobian": (True, ("jacobian",)), "max_step": (math.inf, ("max_step",)),
            "parameters": ({"omega": 1.0}, ("parameters", "osc.omega", "omega"))}


@settings(max_examples=examples(60), **_SETTINGS)
@given(key=st.sampled_from(sorted(_ADD_FMU)), value=hostile, inner=st.booleans())
def test_master_add_fmu_keywords(key, value, inner):
    """Master.add_fmu: ConfigurationError naming the keyword (or the parameter)."""
    kwargs = {k: v for k, (v, _) in _ADD_FMU.items()}
    kwargs[key] = {"omega": value} if key == "parameters" and inner else value
    with Master() as m:
        check_call(lambda: m.add_fmu(**kwargs), (ConfigurationError,), _ADD_FMU[key][1],
                   what=f"add_fmu({key}={value!r})")


_ADD_CONTROLLER = {"controller": (lambda t, y: {"u": 0.0}, ("controller",)),
                   "measurements": ({"x": "osc.x"}, ("measurements", "osc", "variable")),
                   "commands": ({"u": "osc.u"}, ("commands", "osc", "variable")),
                   "period": (0.1, ("period",)), "delay": (False, ("delay",)),
                   "name": ("c", ("name",))}


@settings(max_examples=examples(60), **_SETTINGS)
@given(key=st.sampled_from(sorted(_ADD_CONTROLLER)), value=hostile, inner=st.booleans())
def test_master_add_controller_and_connect_keywords(key, value, inner):
    """Master.add_controller and connect: ConfigurationError naming the keyword."""
    kwargs = {k: v for k, (v, _) in _ADD_CONTROLLER.items()}
    if key in ("measurements", "commands") and inner:
        value = {"x" if key == "measurements" else "u": value}
    kwargs[key] = value
    with Master() as m:
        m.add_fmu("osc", HARMONIC, kind="CoSimulation")
        m.add_fmu("other", HARMONIC, kind="CoSimulation")
        check_call(lambda: m.add_controller(**kwargs), (ConfigurationError,),
                   _ADD_CONTROLLER[key][1], what=f"add_controller({key}={value!r})")
        check_call(lambda: m.connect(value, "other.u"), (ConfigurationError,),
                   ("reference", "osc", "other", "variable"), what=f"connect({value!r})")


_RUN = {"stop_time": (0.5, ("stop_time",)), "start_time": (0.0, ("start_time", "stop_time")),
        "output_interval": (0.1, ("output_interval", "communication points", "would record")),
        "outputs": (["osc.x"], ("outputs", "reference", "variable")),
        "rtol": (1e-6, ("rtol",)),
        "communication_step": (0.1, ("communication_step", "communication points")),
        "progress": (False, ("progress",)), "on_failure": ("raise", ("on_failure",)),
        "controller_timeout": (None, ("controller_timeout",))}


class _WallClockLimit:
    """Ends a run that a hostile but valid value made long (stop_time = 1e300): raises
    after 2 s of wall time (the run then fails with its partial result)."""

    period = 0.1

    def reset(self, t0):
        import time

        self.start = time.monotonic()

    def step(self, t, y):
        import time

        if time.monotonic() - self.start > 2.0:
            raise RuntimeError("wall-clock limit of the fuzz test")
        return {"u": 0.0}


@settings(max_examples=examples(80), **_SETTINGS)
@given(key=st.sampled_from(sorted(_RUN)), value=hostile)
def test_master_run_keywords(key, value):
    """Master.run: ConfigurationError naming the keyword, or a completed (or failed, with
    its partial result) run."""
    kwargs = {k: v for k, (v, _) in _RUN.items()}
    kwargs[key] = value
    with Master() as m:
        m.add_fmu("osc", HARMONIC, kind="CoSimulation")
        m.add_fmu("other", HARMONIC, kind="CoSimulation")
        m.connect("osc.x_out", "other.u")
        m.add_controller(_WallClockLimit(), {"x": "osc.x"}, {"u": "osc.u"}, period=0.1)
        out = check_call(lambda: m.run(**kwargs), (ConfigurationError, SimulationError),
                         _RUN[key][1] + ("run failed",), what=f"run({key}={value!r})")
    if isinstance(out, SimulationError):
        assert out.result.status == "failed"


# ---- sweep, periodic_orbit, linearize ---------------------------------------------------------------

def _point_problem(point, seed):
    return {"value": sum(point.values())}, seed


_SWEEP = {"problem": (_point_problem, ("problem",)),
          "chains": ([[{"a": 1.0}, {"a": 2.0}]], ("chain", "axis")),
          "along": (None, ("along", "axis", "chain")), "workers": (0, ("workers",)),
          "timeout": (None, ("timeout",)), "start_method": (None, ("start_method",))}


@settings(max_examples=examples(60), **_SETTINGS)
@given(key=st.sampled_from(sorted(_SWEEP)), value=hostile, axes=st.booleans())
def test_sweep_keywords(key, value, axes):
    """sweep: TypeError/ValueError naming the keyword before any worker starts, or one
    record per point."""
    kwargs = {k: v for k, (v, _) in _SWEEP.items()}
    if key == "chains" and axes:
        value = {"a": value}
    elif key == "along":
        kwargs["chains"] = {"a": [1.0, 2.0], "b": [0.0]}
    kwargs[key] = value
    if key == "workers" and isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        if value > 0:
            kwargs["workers"] = 1           # a real pool, bounded by the chains
    out = check_call(lambda: sweep(kwargs.pop("problem"), kwargs.pop("chains"), **kwargs),
                     (TypeError, ValueError), _SWEEP[key][1], what=f"sweep({key}={value!r})")
    if not isinstance(out, Exception):
        assert len(out.records) == len(out.points)


_ORBIT = {"period": (2 * math.pi, ("period",)), "guess": ([1.0, 0.0], ("guess",)),
          "symmetry": (None, ("symmetry",)), "t0": (0.0, ("t0",)),
          "parameters": ({"zeta": 0.1}, ("parameters", "zeta")),
          "inputs": ({"u": 0.0}, ("inputs", "u")), "tol": (1e-9, ("tol",)),
          "max_iter": (10, ("max_iter",)), "jacobian": (None, ("jacobian",)),
          "scheme": ("central", ("scheme",)), "tolerance": (1e-9, ("tolerance",)),
          "fixed_step": (None, ("fixed_step",)), "fd_step": (None, ("fd_step",))}


@settings(max_examples=examples(60), **_SETTINGS)
@given(key=st.sampled_from(sorted(_ORBIT)), value=hostile)
def test_periodic_orbit_keywords(key, value):
    """periodic_orbit (the damped oscillator's orbit is its rest point): ValueError/
    TypeError naming the keyword, ConvergenceError or FlowError, or an orbit."""
    kwargs = {k: v for k, (v, _) in _ORBIT.items()}
    kwargs[key] = value
    check_call(lambda: periodic_orbit(HARMONIC, kwargs.pop("period"), kwargs.pop("guess"),
                                      **kwargs),
               (ValueError, TypeError, ConvergenceError, FlowError),
               _ORBIT[key][1] + ("converge", "failed", "Newton"),
               what=f"periodic_orbit({key}={value!r})")


_LINEARIZE = {"x": (None, ("x",)), "u": ({"u": 0.0}, ("u",)), "t": (0.0, ("t",)),
              "parameters": ({"omega": 2.0}, ("parameters", "omega")),
              "inputs": (["u"], ("inputs",)), "outputs": (["energy"], ("outputs",))}


@settings(max_examples=examples(60), **_SETTINGS)
@given(key=st.sampled_from(sorted(_LINEARIZE)), value=hostile)
def test_linearize_keywords(key, value):
    """linearize: ValueError/TypeError naming the keyword, or a linearization."""
    kwargs = {k: v for k, (v, _) in _LINEARIZE.items()}
    kwargs[key] = value
    check_call(lambda: linearize(HARMONIC, **kwargs), (ValueError, TypeError),
               _LINEARIZE[key][1], what=f"linearize({key}={value!r})")


# ---- controllers' constructors -----------------------------------------------------------------------

def _controllers():
    from spintether_fmu.controllers.baselines import (ConstantCommand, EnergyCurrentModulation,
                                                      LinearFeedback)
    from spintether_fmu.controllers.lqr import PeriodicOrbitLQR, SpinAxisLQR
    from spintether_fmu.controllers.maneuver import ManeuverMPC, SpinningManeuver
    from spintether_fmu.controllers.mpc import LTVQP, CurrentMPC

    # the spin-hold scenario's design point, on the averaged plant with a coarse grid
    spin = {"inclination": 0.8726646259971648, "eccentricity": 0.2, "spin_rate": 30.0,
            "theta_ref": 0.0, "beta_ref": 1.2217304763960306, "plant": "averaged",
            "updates_per_orbit": 16, "inputs": ["current_cos2phi", "current_sin2phi"]}
    return {
        "ConstantCommand": (ConstantCommand, {"values": {"u": 1.0}, "period": 0.1}),
        "LinearFeedback": (LinearFeedback, {"gains": {"x": -1.0}, "command": "u",
                                            "offset": 0.0, "limit": 1.0, "period": 0.1}),
        "EnergyCurrentModulation": (EnergyCurrentModulation, {
            "nominal": 0.5, "gain": 1.0, "p_ref": 1.0, "low": 0.0, "high": 1.0,
            "command": "eps1", "period": 0.05}),
        "SpinAxisLQR": (SpinAxisLQR, {**spin, "pointing_scale": 0.02, "spin_rate_scale": 0.0,
                                      "current_scale": None, "substeps": 1,
                                      "slew_rate_limit": None, "current_limit": 10.0,
                                      "nominal_current": 0.0, "samples_per_spin": 8}),
        "CurrentMPC": (CurrentMPC, {**spin, "horizon": 4, "first_iterations": 1,
                                    "polygon_sides": 8, "slew_rate_limit": None,
                                    "qp_solver": "daqp", "daqp": None, "osqp": None}),
        "PeriodicOrbitLQR": (PeriodicOrbitLQR, {
            "model": "OneBarTether", "parameters": {"inclination": 0.5},
            "nominal": {"eps": 0.1}, "bounds": {"eps": [0.0, 0.2]}, "samples": 16,
            "substeps": 1, "orbit_period": 2 * math.pi, "state_scales": None,
            "input_scales": None, "symmetry": None, "fixed_inputs": None,
            "orbit_step": None}),
        "LTVQP": (LTVQP, {"n": 2, "m": 1, "N": 3, "Q": np.eye(2), "R": np.eye(1),
                          "G": np.ones((1, 1)), "g": np.ones(1), "solver": "daqp"}),
        "SpinningManeuver": (SpinningManeuver, {
            "element": "a", "sign": -1.0, "current_limit": 1.0, "hold": None,
            "normal": "optimal", "orbit": {"inclination0": 1.0}, "spin_rate": 20.0,
            "period": 0.05, "attitude_share": 0.3, "attitude": None, "samples": 36}),
        "ManeuverMPC": (ManeuverMPC, {
            **{k: v for k, v in spin.items() if k != "inputs"}, "horizon": 4,
            "thrust_orbit": lambda nu: np.array([0.0, 1.0, 0.0]), "thrust_sign": -1.0,
            "thrust_scale": None, "phases": 12}),
    }


_CHEAP = ["ConstantCommand", "LinearFeedback", "EnergyCurrentModulation", "LTVQP"]
_DESIGNS = ["SpinAxisLQR", "CurrentMPC", "PeriodicOrbitLQR", "SpinningManeuver",
            "ManeuverMPC"]


def test_the_constructor_fuzz_knows_every_controller():
    """Every public class of spintether_fmu.controllers with a constructor of its own (the
    controllers, the QP) is fuzzed below, so a new controller is covered (or this fails)."""
    import importlib
    import inspect
    import pkgutil

    import spintether_fmu.controllers as package

    public = set()
    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name)
            if inspect.isclass(obj) and not inspect.isabstract(obj) and \
                    obj.__module__ == module.__name__ and \
                    (hasattr(obj, "step") or hasattr(obj, "solve")):   # not result records
                public.add(name)
    assert public <= set(_controllers()), sorted(public - set(_controllers()))


def _fuzz_constructor(name, key, value):
    cls, kwargs = _controllers()[name]
    kwargs = dict(kwargs, **{key: value})
    # a design that fails at valid inputs says so, with the design point
    check_call(lambda: cls(**kwargs), (ValueError, TypeError), (key, "design"), seconds=60,
               what=f"{name}({key}={value!r})")


@pytest.mark.parametrize("name, key, value", [
    ("SpinAxisLQR", "current_scale", 1e200), ("SpinAxisLQR", "current_scale", 1e-200),
    ("SpinAxisLQR", "pointing_scale", 1e200), ("SpinAxisLQR", "current_limit", 1e-200),
    ("CurrentMPC", "pointing_scale", 1e-200),
    ("PeriodicOrbitLQR", "state_scales", 1e200), ("PeriodicOrbitLQR", "input_scales", 1e-200),
    ("ManeuverMPC", "thrust_scale", 1e200), ("ManeuverMPC", "thrust_scale", 1e-200),
])
def test_cost_scales_whose_weight_is_not_a_double_are_refused_by_name(name, key, value):
    """Every Bryson scale of the controllers (weight 1/scale²) that overflows or underflows
    the double is a ValueError naming the keyword, with no numpy RuntimeWarning or Python
    OverflowError/ZeroDivisionError first (CI's warning summary showed one such overflow
    from the fuzzer in SpinAxisLQR, then one in PeriodicOrbitLQR)."""
    import warnings

    cls, kwargs = _controllers()[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ValueError, match=key):
            cls(**dict(kwargs, **{key: value}))


@settings(max_examples=examples(80), **_SETTINGS)
@given(data=st.data(), value=hostile)
def test_simple_controllers_constructor_keywords(data, value):
    """ConstantCommand, LinearFeedback, EnergyCurrentModulation, LTVQP: ValueError or
    TypeError naming the keyword, or a controller."""
    name = data.draw(st.sampled_from(_CHEAP))
    key = data.draw(st.sampled_from(sorted(_controllers()[name][1])))
    _fuzz_constructor(name, key, value)


@settings(max_examples=examples(25), **_SETTINGS)
@given(data=st.data(), value=hostile)
def test_designing_controllers_constructor_keywords(data, value):
    """SpinAxisLQR, CurrentMPC, PeriodicOrbitLQR (a design of seconds when accepted):
    ValueError or TypeError naming the keyword, or a controller, within 60 s."""
    name = data.draw(st.sampled_from(_DESIGNS))
    key = data.draw(st.sampled_from(sorted(_controllers()[name][1])))
    _fuzz_constructor(name, key, value)


# ---- scenario keys ------------------------------------------------------------------------------------

_BASE_SCENARIO = {
    "simulation": {"stop_time": 0.5, "start_time": 0.0, "output_interval": 0.1, "rtol": 1e-6,
                   "communication_step": 0.1, "outputs": ["osc.x"], "controller_timeout": 5.0},
    "fmu": {"osc": {"path": str(HARMONIC), "kind": "CoSimulation", "solver": "bdf",
                    "jacobian": True, "max_step": 1.0, "parameters": {"omega": 1.0}}},
    "controller": {"c": {"class": "spintether_fmu.controllers.baselines:ConstantCommand",
                         "period": 0.1, "delay": False, "measurements": {"x": "osc.x"},
                         "commands": {"u": "osc.u"},
                         "options": {"values": {"u": 0.0}, "period": 0.1}}},
    "plot": {"variables": ["osc.x"], "time_scale": 1.0, "time_label": "s", "title": "t"},
}
_KEYS = [("simulation", k) for k in _BASE_SCENARIO["simulation"]] + \
        [("fmu", "osc", k) for k in _BASE_SCENARIO["fmu"]["osc"]] + \
        [("fmu", "osc", "parameters", "omega")] + \
        [("controller", "c", k) for k in _BASE_SCENARIO["controller"]["c"]] + \
        [("controller", "c", "options", "values")] + \
        [("plot", k) for k in _BASE_SCENARIO["plot"]]
_toml_value = st.one_of(st.sampled_from(["", " ", "abc", "1.0", "50 deg", "45DEG", "nan", True,
                                         False, 0, -1, 0.0, -1.0, math.nan, math.inf, -math.inf,
                                         1e308, 10**18, [], {}, [1.0], {"a": 1}, ["osc.nosuch"],
                                         "osc.nosuch", "builtins:object", "math:pi"]),
                        st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))


@settings(max_examples=examples(80), **_SETTINGS)
@given(path=st.sampled_from(_KEYS), value=_toml_value)
def test_every_scenario_key(path, value, tmp_path_factory):
    """Each scenario key (one at a time, the rest valid): a ScenarioError naming the file
    and the key, or a run that completes (or fails with its partial result)."""
    import copy
    import tomllib

    from spintether_fmu.cosim.scenario import Scenario, ScenarioError

    data = copy.deepcopy(_BASE_SCENARIO)
    table = data
    for part in path[:-1]:
        table = table[part]
    table[path[-1]] = value
    file = tmp_path_factory.mktemp("scn") / "fuzzed.toml"
    file.write_text("")       # named in messages
    names = (path[-1], path[-2]) if len(path) > 1 else (path[-1],)

    def load_and_run():
        scenario = Scenario(tomllib.loads(_dump(data)), file)
        try:
            return scenario.run(on_failure="return")
        finally:
            scenario.close()

    out = check_call(load_and_run, (ScenarioError,), names, what=f"{path} = {value!r}")
    if isinstance(out, ScenarioError):
        assert str(file) in str(out)


def _dump(data) -> str:
    """TOML text of a nested dict (enough for these tables; NaN/Inf as TOML's nan/inf)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return "nan" if v != v else ("inf" if v == math.inf else "-inf" if v == -math.inf
                                          else repr(v))
        if isinstance(v, int):
            return str(v)
        if isinstance(v, str):
            # JSON's escapes are TOML's (DEL is a control character to TOML only)
            return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f'"{k}" = {value(x)}' for k, x in v.items()) + "}"
        raise TypeError(v)

    lines = []

    def table(prefix, t):
        scalars = {k: v for k, v in t.items() if not (isinstance(v, dict) and prefix.count(".") < 1
                                                      and k in ("osc", "c"))}
        lines.append(f"[{prefix}]")
        lines.extend(f'"{k}" = {value(v)}' for k, v in scalars.items())
        for k, v in t.items():
            if k not in scalars:
                table(f"{prefix}.{k}", v)

    for name, t in data.items():
        table(name, t)
    return "\n".join(lines) + "\n"


# ---- the command line ---------------------------------------------------------------------------------

_OPTIONS = {
    "list": [["-v"]],
    "build": [["MODEL"], ["--out", "V"], ["--force"], ["--fmi-version", "V"]],
    "run": [["SCENARIO"], ["--out", "V"], ["--plot"], ["--controller-timeout", "V"]],
    "stability": [["MODEL"], ["--set", "V"], ["--sweep", "V"], ["--along", "V"],
                  ["--workers", "V"], ["--timeout", "V"], ["--scheme", "V"], ["--step", "V"],
                  ["--orbits", "V"], ["--starts", "V"], ["--steps", "V"], ["--out", "V"],
                  ["--scheduler", "V"]],
    "reproduce": [["--out", "V"], ["--full"], ["--sections", "V"], ["--no-progress"]],
    "bench": [["--quick"], ["--out", "V"], ["--only", "V"], ["--checkout", "V"]],
    "demo": [["--out", "V"]],
    "maneuver optimal": [["--inclination", "V"], ["--element", "V"], ["--plot", "V"],
                         ["--altitude", "V"], ["--length", "V"], ["--current", "V"]],
    "maneuver table": [["--inclinations", "V"], ["--elements", "V"], ["--plot", "V"],
                       ["--altitude", "V"], ["--length", "V"], ["--current", "V"]],
    "maneuver closed-loop": [["--orbits", "V"], ["--scenarios", "V"]],
    "docs": [["--out", "V"], ["--lenient"]],
}


def _parser_options() -> dict[str, set[str]]:
    """Every (sub)command of the real parser and its option strings."""
    import argparse

    from spintether_fmu.app.cli import build_parser

    out = {}

    def walk(parser, prefix):
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs:
            out[prefix] = [set(a.option_strings) for a in parser._actions
                           if a.option_strings and "--help" not in a.option_strings]
            return
        for name, sub in subs[0].choices.items():
            walk(sub, f"{prefix} {name}".strip())

    walk(build_parser(), "")
    return out


def test_the_cli_fuzz_knows_every_subcommand_and_option():
    """The fuzz below draws from _OPTIONS: it must list every subcommand and every option
    of the real parser, so a new command or option is fuzzed too (or this fails)."""
    real = _parser_options()
    listed = {cmd: {p for opt in opts for p in opt if p.startswith("-")}
              for cmd, opts in _OPTIONS.items()}
    assert set(listed) == set(real)
    for cmd, actions in real.items():
        missing = [sorted(a) for a in actions if not a & listed[cmd]]
        assert not missing, (cmd, missing)


@pytest.fixture
def fake_work(monkeypatch, tmp_path):
    """The commands' heavy work replaced by recorders: the fuzz checks the arguments."""
    import runpy

    from spintether_fmu import registry
    from spintether_fmu.app import demo, report
    from spintether_fmu.cosim import formation_stability, stability, sweep as sweep_module
    from spintether_fmu.cosim import tether_stability

    calls = []

    def record(name, value=None):
        def fake(*args, **kwargs):
            calls.append(name)
            return value(*args, **kwargs) if callable(value) else value
        return fake

    class FakeMap:
        def __init__(self, *args, **kwargs):
            calls.append("SpinPlaneMap")

        def fixed_points(self, starts):
            return []

    def fake_sweep(problem, chains, **kwargs):
        calls.append("sweep")
        points = [p for c in chains for p in c]
        return sweep_module.SweepResult(points, [{"status": "failed", "error": "fake"}
                                                 for _ in points], chains, 0.0, 1, "fake")

    monkeypatch.setattr(registry, "fmu_path", record("fmu_path", lambda *a, **k: tmp_path))
    monkeypatch.setattr(sweep_module, "sweep", fake_sweep)
    monkeypatch.setattr(tether_stability, "SpinPlaneMap", FakeMap)
    def fails(*args, **kwargs):
        raise RuntimeError("fake analysis")

    monkeypatch.setattr(formation_stability, "formation_floquet", record("formation", fails))
    monkeypatch.setattr(stability, "linearize", record("linearize", fails))
    monkeypatch.setattr(report, "reproduce", record("reproduce", tmp_path / "report.md"))
    monkeypatch.setattr(demo, "run_demo", record("demo"))
    monkeypatch.setattr(runpy, "run_path", record("bench"))
    from spintether_fmu.app import cli
    monkeypatch.setattr(cli, "run_benchmarks", record("bench", 0))
    from spintether_fmu.app import docs, maneuver
    monkeypatch.setattr(docs, "build_docs", record("docs", tmp_path / "index.html"))
    from spintether_fmu.cosim import maneuvering
    monkeypatch.setattr(maneuvering, "sample_orbit", record("sample_orbit", fails))
    monkeypatch.setattr(maneuvering, "performance_table", record("table", fails))
    monkeypatch.setattr(maneuver, "closed_loop", record("closed_loop", fails))
    scenario = tmp_path / "ok.toml"
    scenario.write_text(textwrap.dedent(f"""
        [simulation]
        stop_time = 0.3
        [fmu.osc]
        path = "{HARMONIC}"
        kind = "CoSimulation"
        """))
    monkeypatch.chdir(tmp_path)
    return calls, scenario


@settings(max_examples=examples(150), **_SETTINGS)
@given(data=st.data())
def test_every_subcommand_with_hostile_arguments(data, fake_work, capsys):
    """Random argument lists of every subcommand: exit status 0, 1, 2 (usage, one line) or
    130, never a traceback, never a hang; the heavy work is faked, so what is checked is
    that bad arguments are refused before it starts."""
    from spintether_fmu.app.cli import main

    calls, scenario = fake_work
    command = data.draw(st.sampled_from(sorted(_OPTIONS)))
    argv = command.split()
    for option in data.draw(st.lists(st.sampled_from(_OPTIONS[command]), max_size=4)):
        for part in option:
            if part == "V":
                argv.append(data.draw(cli_value))
            elif part == "MODEL":
                argv.append(data.draw(st.one_of(st.sampled_from(
                    ["TwoBarTether", "OneBarTether", "SpinPlaneAveraged", "SpinningTether",
                     "TetheredFormation"]), cli_value)))
            elif part == "SCENARIO":
                argv.append(data.draw(st.sampled_from([str(scenario), "missing.toml", ""])))
            else:
                argv.append(part)
    if command == "stability" and (len(argv) < 2 or argv[1].startswith("-")):
        argv.insert(1, "TwoBarTether")
    capsys.readouterr()

    def run():
        try:
            return main(argv)
        except SystemExit as exc:
            return exc.code

    rc = check_call(run, (), (), seconds=60, what=f"spintether {argv}")
    out = capsys.readouterr()
    assert rc in (0, 1, 2, 130), (argv, rc, out.err)
    assert "Traceback" not in out.err, (argv, out.err)
    if rc:
        assert out.err.strip(), (argv, rc)
        assert out.err.strip().splitlines()[-1].startswith("spintether"), (argv, out.err)
