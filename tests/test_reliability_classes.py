"""Issue 13 (Reliability II): one regression test per class of the hostile review, each
parametrized over the members found (the review's and ours).

2 hangs · 3 lost results · 5 memory before the first sample · 6 up-front CLI validation ·
7 strict scenario types · 8 numpy numbers · 9 messages from the failing call ·
10 environment (FMU folder, litter, permissions). The C classes (1, 4, 12) are in
tests/test_reliability_fmi_states.py.
"""

from __future__ import annotations

import math
import os
import stat
import subprocess
import sys
import textwrap
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import hostile
from spintether_fmu import registry
from spintether_fmu.app.cli import main
from spintether_fmu.cosim import master as master_module
from spintether_fmu.cosim.master import ConfigurationError, Master, SimulationError
from spintether_fmu.cosim.results import Result
from spintether_fmu.cosim.scenario import ScenarioError, load_scenario
from spintether_fmu.cosim.sweep import sweep
from spintether_fmu.fmi import FMIError, LogMessage, open_fmu
from fmu_cases import fmu_file

TESTS = Path(__file__).resolve().parent
HARMONIC = fmu_file("test:harmonic")
STALE = "STALE MESSAGE FROM AN EARLIER CALL"


def _harmonic_master(kind: str = "CoSimulation", **parameters) -> Master:
    m = Master()
    m.add_fmu("osc", HARMONIC, kind=kind, parameters=parameters)
    return m


def _scenario(tmp_path: Path, controller: str = "", simulation: str = "",
              fmu_extra: str = "", plot: str = "", name: str = "s") -> Path:
    path = tmp_path / f"{name}.toml"
    path.write_text(textwrap.dedent(f"""
        [simulation]
        stop_time = 2.0
        output_interval = 0.1
        {simulation}

        [fmu.osc]
        path = "{HARMONIC}"
        kind = "CoSimulation"
        {fmu_extra}
        """) + controller + plot)
    return path


def _controller_table(cls: str, options: str = "", extra: str = "") -> str:
    return textwrap.dedent(f"""
        [controller.ctrl]
        class = "hostile:{cls}"
        measurements = {{ x = "osc.x" }}
        commands = {{ u = "osc.u" }}
        options = {{ {options} }}
        {extra}
        """)


