"""The Taylor-series Co-Simulation integrator (cs_integrator = 2) and the generated Taylor
programs it runs on (issue: Performance II, "Integrators that exploit the models")."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import spintether_fmu
from spintether_fmu.fmi import FMIError, ExtractedFMU, open_fmu

BENCH = Path(__file__).resolve().parent.parent / "bench"
sys.path.insert(0, str(BENCH))
from taylor_programs import Numbers, evaluate, program_for, programs  # noqa: E402

from fmu_cases import extract_built_fmu, program_with_shipped_sources  # noqa: E402

DEG = math.pi / 180
TAYLOR, GBS, DOPRI5 = 2, 1, 0

#: parameters of each model at which the program variants are exercised (the first that
#: applies is what the FMU uses): the defaults, and a tilted dipole with currents
CASES = {
    "SpinningTether": [dict(inclination=50 * DEG, eccentricity=0.75, spin_rate0=50.0),
                       dict(current=3.0, dipole_tilt=0.3, earth_rotation_rate=7e-4),
                       dict(current=-2.0)],
    "SpinPlaneAveraged": [dict(eccentricity=0.75, spin_rate0=20.0),
                          dict(current=3.0, current_cos2phi=1.0, current_sin2phi=-2.0,
                               dipole_tilt=0.3, earth_rotation_rate=7e-4),
                          dict(current=3.0)],
    "OneBarTether": [dict(inclination=20 * DEG, eps=0.3),
                     dict(eps=0.5, current_modulation=0.4)],
    "TwoBarTether": [dict(inclination=20 * DEG, eps1=0.3),
                     dict(eps1=0.3, eps2=-0.2, current_modulation=0.3, hinge_damping=0.1)],
}


def _real_values(inst, fmu) -> dict[str, float]:
    names = [v.name for v in fmu.model_description.modelVariables if v.type == "Real"]
    return dict(zip(names, inst.get(names)))


@pytest.mark.parametrize("model", sorted(CASES))
def test_taylor_program_is_the_model_right_hand_side(model):
    """The program the Taylor recurrences are generated from (derive.py -> taylor_program.py)
    gives the FMU's own derivatives (fmi2GetDerivatives) at random states and times, for
    every variant it specializes (relative agreement 1e-12)."""
    fmu = open_fmu(spintether_fmu.fmu_path(model))
    rng = np.random.default_rng(17)
    used = set()
    for parameters in CASES[model]:
        with fmu.instantiate("ModelExchange") as inst:
            inst.initialize(parameters, 0.0)
            x0 = inst.states()
            for _ in range(20):
                x = x0 * (1 + 0.05 * rng.standard_normal(x0.shape)) \
                    + 0.02 * rng.standard_normal(x0.shape)
                t = float(rng.uniform(0.0, 10.0))
                inst.setTime(t)
                inst.set_states(x)
                expected = inst.derivatives()
                values = _real_values(inst, fmu)
                name, program = program_for(model, values)
                used.add(name)
                got, _ = evaluate(program, values, values, t, Numbers(values, t))
                got = np.array(got[: len(expected)])
                assert np.allclose(got, expected, rtol=1e-12, atol=1e-12 * np.max(
                    np.abs(expected))), (model, parameters, got - expected)
    assert len(used) == len(programs(model)), "every variant of the program was checked"


@pytest.mark.parametrize("model, parameters, stop, tol, agree", [
    ("OneBarTether", dict(inclination=20 * DEG, eps=0.3, theta=-0.05, phi=0.02), 4 * math.pi,
     1e-11, 1e-9),
    ("TwoBarTether", dict(inclination=20 * DEG, eps1=0.3, theta1=-0.05, phi1=0.02),
     2 * math.pi, 1e-11, 1e-9),
    ("SpinPlaneAveraged", dict(eccentricity=0.75, spin_rate0=20.0, current=2.0,
                               dipole_tilt=0.3, earth_rotation_rate=7e-4), 4 * math.pi,
     1e-11, 1e-9),
    ("SpinningTether", dict(eccentricity=0.75, spin_rate0=50.0, current=1.0), 0.5, 1e-11,
     1e-8),
])
def test_taylor_runs_agree_with_the_other_integrators(model, parameters, stop, tol, agree):
    """One fmi2DoStep with the Taylor integrator ends where GBS at cs_tolerance 1e-13 does
    (the same ODE: Taylor uses the generated recurrences, GBS the C right-hand side), and
    the agreement tightens with the tolerance."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path(model))
    states = [d.variable.derivative.name for d in fmu.model_description.derivatives]

    def end(integrator, tolerance):
        with fmu.instantiate("CoSimulation") as inst:
            inst.initialize(dict(parameters, cs_integrator=integrator,
                                 cs_tolerance=tolerance), 0.0, stop)
            inst.do_step(0.0, stop)
            return inst.get(states)

    ref = end(GBS, 1e-13)
    err = float(np.max(np.abs(end(TAYLOR, tol) - ref)))
    loose = float(np.max(np.abs(end(TAYLOR, 1e-6) - ref)))
    assert err < agree, err
    assert err < loose, (err, loose)


