"""Issue 9: master hardening.

- Scenario files fuzzed with hypothesis (random tables, random TOML text, random bytes) give
  ScenarioError or ConfigurationError, never an exception from deep inside.
- Result files are written atomically: a writer killed (SIGKILL) mid-write leaves the
  previous file or the complete new one.
- Third-party FMUs whose archive has unsafe paths (absolute, ``..``, drive letters,
  backslashes, symbolic links) or would unpack to an absurd size are refused before
  anything is extracted.
- An FMU that crashes (in its native code) or hangs in a worker process during a sweep is
  reported for that point and the sweep goes on.
"""

from __future__ import annotations

import math
import os
import tempfile
import signal
import stat
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import spintether_fmu
from spintether_fmu.cosim.master import ConfigurationError, Master
from spintether_fmu.cosim.results import Result
from spintether_fmu.cosim.scenario import Scenario, ScenarioError, load_scenario
from spintether_fmu import fmi
from spintether_fmu.fmi import ExtractedFMU, FMUArchiveError
from fmu_cases import fmu_file

ROOT = Path(__file__).resolve().parent.parent
HARMONIC = fmu_file("test:harmonic")
CHEAP_MODEL = "OneBarTether" if "OneBarTether" in spintether_fmu.models() else \
    spintether_fmu.models()[0]
EXPECTED = (ScenarioError, ConfigurationError)


# ---- scenario files -------------------------------------------------------------------

_scalars = st.one_of(st.booleans(), st.integers(-10**6, 10**6),
                     st.floats(allow_nan=True, allow_infinity=True),
                     st.sampled_from([0, -1, 0.0, 1e-300, 1e308, 0.5, 2.0]),
                     st.text(max_size=12),
                     st.sampled_from(["tether.phi", "osc.x", "phi", ".", "a.b.c", "",
                                      "spintether_fmu.controllers.baselines:ConstantCurrent",
                                      "no.such.module:X", "spintether_fmu.cosim.master:Nope", "math:pi",
                                      "nocolon"]))
_values = st.recursive(_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=8), inner, max_size=3)),
    max_leaves=8)


def _table(keys):
    """A table with some of the right keys (fuzzed values) and maybe a wrong one."""
    return st.dictionaries(st.one_of(st.sampled_from(keys), st.text(max_size=8)), _values,
                           max_size=len(keys) + 1)


_fmu_table = st.fixed_dictionaries(
    {}, optional={"model": st.one_of(st.just(CHEAP_MODEL), _scalars),
                  "path": st.one_of(st.just(str(HARMONIC)), st.just("missing.fmu"), _scalars),
                  "kind": st.sampled_from(["ModelExchange", "CoSimulation", "Other", 3]),
                  "parameters": st.one_of(
                      st.dictionaries(st.sampled_from(["inclination", "phi", "x", "u",
                                                       "nonexistent", "jacobi"]),
                                      _scalars, max_size=3), _scalars),
                  "solver": st.sampled_from(["bdf", "adams", "rk4", 1]),
                  "max_step": _scalars})
_scenarios = st.fixed_dictionaries(
    {}, optional={
        "simulation": st.one_of(
            st.fixed_dictionaries({"stop_time": st.one_of(
                st.sampled_from([0.5, 1.0, 0.0, -1.0, math.nan, math.inf]), _scalars)},
                optional={"output_interval": st.one_of(
                    st.sampled_from([0.1, 1e-12, -0.1, 0.0, math.nan]), _scalars),
                    "rtol": _scalars, "start_time": _scalars,
                    "communication_step": _scalars,
                    "outputs": st.one_of(st.lists(_scalars, max_size=2), _scalars)}),
            _table(["stop_time", "output_interval", "rtol", "outputs"])),
        "fmu": st.one_of(st.dictionaries(st.sampled_from(["tether", "osc", "a.b", ""]),
                                         st.one_of(_fmu_table, _scalars), max_size=2),
                         _scalars),
        "connection": st.one_of(st.lists(_table(["from", "to"]), max_size=2), _scalars),
        "controller": st.one_of(st.dictionaries(
            st.text(max_size=6), _table(["class", "period", "delay", "measurements",
                                         "commands", "options"]), max_size=2), _scalars),
        "plot": st.one_of(_table(["variables", "time_scale", "time_label"]), _scalars),
    })


def _runnable(scenario: Scenario) -> bool:
    """Short runs only (the fuzzer checks errors, not long simulations)."""
    opts = scenario.run_options
    stop, start = opts.get("stop_time", 0.0), opts.get("start_time", 0.0)
    return isinstance(stop, float) and isinstance(start, float) and \
        math.isfinite(stop - start) and stop - start <= 2.0


