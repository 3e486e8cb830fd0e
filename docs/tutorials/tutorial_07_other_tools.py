"""
Importing an FMU into another tool: libcosim, Ecos, and FMI 3.0
===============================================================

Our FMUs are plain FMI FMUs, so any FMI tool can run them. This tutorial loads the two-bar
tether's FMU into two co-simulation engines that are not ours — libcosim, the Open
Simulation Platform's engine (PyPI ``libcosimpy``), and Ecos (PyPI ``ecospy``), both
installed by the ``interop`` extra — runs it there with each engine's own API, compares
the result with FMPy's, and shows what a user has to set: the communication step, the
FMU's time unit, the start values, and the tolerance (neither engine passes one). It
ends with the FMI 3.0 FMU built from the same sources.
"""

# %%
# What to set, per tool
# ---------------------
# Every FMU carries this advice in its ``documentation/index.html``, generated from the
# model's declaration (:func:`spintether_fmu.tool_notes.tool_notes_markdown`), with the
# model's own numbers. For the two-bar tether it reads:
import math

import markdown
import matplotlib.pyplot as plt
import numpy as np

import spintether_fmu
from spintether_fmu.tool_notes import tool_notes_markdown

decl = spintether_fmu.describe("TwoBarTether")


class Markdown:
    """Shows a Markdown text as HTML on this page (sphinx-gallery shows ``_repr_html_``)."""

    def __init__(self, text: str):
        self.text = text

    def _repr_html_(self) -> str:
        return markdown.markdown(self.text, extensions=["tables"])


Markdown(tool_notes_markdown(decl, fmi_version=2))

# %%
# The run: FMU time, step and start values
# ----------------------------------------
# The two-bar tether's FMU time is the argument of latitude ν (dimensionless, unit
# ``1``: radians of orbit, 2π per orbit); an engine that labels its time axis in seconds
# shows ν. libcosim keeps time in
# whole nanoseconds of that unit, so the communication step must be a whole number of
# nanoseconds: 1/16 is (and it is exact in binary, so every engine computes the same
# communication points). Four radians of orbit, a constant current ``eps1`` and the
# tether started off its equilibrium; ``cs_tolerance`` is the FMU's own integrator
# tolerance in Co-Simulation (see the last section for why it is set here).
print(f"FMU time: {decl.time_description}\nunit: {decl.time_unit!r}")
fmu = spintether_fmu.fmu_path("TwoBarTether")
step, n_steps = 1.0 / 16.0, 64
start = {"inclination": 0.35, "eps1": 0.3, "theta1": 0.1, "phi1": 0.05,
         "cs_tolerance": 1e-12}
outputs = ["theta1", "phi1"]

# %%
# libcosim
# --------
# An execution with a fixed step (integer nanoseconds), the FMU added as a local slave,
# start values as initial values (by value reference, which the slave's variable list
# gives), and an observer that holds the last values after each step. libcosim imports
# FMI 2.0 only (version 0.0.6).
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave

log_output_level(CosimLogLevel.ERROR)


def run_libcosim(start_values: dict[str, float]) -> np.ndarray:
    """Columns: time, then ``outputs``, after each of the ``n_steps`` steps."""
    execution = CosimExecution.from_step_size(step_size=round(step * 1e9))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    index = execution.add_local_slave(
        CosimLocalSlave(fmu_path=str(fmu), instance_name="tether"))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    for name, value in start_values.items():
        if not execution.real_initial_value(index, refs[name], value):
            raise RuntimeError(f"libcosim refused {name} = {value}")
    rows = []
    for _ in range(n_steps):
        if not execution.step():
            raise RuntimeError(f"libcosim failed: {execution.status()}")
        rows.append([execution.status().current_time / 1e9,
                     *observer.last_real_values(index, [refs[v] for v in outputs])])
    return np.array(rows)


libcosim = run_libcosim(start)
print(f"libcosim: {len(libcosim)} steps to t = {libcosim[-1, 0]:.4f} rad")

# %%
# Ecos
# ----
# A simulation structure holds the models (by instance name) and named parameter sets
# whose keys are ``"instance::variable"``; the simulation applies one at initialization.
# Ecos imports FMI 2.0 and 3.0.
from ecospy import EcosSimulation, EcosSimulationStructure


def run_ecos(start_values: dict[str, float], path=fmu) -> np.ndarray:
    """Columns: time, then ``outputs``, after each of the ``n_steps`` steps."""
    rows = []
    with EcosSimulationStructure() as structure:
        structure.add_model("tether", str(path))
        structure.add_parameter_set(
            "start", {f"tether::{name}": value for name, value in start_values.items()})
        with EcosSimulation(structure=structure, step_size=step) as sim:
            sim.init(parameter_set="start")
            for _ in range(n_steps):
                sim.step()
                values = [sim.get_real(f"tether::{v}") for v in outputs]
                rows.append([sim.get_time(), *values])
            sim.terminate()
    return np.array(rows)