def test_communication_steps_shorter_than_the_natural_step_take_a_lower_order():
    """A controller sampling faster than the integrator steps (SpinningTether, Omega = 30,
    100 samples per spin, cs_tolerance 1e-8): each short fmi2DoStep is one step whose
    series stops at the lowest order that meets the step-size criterion over it (6
    coefficients against the 14 of a full step: the log's right-hand-side count), and 2000
    such steps end within 1e-8 of GBS at 1e-13 in one call, as 20 communication steps of
    the full order (100x longer) do (measured: 1.1e-9 and 2.7e-9; 2000 full-order steps
    were at 3e-12, far below what the tolerance asks)."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path("SpinningTether"))
    states = [d.variable.derivative.name for d in fmu.model_description.derivatives]
    parameters = dict(spin_rate0=30.0, eccentricity=0.2, inclination=50 * DEG)
    h = (2 * math.pi / 30) / 100
    stop = 2000 * h

    def run(steps, integrator=TAYLOR, tolerance=1e-8):
        with fmu.instantiate("CoSimulation", logging_on=True) as inst:
            inst.setDebugLogging(True, ["logIntegrator"])
            inst.initialize(dict(parameters, cs_integrator=integrator,
                                 cs_tolerance=tolerance), 0.0, stop)
            for k in range(steps):
                inst.do_step(k * stop / steps, stop / steps)
            rhs = [int(m.text.split(" rhs)")[0].rsplit(" ", 1)[1]) for m in inst.messages
                   if "fmi2DoStep to" in m.text]
            return inst.get(states), rhs

    ref, _ = run(1, GBS, 1e-13)
    short, rhs = run(2000)
    per_call = np.diff(rhs)
    assert rhs[0] == 14 and set(per_call.tolist()) == {6}, (rhs[:3], set(per_call.tolist()))
    err_short = float(np.max(np.abs(short - ref)))
    err_long = float(np.max(np.abs(run(20)[0] - ref)))
    assert err_short < 1e-8, err_short
    assert err_long < 1e-8, err_long


def test_fixed_taylor_steps_are_equal_steps_of_the_order_for_the_tolerance():
    """cs_fixed_step with the Taylor integrator: ceil(T/h) equal steps (logged), a result
    within 1e-12 of the adaptive run, and the same arithmetic for nearby starts (a smooth
    map: the central difference of the end point is that of a linear map to 1e-7)."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path("OneBarTether"))
    base = dict(inclination=20 * DEG, eps=0.3, phi=0.02, cs_integrator=TAYLOR,
                cs_tolerance=1e-12)

    def end(theta, fixed):
        with fmu.instantiate("CoSimulation", logging_on=True) as inst:
            inst.setDebugLogging(True, ["logIntegrator"])
            inst.initialize(dict(base, theta=theta, cs_fixed_step=fixed), 0.0, 2 * math.pi)
            inst.do_step(0.0, 2 * math.pi)
            steps = [m.text for m in inst.messages if "fmi2DoStep to" in m.text]
            return inst.get(["theta", "phi", "theta_rate", "phi_rate"]), steps[-1]

    adaptive, _ = end(-0.05, 0.0)
    fixed, log = end(-0.05, math.pi / 20)
    assert ": 40 steps" in log, log
    assert np.max(np.abs(fixed - adaptive)) < 1e-12
    d = 1e-4
    plus, minus = end(-0.05 + d, math.pi / 20)[0], end(-0.05 - d, math.pi / 20)[0]
    plus2, minus2 = end(-0.05 + 2 * d, math.pi / 20)[0], end(-0.05 - 2 * d, math.pi / 20)[0]
    c1, c2 = (plus - minus) / (2 * d), (plus2 - minus2) / (4 * d)
    assert np.max(np.abs(c1 - c2)) < 1e-7 * max(1.0, float(np.max(np.abs(c1))))


