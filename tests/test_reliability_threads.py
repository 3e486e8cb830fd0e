"""Issue 9: thread safety. Independent instances of one FMU in parallel threads give results
bit-identical to serial runs.

FMPy loads the FMU's shared library once per process (``ctypes.CDLL`` of the same path
returns the same handle), so parallel instances share the library's code and globals; the
FMI layer keeps everything in the instance. ctypes releases the GIL during foreign calls,
so the threads do run the FMU code concurrently. (FMPy's constructor changes the process's
working directory while it loads the library: spintether_fmu.fmi serializes that step, or
parallel instantiation could leave the process in a deleted folder.)
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from spintether_fmu.fmi import ExtractedFMU
from fmu_cases import ALL_FMUS, declaration, fmu_file
from fuzz.harness import typical_step

N_THREADS = 4
N_STEPS = 60


def _start_values(decl, k: int) -> dict[str, float]:
    """Instance k: its states' start values moved by k % of their nominal (where a state has a
    start value), its first nonzero parameter by k per mille and its own integrator
    tolerance, so that every instance differs."""
    values = {s.name: s.start + 0.01 * k * s.nominal for s in decl.states if s.start is not None}
    for p in decl.by_kind("parameter"):
        if p.start and not p.name.startswith("cs_"):
            x = p.start * (1 + 1e-3 * k)
            if (p.max is None or x < p.max) and (p.min is None or x > p.min):
                values[p.name] = x
                break
    values["cs_tolerance"] = 10.0 ** -(8 + k % 3)
    return values


def _co_simulation(fmu: ExtractedFMU, decl, k: int, h: float, barrier=None) -> np.ndarray:
    names = [s.name for s in decl.states]
    with fmu.instantiate("CoSimulation", name=f"instance{k}") as inst:
        inst.initialize(parameters=_start_values(decl, k))
        if barrier is not None:
            barrier.wait()                       # every thread steps at the same time
        out = []
        t = 0.0
        for _ in range(N_STEPS):
            inst.do_step(t, h)
            t += h
            out.append(inst.get(names))
        return np.array(out)


def _model_exchange(fmu: ExtractedFMU, decl, k: int, barrier=None) -> np.ndarray:
    """Derivatives and the complex-step Jacobian at perturbed states (the layer's complex
    workspace is per instance)."""
    states = [s.name for s in decl.states]
    ders = [f"der({s})" for s in states]
    rng = np.random.default_rng(k)
    with fmu.instantiate("ModelExchange", name=f"me{k}") as inst:
        inst.initialize(parameters=_start_values(decl, k))
        x0 = inst.states()
        nominal = np.array([s.nominal for s in decl.states])
        if barrier is not None:
            barrier.wait()
        out = []
        for _ in range(20):
            inst.set_states(x0 + 1e-3 * nominal * rng.standard_normal(len(x0)))
            out.append(np.concatenate([inst.derivatives(), inst.jacobian(ders, states).ravel()]))
        return np.array(out)


@pytest.mark.long
@pytest.mark.parametrize("case", ALL_FMUS)
def test_parallel_instances_are_bit_identical_to_serial_runs(case):
    """4 Co-Simulation instances with different start values and tolerances, 60 steps each,
    run in 4 threads at once: every state at every step equals the serial run exactly; the
    same for Model Exchange derivatives and complex-step Jacobians."""
    decl = declaration(case)
    fmu = ExtractedFMU(fmu_file(case))
    h = 0.1 * typical_step(fmu_file(case))     # short steps: the formation is costly
    try:
        serial_cs = [_co_simulation(fmu, decl, k, h) for k in range(N_THREADS)]
        serial_me = [_model_exchange(fmu, decl, k) for k in range(N_THREADS)]
        barrier = threading.Barrier(N_THREADS)
        with ThreadPoolExecutor(N_THREADS) as pool:
            parallel_cs = list(pool.map(lambda k: _co_simulation(fmu, decl, k, h, barrier),
                                        range(N_THREADS)))
        barrier = threading.Barrier(N_THREADS)
        with ThreadPoolExecutor(N_THREADS) as pool:
            parallel_me = list(pool.map(lambda k: _model_exchange(fmu, decl, k, barrier),
                                        range(N_THREADS)))
    finally:
        fmu.close()
    for k in range(N_THREADS):
        np.testing.assert_array_equal(parallel_cs[k], serial_cs[k])
        np.testing.assert_array_equal(parallel_me[k], serial_me[k])
    # the instances did differ (the comparison is not between copies of one run)
    assert not np.array_equal(serial_cs[0], serial_cs[1])


def _tsan_cases():
    fast = [pytest.param("test:harmonic", id="test:harmonic")]
    slow = [pytest.param(c, id=c, marks=pytest.mark.slow) for c in ALL_FMUS
            if c != "test:harmonic"]
    return fast + slow


@pytest.mark.long
@pytest.mark.parametrize("case", _tsan_cases())
def test_parallel_instances_have_no_data_race_under_thread_sanitizer(case, tmp_path):
    """The FMU rebuilt from its shipped sources with ThreadSanitizer; 4 threads each run
    instantiate / simulate (ME and CS) / state round trip / reset / free cycles on their own
    instance at once: no race reported, every thread's restored run bit-identical. (The
    shared layer in the default suite on the test model; every model with -m slow.)"""
    from fuzz.harness import prepare, run_threads

    target = prepare(fmu_file(case), tmp_path, sanitize="thread")
    result = run_threads(target, 4, 2, 20, step=1e-3 * target.step)
    assert "ThreadSanitizer" not in result.stderr, result.stderr[-4000:]
    assert result.returncode == 0, result.stderr[-4000:]
    assert "THREADS 4 OK" in result.stdout


def test_each_instance_receives_its_own_log_messages():
    """Two live instances: an error provoked in the first is logged to the first only (FMPy's
    logger proxy has one process-wide target; spintether_fmu.fmi routes by
    componentEnvironment)."""
    fmu = ExtractedFMU(fmu_file("test:harmonic"))
    try:
        with fmu.instantiate("CoSimulation", name="first") as a, \
                fmu.instantiate("CoSimulation", name="second") as b:
            a.setupExperiment(startTime=0.0)
            a.enterInitializationMode()
            with pytest.raises(Exception, match="omega"):
                a.set({"omega": -1.0})
            assert any("omega" in m.text and m.instance == "first" for m in a.messages)
            assert not any("omega" in m.text for m in b.messages)
    finally:
        fmu.close()


def test_fmpy_default_logging_still_works_after_our_instances_are_gone(tmp_path):
    """After an instance of ours is freed and collected, an FMU instantiated with FMPy's
    default callbacks logs an error without crashing the process (it used to call the
    freed instance's logger: a segmentation fault), and FMPy prints the message."""
    import subprocess
    import sys
    from pathlib import Path

    script = f"""
import gc
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from spintether_fmu.fmi import ExtractedFMU
path = {str(fmu_file("test:harmonic"))!r}
fmu = ExtractedFMU(path)
inst = fmu.instantiate("CoSimulation")
inst.free()
del inst
gc.collect()
md = read_model_description(path)
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier)
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
try:
    s.setReal([{declaration("test:harmonic").variable("omega").value_reference}], [-1.0])
except Exception:
    pass
s.freeInstance()
print("survived")
"""
    root = Path(__file__).resolve().parent.parent
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            cwd=tmp_path, env={**__import__("os").environ,
                                               "PYTHONPATH": str(root)}, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "survived" in result.stdout and "omega" in result.stdout