@pytest.mark.long
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=_scenarios)
def test_fuzzed_scenario_tables_give_scenario_or_configuration_errors(data):
    """Random scenario tables (right and wrong keys, wrong types, NaN/Inf, unknown models,
    variables, classes and files): building and running raise only ScenarioError or
    ConfigurationError (or the run completes or fails with a result)."""
    try:
        scenario = Scenario(data, ROOT / "fuzzed.toml")
    except EXPECTED:
        return
    try:
        if _runnable(scenario):
            result = scenario.run(on_failure="return")
            assert result.status in ("completed", "failed")
    except EXPECTED:
        pass
    finally:
        scenario.close()


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=200))
def test_fuzzed_scenario_text_gives_scenario_errors(text, tmp_path_factory):
    """Random text as a scenario file: ScenarioError (bad TOML or bad content) and nothing
    else."""
    path = tmp_path_factory.mktemp("scn") / "s.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError):
        load_scenario(path)


@settings(max_examples=50, deadline=None)
@given(raw=st.binary(max_size=100))
def test_scenario_file_of_random_bytes_gives_a_scenario_error(raw, tmp_path_factory):
    """Bytes that are not UTF-8 (or not TOML): ScenarioError naming the file."""
    path = tmp_path_factory.mktemp("scn") / "bytes.toml"
    path.write_bytes(b"\xff\xfe" + raw)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert "bytes.toml" in str(info.value)


def test_absurd_output_grid_is_refused_not_allocated():
    """output_interval = 1e-12 over one time unit (10^12 points): ConfigurationError at
    once, instead of exhausting memory."""
    with Master() as m:
        m.add_fmu("osc", HARMONIC)
        t = time.perf_counter()
        with pytest.raises(ConfigurationError, match="communication points"):
            m.run(stop_time=1.0, output_interval=1e-12)
        assert time.perf_counter() - t < 5.0


# ---- atomic result files ----------------------------------------------------------------

_WRITER = textwrap.dedent("""
    import sys
    import numpy as np
    from spintether_fmu.cosim.results import Result
    target = sys.argv[1]
    for k in range(1, 10**6):
        r = Result(["a", "b", "c"])
        for i in range(30000):
            r.record(i * 1e-3, np.full(3, float(k)))
        r.status = "completed"
        r.save(target + ".npz")
        r.to_csv(target + ".csv")
        print(k, flush=True)
""")


def _version_of_npz(path: Path) -> int:
    res = Result.load(path)                      # a partial file would not load
    assert len(res.time) == 30000
    values = np.unique(np.concatenate([res[n] for n in res.names]))
    assert values.size == 1
    return int(values[0])


def _version_of_csv(path: Path) -> int:
    rows = path.read_text().splitlines()
    assert rows[0] == '"time","a","b","c"' and len(rows) == 30001   # header + every row
    values = {float(v) for row in rows[1:] for v in row.split(",")[1:]}
    assert len(values) == 1
    return int(values.pop())


@pytest.mark.long
def test_a_writer_killed_mid_write_leaves_a_complete_file(tmp_path):
    """A subprocess rewrites a result (.npz and .csv) in a loop and is killed with SIGKILL
    at 8 different moments: each time both files load completely, holding the last
    version it announced or the one it was writing."""
    target = tmp_path / "result"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    rng = np.random.default_rng(3)
    for attempt in range(8):
        proc = subprocess.Popen([sys.executable, "-c", _WRITER, str(target)],
                                stdout=subprocess.PIPE, text=True, env=env)
        announced = int(proc.stdout.readline())          # at least one complete write
        time.sleep(float(rng.uniform(0.0, 0.4)))
        proc.send_signal(signal.SIGKILL)
        rest = proc.stdout.read().split()
        proc.wait()
        if rest:
            announced = int(rest[-1])
        for version in (_version_of_npz(target.with_suffix(".npz")),
                        _version_of_csv(target.with_suffix(".csv"))):
            assert version in (announced, announced + 1), (attempt, version, announced)


# ---- third-party FMUs with unsafe archives ------------------------------------------------

def _evil_fmu(tmp_path: Path, entry: str, data: bytes = b"x", symlink: bool = False) -> Path:
    """Our harmonic test FMU plus one hostile entry."""
    path = tmp_path / "evil.fmu"
    with zipfile.ZipFile(HARMONIC) as src, zipfile.ZipFile(path, "w") as dst:
        for info in src.infolist():
            dst.writestr(info, src.read(info))
        info = zipfile.ZipInfo(entry)
        if symlink:
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
        dst.writestr(info, data)
    return path


