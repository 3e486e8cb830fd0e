"""Benchmark 5: the FMUs' own integrators against heyoka (Taylor's method, LLVM-compiled),
at equal end-state accuracy, for every model with an explicit ODE.

Both integrate the same equations: heyoka gets the Taylor program that the model's
derive.py generates for the FMU (``taylor_program.py``, the elementary operations of the
right-hand side; for TwoBarTether the mass-matrix system solved by elimination), built with
:mod:`taylor_programs`. Same start (the FMU's initialized state), same end-state error
against a reference (heyoka in extended precision, ``long double``, tol 1e-19), targets
1e-6 and 1e-9, runs of 20 and 1000 orbits (``--quick``: 20). Each path runs at the loosest
tolerance that meets the target, found on the grid 10^(-k/2) and then refined between the last
grid point that misses and the first that meets, in steps of 10^(1/8) (on the coarse grid
alone the choice was decided by where the grid falls: a factor 10^(1/2) in tolerance changes
heyoka's order or our step by a step of the grid), timed as the best of 3; the FMU at
its fastest Co-Simulation integrator (Taylor, GBS, DOPRI5: each one's time is in the
detail). Each side is set up once per tolerance, untimed: heyoka builds its integrator (JIT
compilation included) and the FMU is reset and initialized with that ``cs_tolerance`` and
its FMU state taken. A timed run then restarts from the start state and integrates the
whole run: heyoka sets time and state and propagates; the FMU sets its FMU state and takes
one fmi2DoStep. The time is the best of at least 3 runs (more for runs under 30 ms, up to
0.1 s of runs, so that the short ones are not at the timer's noise). The ratio's times are
then taken again, heyoka and every FMU integrator within 2x of the fastest timed in turn (at
least 5 rounds, up to 0.5 s), and the fastest of that round is the FMU's: on a shared
machine the speed drifts between minutes, and timing in turn keeps the drift out of both
the choice and the ratio.

heyoka is a benchmark-only dependency (``pip install heyoka``, extra ``bench``): without it
the rows are skipped.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

import spintether_fmu
from spintether_fmu.fmi import FMIError, open_fmu

from common import Row, alternated_best
from taylor_programs import heyoka_system, program_for

DEG = math.pi / 180
TARGETS = (1e-6, 1e-9)
FMU_TOLERANCES = [10 ** (-k / 2) for k in range(8, 29)]       # 1e-4 .. 1e-14
HEYOKA_TOLERANCES = [10 ** (-k / 2) for k in range(8, 33)]    # 1e-4 .. 1e-16
INTEGRATORS = {"taylor": 2, "gbs": 1, "dopri5": 0}


@dataclass
class Case:
    """A model run: parameters (and inputs), the states compared and their scales."""

    model: str
    parameters: dict
    states: list[str]
    scale: dict[str, float] = field(default_factory=dict)    # error = |dx| / scale

    def error(self, x: np.ndarray, ref: np.ndarray) -> float:
        s = np.array([self.scale.get(n, 1.0) for n in self.states])
        return float(np.max(np.abs(x - ref) / s))


SPIN = dict(inclination=50 * DEG, eccentricity=0.75, spin_rate0=50.0, theta0=30 * DEG,
            beta0=70 * DEG)
CASES = [
    Case("SpinningTether", dict(SPIN, phi0=0.0),
         ["iB_x", "iB_y", "iB_z", "h_x", "h_y", "h_z"], {"h_x": 50, "h_y": 50, "h_z": 50}),
    Case("SpinPlaneAveraged", dict(SPIN), ["k_x", "k_y", "k_z", "spin_rate"],
         {"spin_rate": 50}),
    Case("OneBarTether", dict(inclination=20 * DEG, eps=0.3, theta=-0.05, phi=0.02),
         ["theta", "phi", "theta_rate", "phi_rate"]),
    Case("TwoBarTether", dict(inclination=20 * DEG, eps1=0.3, theta1=-0.05, phi1=0.02,
                              theta2=0.03, phi2=-0.01),
         ["theta1", "phi1", "theta2", "phi2", "theta1_rate", "phi1_rate", "theta2_rate",
          "phi2_rate"]),
]


def best_of(fn, repeat: int = 3, budget: float = 0.1, most: int = 50) -> float:
    """Least time of ``repeat`` calls, or of as many as fit in ``budget`` seconds (at most
    ``most``)."""
    return alternated_best([fn], repeat, budget, most)[0]


class FMUPath:
    """One Co-Simulation instance, reused (reset) for every run."""

    def __init__(self, case: Case):
        self.case = case
        self.fmu = open_fmu(spintether_fmu.fmu_path(case.model))
        self.inst = self.fmu.instantiate("CoSimulation")
        names = [v.name for v in self.fmu.model_description.modelVariables if v.type == "Real"]
        self.inst.initialize(case.parameters, 0.0)
        self.values = dict(zip(names, self.inst.get(names)))     # after initialization
        self.state_names = [d.variable.derivative.name
                            for d in self.fmu.model_description.derivatives]
        self._prepared = None                                    # (key, FMU state)
        # the end state through the package's allocation-free reader (fixed value
        # references; inst.get looks the names up at every call, ~10 us of a 0.2 ms run)
        self._read = self.inst.real_reader(case.states)

    def _start(self, integrator: str, tol: float, stop: float):
        """The FMU state right after initialization with this integrator and tolerance
        (prepared once per setting, untimed: the counterpart of building heyoka's
        integrator)."""
        key = (integrator, tol, stop)
        if self._prepared is None or self._prepared[0] != key:
            self.inst.reset()
            if self._prepared is not None:
                self.inst.free_state(self._prepared[1])
            self.inst.initialize(dict(self.case.parameters, cs_tolerance=tol,
                                      cs_integrator=INTEGRATORS[integrator]), 0.0, stop)
            self._prepared = (key, self.inst.get_state())
        return self._prepared[1]

    def run(self, integrator: str, tol: float, stop: float, chunk: float | None = None
            ) -> np.ndarray:
        """The end state after ``stop``: one fmi2DoStep, or steps of ``chunk`` (one call
        takes at most 10^6 internal steps: a run of 10^4 orbits needs several)."""
        self.inst.set_state(self._start(integrator, tol, stop))
        if chunk is None:
            self.inst.do_step(0.0, stop)
        else:
            calls = max(1, math.ceil(stop / chunk - 1e-9))
            for k in range(calls):
                self.inst.do_step(k * stop / calls, stop / calls)
        return self._read().copy()

    def close(self):
        if self._prepared is not None:
            self.inst.free_state(self._prepared[1])
        self.inst.free()


class HeyokaPath:
    """heyoka on the FMU's Taylor program, from the FMU's initialized state."""

    def __init__(self, fmu: FMUPath):
        import heyoka as hy

        self.hy = hy
        _, program = program_for(fmu.case.model, fmu.values)
        self.system, self.x0 = heyoka_system(program, fmu.values, fmu.values, 0.0)
        self.index = [program["states"].index(n) for n in fmu.case.states]
        self.integrators = {}
        self._start: dict = {}

    def integrator(self, tol: float, fp_type=float):
        key = (tol, fp_type)
        if key not in self.integrators:
            x0 = np.array(self.x0, dtype=fp_type)
            self.integrators[key] = self.hy.taylor_adaptive(self.system, x0, tol=fp_type(tol),
                                                            fp_type=fp_type)
        return self.integrators[key]

    def run(self, tol: float, stop: float, fp_type=float) -> np.ndarray:
        ta = self.integrator(tol, fp_type)
        if fp_type not in self._start:          # converted once: no allocation when timed
            self._start[fp_type] = np.array(self.x0, dtype=fp_type)
        ta.time = fp_type(0.0)
        ta.state[:] = self._start[fp_type]
        ta.propagate_until(fp_type(stop))
        return np.array(ta.state[self.index], dtype=float)

    def reference(self, stop: float) -> np.ndarray:
        ld = np.longdouble
        return self.run(1e-19, stop, fp_type=ld)


REFINE = 4     # steps of the refinement between two neighbours of the grid: 10^(1/8)


def cheapest(run, tolerances, error, targets):
    """For each target: (seconds, tol, error) at the loosest tolerance meeting it, or
    (nan, nan, best error reached).

    The tolerances are scanned loosest first; where a target is first met, the interval
    from the previous tolerance is refined (``REFINE`` geometric steps) and the loosest
    refined tolerance that meets it is taken."""
    found, best = {}, math.inf
    errors: dict[float, float] = {}

    def error_at(tol: float) -> float:
        if tol not in errors:
            try:
                errors[tol] = error(run(tol))
            except FMIError:
                errors[tol] = math.inf
        return errors[tol]

    previous = None
    for tol in tolerances:
        err = error_at(tol)
        best = min(best, err)
        for target in targets:
            if target in found or not err <= target:
                continue
            chosen = tol
            if previous is not None:
                ratio = tol / previous
                for k in range(1, REFINE):
                    finer = previous * ratio ** (k / REFINE)
                    err_finer = error_at(finer)
                    best = min(best, err_finer)
                    if err_finer <= target:
                        chosen = finer
                        break
            found[target] = (best_of(lambda: run(chosen)), chosen, errors[chosen])
        if len(found) == len(targets):
            break
        previous = tol
    return {t: found.get(t, (math.nan, math.nan, best)) for t in targets}


def _fmt(seconds, tol, err) -> str:
    if seconds != seconds:
        return f"not reached (best error {err:.1e})"
    return f"{seconds * 1e3:.1f} ms (tol {tol:.0e}, error {err:.1e})"


def compare(case: Case, orbits: int, integrators=("taylor", "gbs", "dopri5")) -> list[Row]:
    stop = 2 * math.pi * orbits
    fmu = FMUPath(case)
    hey = HeyokaPath(fmu)
    ref = hey.reference(stop)
    error = lambda x: case.error(x, ref)
    results = {"heyoka": cheapest(lambda tol: hey.run(tol, stop), HEYOKA_TOLERANCES, error,
                                  TARGETS)}
    for name in integrators:
        results[name] = cheapest(lambda tol: fmu.run(name, tol, stop), FMU_TOLERANCES, error,
                                 TARGETS)
    rows = []
    for target in TARGETS:
        ours = {n: results[n][target] for n in integrators}
        met = {n: r for n, r in ours.items() if r[0] == r[0]}
        h = results["heyoka"][target]
        if h[0] == h[0] and met:
            # heyoka and our integrators within 2x of the fastest of their own runs,
            # timed in turn: which one is fastest and the ratio from the same minutes
            least = min(r[0] for r in met.values())
            contenders = [n for n, r in met.items() if r[0] <= 2 * least]
            times = alternated_best(
                [lambda: hey.run(h[1], stop)] +
                [lambda n=n: fmu.run(n, ours[n][1], stop) for n in contenders])
            h = (times[0],) + h[1:]
            for n, t in zip(contenders, times[1:]):
                ours[n] = (t,) + ours[n][1:]
            fastest = min(contenders, key=lambda n: ours[n][0])
            ratio = times[0] / ours[fastest][0]
            note = (f" (heyoka and FMU {', '.join(contenders)} timed in turn; the other "
                    "integrators' times from their own runs)")
        else:
            fastest = min(ours, key=lambda n: ours[n][0] if ours[n][0] == ours[n][0]
                          else math.inf)
            ratio = math.nan
            note = (" -- no ratio: a path does not reach the target in double precision at "
                    "any tolerance of the grid")
        detail = (f"heyoka {_fmt(*h)}; FMU " + "; ".join(
            f"{n} {_fmt(*ours[n])}" for n in integrators) + note)
        rows.append(Row(f"{case.model} {orbits} orbits, end-state error <= {target:g}: "
                        f"heyoka / FMU ({fastest})", ratio, detail, goal=">= 1.0x"))
    fmu.close()
    return rows


def run(quick: bool = False) -> list[Row]:
    try:
        import heyoka  # noqa: F401
    except ImportError:
        print("bench_heyoka: heyoka not installed, its rows are skipped (pip install "
              "heyoka, or the bench extra)", file=sys.stderr)
        return []
    rows = []
    for orbits in (20,) if quick else (20, 1000):
        for case in CASES:
            # DOPRI5 over 1000 orbits at 1e-9 takes minutes: its 20-orbit rows show it
            integrators = ("taylor", "gbs", "dopri5") if orbits <= 20 else ("taylor", "gbs")
            rows += compare(case, orbits, integrators)
    return rows


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run(quick="--quick" in sys.argv)))