def _cli(args: list[str], timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get(
        "PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "spintether_fmu", *args], capture_output=True,
                          text=True, timeout=timeout, env=env)


# ---- 2: every wait bounded ------------------------------------------------------------------

@pytest.mark.long
@pytest.mark.parametrize("controller, what", [(hostile.Hangs(at=3), "step"),
                                              (hostile.HangsInReset(), "reset")])
def test_a_hung_controller_ends_the_run_naming_it_and_keeps_the_partial_result(controller,
                                                                                what):
    """Class 2: a controller that blocks in step() or reset() ends the run after
    controller_timeout with a failure naming the controller and the call; the samples
    before it are kept."""
    with _harmonic_master() as m:
        m.add_controller(controller, {"x": "osc.x"}, {"u": "osc.u"}, period=0.1, name="slow")
        t0 = time.monotonic()
        with pytest.raises(SimulationError, match=f"'slow' did not return from {what}") as err:
            m.run(stop_time=2.0, output_interval=0.1, controller_timeout=0.5)
        assert time.monotonic() - t0 < 10
    res = err.value.result
    assert res.status == "failed" and res.failure["source"] == "slow"
    if what == "step":
        assert len(res.controllers["slow"].times) == 3 and res.time[-1] == pytest.approx(0.2)


@pytest.mark.parametrize("call", [
    lambda: sweep(lambda p, s: ({}, s), [[{"a": 1.0}]], workers=-1),
    lambda: sweep(lambda p, s: ({}, s), [[{"a": 1.0}]], workers=np.int64(-3)),
    lambda: sweep(lambda p, s: ({}, s), [[{"a": 1.0}]], workers=1, timeout=0),
    lambda: sweep(lambda p, s: ({}, s), [[{"a": 1.0}]], workers=1, timeout=math.nan),
])
def test_a_sweep_that_could_never_finish_is_refused_before_it_starts(call):
    """Class 2: workers = -1 used to build an empty pool and wait forever; now it and every
    other impossible pool setting is a ValueError naming the keyword, at once."""
    t0 = time.monotonic()
    with pytest.raises(ValueError, match="workers|timeout"):
        call()
    assert time.monotonic() - t0 < 5


@pytest.mark.long
def test_spintether_run_with_a_hung_controller_ends_and_writes_the_partial_result(tmp_path):
    """Class 2 through the CLI: --controller-timeout ends the run (rc 1, one message
    naming the controller) and the partial result is on disk."""
    path = _scenario(tmp_path, _controller_table("Hangs", "at = 4"))
    out = tmp_path / "out"
    proc = _cli(["run", str(path), "--out", str(out), "--controller-timeout", "1"])
    assert proc.returncode == 1, proc.stderr
    assert "controller 'ctrl' did not return from step()" in proc.stderr
    assert "Traceback" not in proc.stderr
    res = Result.load(out / "s.npz")
    assert res.status == "failed" and len(res.controllers["ctrl"].times) == 4


# ---- 3: results are never lost ---------------------------------------------------------------

@pytest.mark.parametrize("cls, reason", [
    ("Overflows", "too large for a float"),
    ("MixedKeys", "unknown commands"),
    ("RaisesInReset", "raised in reset()"),
    ("BadItems", "AttributeError: broken mapping"),
])
def test_a_misbehaving_controller_gives_a_simulation_error_with_the_partial_result(cls, reason):
    """Class 3: what used to escape as a raw OverflowError/TypeError (or any unforeseen
    exception) is a SimulationError whose result keeps what was recorded."""
    with _harmonic_master() as m:
        m.add_controller(getattr(hostile, cls)(at=3), {"x": "osc.x"}, {"u": "osc.u"},
                         period=0.1, name="c")
        with pytest.raises(SimulationError, match=reason) as err:
            m.run(stop_time=2.0, output_interval=0.1)
    res = err.value.result
    assert res.status == "failed" and res.failure["source"] == "c"
    assert len(res.time) == (0 if cls == "RaisesInReset" else 3)   # t = 0, 0.1, 0.2


@pytest.mark.long
def test_ctrl_c_during_spintether_run_writes_the_partial_result_without_a_traceback(tmp_path):
    """Class 3: SIGINT mid-run: rc 130, one line saying where the partial result is, and
    the result file loads (status "interrupted")."""
    path = _scenario(tmp_path, _controller_table("Interrupts", "at = 5"))
    out = tmp_path / "out"
    proc = _cli(["run", str(path), "--out", str(out)])
    assert proc.returncode == 130, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr and f"written to {out}" in proc.stderr
    res = Result.load(out / "s.npz")
    assert res.status == "interrupted" and len(res.controllers["ctrl"].times) == 5
    assert (out / "s.csv").is_file()


@pytest.mark.parametrize("make_out", [
    lambda tmp: tmp.joinpath("a_file").write_text("x") and tmp / "a_file",
    lambda tmp: tmp.joinpath("a_file").write_text("x") and tmp / "a_file" / "sub",
])
def test_an_unusable_out_is_refused_before_the_run(tmp_path, make_out, capsys):
    """Class 3: an --out that is a file (or below one) is refused in one line (rc 2) before
    anything runs (the controller here would take minutes)."""
    out = make_out(tmp_path)
    path = _scenario(tmp_path, _controller_table("Hangs", "at = 0"))
    t0 = time.monotonic()
    assert main(["run", str(path), "--out", str(out)]) == 2
    assert time.monotonic() - t0 < 10
    err = capsys.readouterr().err
    assert str(out) in err and len(err.strip().splitlines()) == 1


# ---- 5: memory before the first sample ------------------------------------------------------------

@pytest.mark.long
def test_a_huge_communication_grid_is_scheduled_lazily():
    """Class 5: a controller period giving 2e7 communication points (the review's case)
    starts sampling at once and allocates O(recorded outputs): the controller fails at its
    4th sample and the whole run peaks below 20 MB of Python allocations (the former lists
    took about 4 GB and 45-90 s)."""
    with _harmonic_master() as m:
        m.add_controller(hostile.Overflows(at=3), {"x": "osc.x"}, {"u": "osc.u"},
                         period=1e-6, name="fast")
        tracemalloc.start()
        try:
            t0 = time.monotonic()
            with pytest.raises(SimulationError, match="too large"):
                m.run(stop_time=20.0, output_interval=1.0)
            elapsed = time.monotonic() - t0
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert peak < 20e6 and elapsed < 10


def test_a_run_whose_recorded_output_would_not_fit_is_refused_up_front(monkeypatch):
    """Class 5: with 1 GiB available, 5e7 recorded rows are refused before the run, with
    the sizes and what to change."""
    monkeypatch.setattr(master_module, "_available_memory", lambda: 2**30)
    with _harmonic_master() as m:
        with pytest.raises(ConfigurationError, match="would record about .* GiB.*output_interval"):
            m.run(stop_time=50.0, output_interval=1e-6)


# ---- 6: command-line arguments checked up front ---------------------------------------------------

@pytest.mark.parametrize("args, named", [
    (["--workers", "-1"], "--workers"),
    (["--orbits", "0"], "--orbits"),
    (["--starts", "-2"], "--starts"),
    (["--steps", "0"], "--steps"),
    (["--timeout", "0"], "--timeout"),
    (["--timeout", "nan"], "--timeout"),
    (["--step", "-0.1"], "--step"),
    (["--step", "inf"], "--step"),
    (["--sweep", "eps1=0:0.1:0"], "--sweep"),
    (["--sweep", "eps1=0:0.1:-3"], "--sweep"),
    (["--sweep", "eps1=0:0.1:2.5"], "--sweep"),
    (["--sweep", "=0:0.1:3"], "--sweep"),
    (["--sweep", "nosuch=0:0.1:3"], "--sweep"),
    (["--sweep", "eps1=0:nan:3"], "--sweep"),
    (["--sweep", "eps1=0:0.1"], "--sweep"),
    (["--sweep", "eps1=0:1:3", "--sweep", "eps1=0:1:3"], "--sweep"),
    (["--set", "nosuch=1"], "--set"),
    (["--set", "=1"], "--set"),
    (["--set", "inclination"], "--set"),
    (["--set", "inclination=nan"], "--set"),
    (["--set", "inclination=-inf"], "--set"),
    (["--set", "inclination=1e999"], "--set"),
    (["--set", "inclination=45DEG"], "--set"),
    (["--set", "inclination=45 m"], "--set"),
    (["--set", "inclination="], "--set"),
    (["--set", "inclination=400deg"], "--set"),
    (["--along", "eps2"], "--along"),
    (["--sweep", "eps1=0:1:2", "--along", "nosuch"], "--along"),
])
def test_bad_stability_arguments_are_refused_before_any_work_naming_the_option(args, named,
                                                                                 capsys):
    """Class 6: zero/negative counts, NaN/Inf, unknown or empty names, unknown units (the
    accepted suffixes listed): rc 2 and a short message naming the option, before any
    worker starts (never 'worker process died', never a silent rc 0)."""
    t0 = time.monotonic()
    assert _rc(["stability", "TwoBarTether", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert named in err.splitlines()[-1] and "Traceback" not in err
    assert time.monotonic() - t0 < 5


def _rc(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:        # argparse's own errors (usage + one line)
        return exc.code


def test_unit_messages_list_the_accepted_suffixes(capsys):
    """Class 6: '45DEG' says which suffixes inclination [rad] accepts."""
    main(["stability", "TwoBarTether", "--set", "inclination=45DEG"])
    assert "rad, deg" in capsys.readouterr().err


def test_a_variable_name_typo_suggests_the_close_name(capsys):
    """Issue 15 point 7: a typo suggests the close name (difflib) instead of listing all."""
    main(["stability", "SpinningTether", "--set", "inclinaton=1"])
    err = capsys.readouterr().err
    assert "did you mean 'inclination'" in err and "mass_S" not in err
    with Master() as m:
        m.add_fmu("t", "OneBarTether")
        with pytest.raises(ConfigurationError, match="did you mean 'inclination'"):
            m.connect("t.inclinaton", "t.eps")


# ---- 7: scenario files with strict types ------------------------------------------------------------

@pytest.mark.parametrize("kwargs, entry", [
    ({"fmu_extra": 'jacobian = "no"'}, "jacobian"),
    ({"controller": _controller_table("Scripted", "", 'delay = "yes"')}, "delay"),
    ({"simulation": 'rtol = "1e-6"'}, "rtol"),
    ({"simulation": "rtol = 2.0"}, "rtol"),
    ({"simulation": 'outputs = ["osc.nosuch"]'}, "outputs"),
    ({"simulation": "controller_timeout = -1"}, "controller_timeout"),
    ({"simulation": 'start_time = 5.0'}, "stop_time"),
    ({"fmu_extra": 'solver = "rk4"'}, "solver"),
    ({"fmu_extra": "max_step = 0"}, "max_step"),
    ({"fmu_extra": 'parameters = { omega = "fast" }'}, "omega"),
    ({"fmu_extra": 'parameters = { omega = "2 deg" }'}, "omega"),
    ({"plot": '\n[plot]\ntime_scale = "x"\n'}, "time_scale"),
    ({"plot": '\n[plot]\ntime_scale = 0\n'}, "time_scale"),
    ({"plot": '\n[plot]\nvariables = ["osc.nosuch"]\n'}, "variables"),
    ({"plot": '\n[plot]\nvariables = "osc.x"\n'}, "variables"),
    ({"plot": '\n[plot]\ntitle = 3\n'}, "title"),
    ({"plot": '\n[plot]\ntime_lable = "s"\n'}, "did you mean 'time_label'"),
    ({"controller": _controller_table("Scripted").replace("hostile:Scripted",
                                                          "builtins:object")}, "controller"),
    ({"controller": _controller_table("Scripted").replace("hostile:Scripted",
                                                          "math:pi")}, "not a class"),
    ({"controller": _controller_table("Scripted", 'at = 1, period = "x"')}, "ctrl"),
    ({"controller": _controller_table("Scripted", "nosuch = 1")}, "ctrl"),
])
def test_every_bad_scenario_entry_is_a_scenario_error_naming_file_and_entry(tmp_path, kwargs,
                                                                            entry):
    """Class 7: strings where booleans/numbers belong, [plot] and solver options, outputs
    and non-controller classes are ScenarioErrors at load time (not after the run), and
    every message names the file and the entry."""
    path = _scenario(tmp_path, **kwargs)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path).close()
    assert str(path) in str(err.value) and entry in str(err.value), str(err.value)


def test_a_controller_failing_in_reset_is_named_and_keeps_the_result(tmp_path):
    """Class 7: an exception in a controller's reset() is a failure naming it."""
    scenario = load_scenario(_scenario(tmp_path, _controller_table("RaisesInReset")))
    try:
        with pytest.raises(SimulationError, match="'ctrl' raised in reset.*calibration"):
            scenario.run()
    finally:
        scenario.close()


def test_scenario_values_may_carry_units(tmp_path):
    """Issue 15 point 6: "20 deg" where a number goes, in the variable's unit (parameters)
    or in SI/rad (controller options)."""
    text = textwrap.dedent("""
        [simulation]
        stop_time = 0.5
        [fmu.t]
        model = "OneBarTether"
        kind = "CoSimulation"
        parameters = { inclination = "20 deg", current_modulation_peak = "0.1rad" }
        [controller.c]
        class = "spintether_fmu.controllers.baselines:ConstantCommand"
        measurements = { phi = "t.phi" }
        commands = { eps = "t.eps" }
        options = { values = { eps = 0.1 }, period = "0.1 rad" }
        """)
    path = tmp_path / "units.toml"
    path.write_text(text)
    scenario = load_scenario(path)
    try:
        assert scenario.master.nodes["t"].parameters["inclination"] == pytest.approx(
            math.radians(20), rel=1e-15)
        assert scenario.master.slots[0].period == pytest.approx(0.1)
    finally:
        scenario.close()


# ---- 8: numpy numbers are numbers ----------------------------------------------------------------------

@pytest.mark.parametrize("number", [np.int64(1), np.float32(0.5), np.array(0.25),
                                    np.float64(0.5), np.int8(1)])
def test_numpy_scalars_and_0d_arrays_are_numbers_everywhere(number):
    """Class 8: numpy integer/floating scalars and 0-d arrays work as parameters, times,
    periods, tolerances and commands."""
    with Master() as m:
        m.add_fmu("osc", HARMONIC, kind="CoSimulation", parameters={"omega": number},
                  max_step=number)
        m.add_controller(lambda t, y: {"u": np.float32(0.0)}, {"x": "osc.x"}, {"u": "osc.u"},
                         period=number, name="c")
        res = m.run(stop_time=number * 4, output_interval=number, rtol=np.float64(1e-6),
                    controller_timeout=number * 20)
    assert res.status == "completed" and res.time[-1] == pytest.approx(float(number) * 4)


@pytest.mark.parametrize("value, says", [
    ("1.0", "must be a number, not str"), (True, "must be a number, not bool"),
    ([], "must be a number, not list"), (np.array([1.0, 2.0]), "not an array"),
    (10**400, "too large for a float"), (math.nan, "must be a finite number"),
    (-1.0, "must be > 0"), (np.bool_(True), "not bool"),
])
def test_messages_say_what_is_wrong_with_a_number(value, says):
    """Class 8: the message names the keyword and the real problem."""
    with Master() as m:
        m.add_fmu("osc", HARMONIC)
        with pytest.raises(ConfigurationError, match="output_interval") as err:
            m.run(stop_time=1.0, output_interval=value)
    assert says in str(err.value)


# ---- 9: failure reasons hold only the failing call's messages -----------------------------------------

class _InjectsStale:
    """Plants a stale FMU log message (as an earlier call would) in reset()."""

    period = 0.1

    def __init__(self, master: Master):
        self.master = master

    def reset(self, t0):
        self.master.nodes["osc"].inst.messages.append(
            LogMessage("osc", 3, "logStatusError", STALE))

    def step(self, t, y):
        return {}


@pytest.mark.long
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_a_failure_reason_holds_only_messages_of_the_failing_call(kind):
    """Class 9: doStep (CS) and the CVode callbacks (ME) report what the FMU said during
    the failing call, not earlier messages."""
    with _harmonic_master(kind, x_limit=1.2, omega=1.0) as m:
        m.add_controller(_InjectsStale(m), ["osc.x"], [], name="stale")
        m.add_controller(lambda t, y: {"u": 50.0}, ["osc.x"], ["osc.u"], period=0.1)
        with pytest.raises(SimulationError) as err:
            m.run(stop_time=5.0, output_interval=0.1)
    assert "exceeds x_limit" in str(err.value) and STALE not in str(err.value)


def test_fast_readers_and_writers_report_only_their_own_call():
    """Class 9: FMUInstance.real_reader/real_writer failures carry the messages of that
    call only."""
    fmu = open_fmu(HARMONIC)
    inst = fmu.instantiate("ModelExchange", name="osc")
    try:
        inst.setupExperiment(startTime=0.0)
        inst.enterInitializationMode()
        inst.exitInitializationMode()
        inst.enterContinuousTimeMode()
        inst.messages.append(LogMessage("osc", 3, "logStatusError", STALE))
        write = inst.real_writer(["omega"])          # a fixed parameter: refused here
        with pytest.raises(Exception) as err:
            write([2.0])
        assert STALE not in str(err.value) and "omega" in str(err.value)
    finally:
        inst.free()
    inst = fmu.instantiate("ModelExchange", name="osc")
    try:
        inst.messages.append(LogMessage("osc", 3, "logStatusError", STALE))
        read = inst.real_reader(["x"])
        with pytest.raises(Exception) as err:       # before setup: GetReal is refused
            read()
        assert STALE not in str(err.value) and "not allowed" in str(err.value)
    finally:
        inst.free()


def test_fast_readers_report_the_status_the_fmu_returned():
    """Class 9: a fast reader's FMIError carries the FMU's own status: a state outside the
    model's domain (|k| = 0 for SpinPlaneAveraged) is fmi2Discard for real_reader and
    jacobian_reader alike, not relabelled fmi2Error."""
    inst = open_fmu("SpinPlaneAveraged").instantiate("ModelExchange")
    try:
        inst.initialize()
        inst.set_states([0.0, 0.0, 0.0, 30.0])
        for read in (inst.real_reader(["der(k_x)"]),
                     inst.jacobian_reader(["der(k_x)"], ["k_x"])):
            with pytest.raises(FMIError) as err:
                read()
            assert err.value.status == 2 and "returned fmi2Discard" in str(err.value)
            assert "|k| = 0" in str(err.value)
    finally:
        inst.free()


# ---- 10: environment --------------------------------------------------------------------------

@pytest.mark.parametrize("make", ["file", "below a file"])
def test_an_unusable_fmu_folder_is_one_line_naming_the_variable(tmp_path, monkeypatch, make,
                                                                capsys):
    """Class 10: SPINTETHER_FMU_DIR a file (or below one): one line naming it, rc 1."""
    blocker = tmp_path / "blocker"
    blocker.write_text("x")
    monkeypatch.setenv("SPINTETHER_FMU_DIR", str(blocker if make == "file" else blocker / "d"))
    assert main(["build", "OneBarTether"]) == 1
    err = capsys.readouterr().err.strip()
    assert "SPINTETHER_FMU_DIR" in err and len(err.splitlines()) == 1
    with pytest.raises(registry.FMUDirError, match="SPINTETHER_FMU_DIR"):
        registry.fmu_path("OneBarTether")


@pytest.mark.long
def test_written_files_get_the_umask_mode_and_killed_writers_litter_is_removed(tmp_path):
    """Class 10: built FMUs and result files are 0644 under umask 022 (were 0600); the
    temporary files and build folders of a killed writer (its pid gone) are removed by
    the next write."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    litter = [tmp_path / f".OneBarTether.fmu.{dead}.abc.part",
              tmp_path / f".OneBarTether.build.{dead}.xyz.part",
              tmp_path / f".r.npz.{dead}.q.part"]
    litter[0].write_text("partial")
    litter[1].mkdir()
    (litter[1] / "junk.c").write_text("x")
    litter[2].write_text("partial")
    old = os.umask(0o022)
    try:
        fmu = registry.fmu_path("OneBarTether", out_dir=tmp_path, rebuild=True)
        res = Result(["a"])
        res.record(0.0, np.array([1.0]))
        written = [fmu, res.save(tmp_path / "r.npz"), res.to_csv(tmp_path / "r.csv")]
    finally:
        os.umask(old)
    for path in written:
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path
    assert not any(p.exists() for p in litter)
    assert not list(tmp_path.glob(f".*.{os.getpid()}.*.part"))


# ---- 11: archives -------------------------------------------------------------------------------

@pytest.mark.long
@pytest.mark.parametrize("args", [["run", "MISSING"], ["stability", "TwoBarTether", "--out",
                                                        "MISSING/../x.json", "--workers", "0",
                                                        "--set", "nosuch=1"]])
def test_a_missing_fmu_or_file_gives_one_line_and_no_spurious_traceback(tmp_path, args):
    """Class 11: a scenario naming a missing .fmu: one line naming it, no 'Exception
    ignored in __del__' traceback at exit (extraction caps and the selective extraction
    are tested in tests/test_fmu_lifetime.py)."""
    scenario = tmp_path / "missing.toml"
    scenario.write_text('[simulation]\nstop_time = 1.0\n[fmu.osc]\npath = "nowhere.fmu"\n')
    argv = [str(scenario) if a == "MISSING" else a.replace("MISSING", str(tmp_path))
            for a in args]
    proc = _cli(argv)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and "Exception ignored" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
