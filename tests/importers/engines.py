"""Co-simulation engines other than ours, driven the way their users drive them: libcosim
(the Open Simulation Platform's engine, PyPI ``libcosimpy``), Ecos (PyPI ``ecospy``) and,
as the reference, FMPy's ``simulate_fmu``. Each runs one or more instances of an FMU with
fixed communication steps and returns every recorded variable at every communication point.

libcosim keeps time in whole nanoseconds: the steps given here must be whole nanoseconds
(the tests use 1/16). The engines are imported lazily, so a missing engine fails (or is
skipped by) the test that needs it, not the collection of the others.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: one instance: its name and the start values (parameters, states) it is given
Instances = dict[str, dict[str, float]]


@dataclass
class EngineRun:
    """Per instance and variable, the values at the communication points after each step
    (t = step, 2 step, ...), and the CPU time of the run."""

    time: np.ndarray
    values: dict[str, dict[str, np.ndarray]]
    cpu_seconds: float = 0.0
    notes: list[str] = field(default_factory=list)


def _ns(seconds: float) -> int:
    ns = round(seconds * 1e9)
    if ns != seconds * 1e9:
        raise ValueError(f"{seconds!r} is not a whole number of nanoseconds: libcosim would "
                         "truncate it")
    return ns


def run_libcosim(fmu: Path, instances: Instances, step: float, n_steps: int,
                 outputs: list[str]) -> EngineRun:
    """libcosim: every instance a local slave of one execution with a fixed step (whole
    nanoseconds); start values as initial values; the last-value observer after each
    step."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    cpu = time.process_time()
    execution = CosimExecution.from_step_size(step_size=_ns(step))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    slots = {}
    for name, start_values in instances.items():
        index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name=name))
        refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
        for var, value in start_values.items():
            if not execution.real_initial_value(index, refs[var], float(value)):
                raise RuntimeError(f"libcosim refused the initial value {var} = {value}")
        slots[name] = (index, [refs[v] for v in outputs])
    values = {name: {v: [] for v in outputs} for name in instances}
    times = []
    for k in range(1, n_steps + 1):
        if not execution.step():
            raise RuntimeError(f"libcosim failed at step {k}: {execution.status()}")
        times.append(execution.status().current_time / 1e9)
        for name, (index, refs) in slots.items():
            for var, value in zip(outputs, observer.last_real_values(index, refs)):
                values[name][var].append(value)
    del execution
    return EngineRun(np.array(times), {n: {v: np.array(x) for v, x in d.items()}
                                       for n, d in values.items()},
                     time.process_time() - cpu)


def run_ecos(fmu: Path, instances: Instances, step: float, n_steps: int,
             outputs: list[str]) -> EngineRun:
    """Ecos: every instance a model of one simulation structure; start values as one
    parameter set applied at initialization; values read after each step."""
    from ecospy import EcosSimulation, EcosSimulationStructure

    cpu = time.process_time()
    values = {name: {v: [] for v in outputs} for name in instances}
    times = []
    with EcosSimulationStructure() as structure:
        for name in instances:
            structure.add_model(name, str(fmu))
        structure.add_parameter_set("start", {f"{name}::{var}": float(value)
                                              for name, start in instances.items()
                                              for var, value in start.items()})
        with EcosSimulation(structure=structure, step_size=step) as sim:
            sim.init(parameter_set="start")
            for _ in range(n_steps):
                sim.step()
                times.append(sim.get_time())
                for name in instances:
                    for var in outputs:
                        values[name][var].append(sim.get_real(f"{name}::{var}"))
            sim.terminate()
    return EngineRun(np.array(times), {n: {v: np.array(x) for v, x in d.items()}
                                       for n, d in values.items()},
                     time.process_time() - cpu)


def run_fmpy(fmu: Path, start_values: dict[str, float], step: float, n_steps: int,
             outputs: list[str], fmi_type: str = "CoSimulation", **options) -> EngineRun:
    """The reference: one instance in ``fmpy.simulate_fmu`` with output_interval = step
    (``options``: more arguments of simulate_fmu, e.g. relative_tolerance)."""
    import fmpy

    cpu = time.process_time()
    r = fmpy.simulate_fmu(str(fmu), fmi_type=fmi_type, stop_time=n_steps * step,
                          output_interval=step, start_values=start_values, output=outputs,
                          **options)
    return EngineRun(np.asarray(r["time"][1:]),
                     {"fmpy": {v: np.asarray(r[v][1:]) for v in outputs}},
                     time.process_time() - cpu)