@pytest.mark.parametrize("entry, symlink, why", [
    ("../escaped.txt", False, "'..'"),
    ("resources/../../escaped.txt", False, "'..'"),
    ("/tmp/spintether_absolute_escape.txt", False, "absolute"),
    ("C:/escaped.txt", False, "drive"),
    ("resources\\..\\escaped.txt", False, "backslash"),
    ("resources/link", True, "symbolic link"),
])
def test_fmu_with_an_unsafe_archive_path_is_refused_before_extraction(tmp_path, monkeypatch,
                                                                      entry, symlink, why):
    """ExtractedFMU raises FMUArchiveError naming the entry, nothing is extracted (no temporary
    folder, no file outside), and the master turns it into a ConfigurationError."""
    evil = _evil_fmu(tmp_path, entry, b"/etc/passwd" if symlink else b"x", symlink)
    scratch = tmp_path / "scratch"           # this test's own temporary folder
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    with pytest.raises(FMUArchiveError) as info:
        ExtractedFMU(evil)
    assert repr(entry) in str(info.value) and why in str(info.value)
    assert list(scratch.iterdir()) == []
    assert not (tmp_path.parent / "escaped.txt").exists()
    assert not Path("/tmp/spintether_absolute_escape.txt").exists()
    with Master() as m:
        with pytest.raises(ConfigurationError, match="refused"):
            m.add_fmu("evil", evil)


def test_fmu_that_would_unpack_to_an_absurd_size_is_refused(tmp_path, monkeypatch):
    """The ZIP-bomb guard: a total size of the entries to extract above the limit is
    refused before extraction (the limit lowered here to that size of our own FMU minus
    one byte)."""
    extracted = set(fmi.check_archive(HARMONIC))       # what would be extracted
    with zipfile.ZipFile(HARMONIC) as zf:
        size = sum(i.file_size for i in zf.infolist() if i.filename in extracted)
    monkeypatch.setattr(fmi, "MAX_UNPACKED_BYTES", size - 1)
    with pytest.raises(FMUArchiveError, match="would unpack"):
        ExtractedFMU(HARMONIC)


def test_a_file_that_is_not_an_fmu_gives_a_clear_error(tmp_path):
    """Random bytes named .fmu: FMUArchiveError; through the master: ConfigurationError."""
    bad = tmp_path / "garbage.fmu"
    bad.write_bytes(os.urandom(1000))
    with pytest.raises(FMUArchiveError, match="not an FMU"):
        ExtractedFMU(bad)
    with Master() as m:
        with pytest.raises(ConfigurationError):
            m.add_fmu("g", bad)


# ---- an FMU that crashes or hangs in a sweep worker ---------------------------------------

class FMUPoint:
    """A sweep problem that runs the harmonic FMU in Co-Simulation to t = 1 and returns x;
    at ``bad`` x0 the FMU crashes in its native code (fmi2DoStep on a corrupt instance
    pointer: SIGSEGV inside the FMU) or hangs (a tiny cs_max_step that keeps the FMU's
    integrator busy for minutes)."""

    def __init__(self, fmu: str, bad: float | None = None, how: str = "crash"):
        self.fmu, self.bad, self.how = fmu, bad, how

    def __call__(self, point, seed):
        import ctypes
        import faulthandler

        x0 = point["x0"]
        ext = ExtractedFMU(self.fmu)
        inst = ext.instantiate("CoSimulation")
        params = {"x": x0}
        if x0 == self.bad and self.how == "hang":
            params.update(cs_max_step=1.5e-6)      # 6.7e5 internal steps per step of 1
        inst.initialize(parameters=params)
        if x0 == self.bad and self.how == "crash":
            faulthandler.disable()                           # an expected crash
            do_step = inst.raw("fmi2DoStep", ctypes.c_double, ctypes.c_double, ctypes.c_int)
            do_step(ctypes.c_void_p(0x10), 0.0, 1.0, 1)      # not an instance: SIGSEGV
        t = 0.0
        for _ in range(1000 if x0 == self.bad else 1):
            inst.do_step(t, 1.0)
            t += 1.0
        x = inst.get("x")
        inst.free()
        ext.close()
        return {"x": x}, seed


@pytest.mark.long
@pytest.mark.parametrize("how, status", [("crash", "crashed"), ("hang", "timeout")])
def test_fmu_crash_or_hang_in_a_sweep_worker_is_reported_and_the_sweep_continues(how, status):
    """A native crash (SIGSEGV in the FMU's fmi2DoStep) or a hang (beyond the 3 s timeout) at
    one point: that point is reported with its status and reason, every other point is
    computed (x(1) = x0 cos 1 for the undamped oscillator)."""
    from spintether_fmu.cosim.sweep import sweep

    points = [0.5, 1.0, 1.5, 2.0]
    result = sweep(FMUPoint(str(HARMONIC), bad=1.0, how=how), [[{"x0": x} for x in points]],
                   workers=2, timeout=3.0)
    statuses = [r["status"] for r in result.records]
    assert statuses == ["ok", status, "ok", "ok"]
    assert result.records[1]["error"]
    if how == "crash":
        assert "signal 11" in result.records[1]["error"]
    for x0, r in zip(points, result.records):
        if r["status"] == "ok":
            assert r["x"] == pytest.approx(x0 * math.cos(1.0), abs=1e-6)