def test_a_refused_point_discards_the_step_and_keeps_the_state():
    """Fixed Taylor steps far too long for the spin (0.5 time units at Omega = 50): the
    series end off the unit sphere, the model refuses the point (|iB| check), and the FMU
    returns fmi2Discard with the model's reason, the state kept at the last accepted step."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path("SpinningTether"))
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize(dict(spin_rate0=50.0, cs_integrator=TAYLOR, cs_fixed_step=0.5),
                        0.0, 2.0)
        start = inst.get(["iB_x", "iB_y", "iB_z"])
        with pytest.raises(FMIError) as info:
            inst.do_step(0.0, 2.0)
        assert info.value.status == 2          # fmi2Discard
        assert "unit vector" in str(info.value) and "fixed Taylor steps" in str(info.value)
        assert inst.getRealStatus(2) == 0.0      # fmi2LastSuccessfulTime
        assert np.array_equal(inst.get(["iB_x", "iB_y", "iB_z"]), start)


@pytest.mark.parametrize("model, refused", [("SpinningTether", [3.0, 1.5, 4.0]),
                                            ("TetheredFormation", [2.0, 0.5])])
def test_cs_integrator_takes_only_the_model_codes(model, refused):
    """cs_integrator is one of the codes listed in its description (here: a code of an
    integrator the model does not have, a fraction, out of range): refused by name."""
    fmu = ExtractedFMU(spintether_fmu.fmu_path(model))
    for code in refused:
        with fmu.instantiate("CoSimulation") as inst:
            inst.setupExperiment(startTime=0.0)
            inst.enterInitializationMode()
            with pytest.raises(FMIError, match="cs_integrator"):
                inst.set({"cs_integrator": code})


@pytest.mark.parametrize("model", ["spinning_tether", "spin_plane_averaged"])
def test_generated_taylor_programs_are_up_to_date(model):
    """derive.py regenerates the Taylor programs (and SpinPlaneAveraged's equations) and
    finds the committed files unchanged."""
    script = spintether_fmu.source_root() / model / "derive.py"
    result = subprocess.run([sys.executable, str(script), "--check"], capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "up to date" in result.stdout


@pytest.fixture(scope="module")
def jet_program(tmp_path_factory):
    """tests/c/taylor_jet.c linked with a model's shipped sources/model.c, per model."""
    built = {}

    def build(model: str) -> Path:
        if model not in built:
            built[model] = program_with_shipped_sources(
                model, "taylor_jet.c", tmp_path_factory.mktemp(f"taylor_jet_{model}"))
        return built[model]

    return build


@pytest.mark.parametrize("model", sorted(CASES))
def test_the_recurrences_stop_at_the_order_the_jet_needs(model, jet_program):
    """x_[k+1] = f_[k]/(k+1): a jet of order p needs every node's coefficients up to p - 1
    only. The generated recurrences write no workspace entry of index p or above (they
    once computed a whole order more, the costliest: k terms per product at order k, 1.1x
    to 1.3x of the step on TwoBarTether at orders 18 to 6), and their coefficients are bit
    for bit those of a longer jet."""
    for order in (1, 3, 8, 20):
        out = subprocess.run([str(jet_program(model)), str(order)], capture_output=True,
                             text=True, check=True).stdout.split()
        report = dict(zip(out[::2], map(int, out[1::2])))
        assert report == {"status": 0, "beyond": 0, "differ": 0}, (order, report)


def _cpu_flags() -> set[str]:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def _versioned_platform() -> bool:
    """Where ODE_TAYLOR_CLONES versions the recurrences: GCC on x86-64 glibc Linux."""
    import platform

    from spintether_fmu.build import compiler

    version = subprocess.run([compiler(), "-dumpfullversion"], capture_output=True,
                             text=True).stdout
    return (sys.platform == "linux" and platform.machine() == "x86_64"
            and platform.libc_ver()[0] == "glibc"
            and "clang" not in Path(compiler()).name and version.split(".")[0].isdigit()
            and int(version.split(".")[0]) >= 11)


def _baseline_only(model: str, work: Path) -> Path:
    """A copy of the model's FMU whose binary is rebuilt from its shipped sources by the
    package's own compile step (its flags) with -DODE_TAYLOR_CLONES= (the baseline x86-64
    recurrences alone)."""
    import shutil

    from spintether_fmu.build import _compile, compiler, fmi_headers_dir

    unzipped = extract_built_fmu(model, work / "fmu")
    shipped = unzipped / "sources"
    binary = next((unzipped / "binaries" / "linux64").glob("*.so"))
    _compile(compiler(), sorted(shipped.glob("*.c")), [shipped, fmi_headers_dir()], binary,
             ["-DODE_TAYLOR_CLONES="])
    out = work / f"{model}.fmu"
    shutil.make_archive(str(out.with_suffix("")), "zip", unzipped)
    out.with_suffix(".zip").rename(out)
    return out


@pytest.mark.long
@pytest.mark.parametrize("model", sorted(CASES))
def test_the_cpu_versions_of_the_recurrences_run_bit_for_bit_alike(model, tmp_path):
    """The generated recurrences are built for x86-64-v4 and -v3 besides the baseline (GCC
    target_clones; the loader takes the widest the CPU has). The versions do the same
    operations in the same order: a 20-orbit Taylor run (one fmi2DoStep) of the shipped
    FMU on this CPU and of the same sources built for the baseline alone end in the same
    state bit for bit, for every parameter set of CASES (every program variant). Skipped
    where the versions are not built (not GCC on x86-64 glibc Linux) or the CPU has no
    AVX2 (both builds would then run the baseline)."""
    if not _versioned_platform():
        pytest.skip("the recurrences are versioned by GCC on x86-64 glibc Linux only")
    if "avx2" not in _cpu_flags():
        pytest.skip("this CPU has no AVX2: the shipped FMU runs the baseline version")
    fmus = [open_fmu(spintether_fmu.fmu_path(model)),
            open_fmu(_baseline_only(model, tmp_path))]
    names = [v.name for v in fmus[0].model_description.modelVariables if v.type == "Real"]
    stop = 2 * math.pi * 20
    for parameters in CASES[model]:
        ends = []
        for fmu in fmus:
            with fmu.instantiate("CoSimulation") as inst:
                inst.initialize(dict(parameters, cs_integrator=2, cs_tolerance=1e-10), 0.0,
                                stop)
                inst.do_step(0.0, stop)
                ends.append(np.asarray(inst.get(names)))
        assert np.all(np.isfinite(ends[0])), (model, parameters)
        assert np.array_equal(ends[0], ends[1]), (model, parameters,
                                                  np.max(np.abs(ends[0] - ends[1])))


def test_the_shipped_binaries_carry_the_avx2_and_avx512_versions(tmp_path):
    """On GCC/x86-64/glibc every Taylor program of the shipped binaries has its x86-64-v3
    and -v4 versions beside the baseline (the symbols GCC gives target_clones)."""
    import shutil

    if not _versioned_platform() or shutil.which("nm") is None:
        pytest.skip("versions are built by GCC on x86-64 glibc Linux (and nm reads them)")
    for model in sorted(CASES):
        unzipped = extract_built_fmu(model, tmp_path / model)
        binary = next((unzipped / "binaries" / "linux64").glob("*.so"))
        symbols = subprocess.run(["nm", str(binary)], capture_output=True, text=True,
                                 check=True).stdout
        for name in programs(model):
            for version in ("default", "arch_x86_64_v3", "arch_x86_64_v4"):
                assert f"{name}_taylor.{version}" in symbols, (model, name, version)