ecos = run_ecos(start)
print(f"Ecos: {len(ecos)} steps to t = {ecos[-1, 0]:.4f} rad")

# %%
# Against FMPy
# ------------
# FMPy's ``simulate_fmu`` with the same step as output interval makes the same calls on
# the same FMU code, so the three runs agree bit for bit (the project's interop tests
# assert it for every model, FMI 2.0 and 3.0, with two instances in one engine).
import fmpy


def run_fmpy(start_values: dict[str, float], path=fmu) -> np.ndarray:
    r = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=n_steps * step,
                          output_interval=step, start_values=start_values, output=outputs)
    return np.column_stack([r["time"], *(r[v] for v in outputs)])[1:]   # after each step


reference = run_fmpy(start)
for engine, run in (("libcosim", libcosim), ("Ecos", ecos)):
    print(f"{engine:8s}: largest |difference| from FMPy: time "
          f"{np.max(np.abs(run[:, 0] - reference[:, 0])):.1e}, theta1 "
          f"{np.max(np.abs(run[:, 1] - reference[:, 1])):.1e}, phi1 "
          f"{np.max(np.abs(run[:, 2] - reference[:, 2])):.1e} rad")

# %%
# The tolerance that is not passed
# --------------------------------
# FMPy passes the default experiment's tolerance (here 1e-12) to ``fmi2SetupExperiment``;
# libcosim and Ecos pass none, so without ``cs_tolerance`` the FMU integrates at its
# default ``cs_tolerance`` (1e-10) and the engines' results differ from FMPy's (by
# about 1e-11 of θ1 here). Set ``cs_tolerance`` as a start value (above) and they are equal.
loose = {k: v for k, v in start.items() if k != "cs_tolerance"}
untold = run_libcosim(loose)
fmpy_default = run_fmpy(loose)
print(f"default experiment tolerance {decl.default_experiment['tolerance']:g}, "
      f"cs_tolerance default {decl.variable('cs_tolerance').start:g}")
print(f"without cs_tolerance, libcosim vs FMPy: largest |d theta1| = "
      f"{np.max(np.abs(untold[:, 1] - fmpy_default[:, 1])):.1e} rad")

fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
ax1.plot(reference[:, 0], np.degrees(reference[:, 1]), "k-", lw=2.5, label="FMPy",
         alpha=0.4)
ax1.plot(libcosim[:, 0], np.degrees(libcosim[:, 1]), "o", ms=6, mfc="none",
         label="libcosim")
ax1.plot(ecos[:, 0], np.degrees(ecos[:, 1]), "x", ms=4, label="Ecos")
ax1.set_ylabel("θ1 [deg]")
ax1.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
ax1.set_title("TwoBarTether, step 1/16 rad, cs_tolerance = 1e-12", fontsize=10)
ax2.semilogy(untold[:, 0], np.abs(untold[:, 1] - fmpy_default[:, 1]) + 1e-20,
             label="libcosim without\ncs_tolerance vs FMPy")
ax2.semilogy(libcosim[:, 0], np.abs(libcosim[:, 1] - reference[:, 1]) + 1e-20,
             label="with cs_tolerance = 1e-12\n(equal: drawn at 1e-20)")
ax2.set_ylabel("|Δθ1| [rad]")
ax2.set_xlabel("FMU time ν [rad]")
ax2.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
fig.tight_layout()

# %%
# The same model as an FMI 3.0 FMU
# --------------------------------
# The FMI 3.0 FMU is built from the same declaration, model and instance code, with the
# FMI 3.0 layer: ``spintether build TwoBarTether --fmi-version 3`` on the command line
# (into ``fmi3/`` of the FMU cache), :func:`spintether_fmu.fmu_path` with
# ``fmi_version=3`` in Python (built on first use, as here), or
# :func:`spintether_fmu.build.build_fmu` with ``fmi_version=3`` into a folder of your
# choice. FMPy and Ecos run it with the same calls as above, and give the FMI 2.0 FMU's
# numbers; libcosim cannot import it.
fmu3 = spintether_fmu.fmu_path("TwoBarTether", fmi_version=3)
print(f"{fmu3.name}: FMI {fmpy.read_model_description(str(fmu3)).fmiVersion}")
for engine, run in (("FMPy", run_fmpy(start, fmu3)), ("Ecos", run_ecos(start, fmu3))):
    print(f"FMI 3.0 in {engine}: largest |d theta1| from the FMI 2.0 FMU in FMPy = "
          f"{np.max(np.abs(run[:, 1] - reference[:, 1])):.1e} rad")
