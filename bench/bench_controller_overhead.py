"""Benchmark 3: controller in the loop. SpinningTether (Co-Simulation), Omega = 30, 20
orbits, a controller sampled 100 times per spin (about 60 000 samples); the master's
overhead per sample, beyond the controller's own time, against the same run without a
controller (one communication step per output point)."""

from __future__ import annotations

import math
import time

from spintether_fmu.cosim.master import Master

from common import Row

SPIN = 30.0


class HoldCurrent:
    """The cheapest possible controller: read one measurement, command a constant."""

    def __init__(self, period: float):
        self.period = period

    def reset(self, t0: float) -> None:
        pass

    def step(self, t, measurements):
        return {"current": 0.0}


def _run(orbits: float, with_controller: bool) -> tuple[float, float, int]:
    stop = 2 * math.pi * orbits
    period = (2 * math.pi / SPIN) / 100
    with Master() as m:
        m.add_fmu("t", "SpinningTether", kind="CoSimulation",
                  parameters={"spin_rate0": SPIN, "eccentricity": 0.2,
                              "inclination": math.radians(50), "cs_tolerance": 1e-8})
        if with_controller:
            m.add_controller(HoldCurrent(period), {"phi": "t.phi"}, {"current": "t.current"},
                             name="hold")
        m.run(stop_time=stop / 50, output_interval=stop / 50 / 10)      # warm-up
        t0 = time.perf_counter()
        r = m.run(stop_time=stop, output_interval=stop / 200, outputs=["t.phi"])
        wall = time.perf_counter() - t0
    controller_time = sum(r.controllers["hold"].step_seconds) if with_controller else 0.0
    samples = r.metadata["controllers"]["hold"]["samples"] if with_controller else 0
    return wall, controller_time, samples


def fmi_call_costs(n: int = 100_000) -> dict[str, float]:
    """Seconds per call of the master's FMI accessors (fmi2GetReal of one variable through
    a prepared reader, fmi2SetReal through a writer) and of FMPy's own getReal."""
    import spintether_fmu
    from spintether_fmu.fmi import ExtractedFMU

    fmu = ExtractedFMU(spintether_fmu.fmu_path("SpinningTether"))
    with fmu.instantiate("CoSimulation") as inst:
        inst.initialize()
        read, write = inst.real_reader(["phi"]), inst.real_writer(["current"])
        vr = inst.vr(["phi"])
        costs = {}
        for name, fn in (("reader", read), ("writer", lambda: write((0.0,))),
                         ("fmpy getReal", lambda: inst._fmu.getReal(vr))):
            t0 = time.perf_counter()
            for _ in range(n):
                fn()
            costs[name] = (time.perf_counter() - t0) / n
    return costs


def run(quick: bool = False) -> list[Row]:
    costs = fmi_call_costs(20_000 if quick else 100_000)
    rows = [Row("FMI call: FMPy getReal vs the master's prepared reader (1 variable)",
                costs["fmpy getReal"] / costs["reader"],
                f"reader {costs['reader'] * 1e6:.2f} us, writer {costs['writer'] * 1e6:.2f} us,"
                f" FMPy getReal {costs['fmpy getReal'] * 1e6:.2f} us per call")]
    orbits = 2 if quick else 20
    bare, _, _ = _run(orbits, False)
    loop, ctrl, samples = _run(orbits, True)
    per_sample = (loop - bare - ctrl) / samples
    return rows + [Row("controller in the loop: run with a 100-samples-per-spin controller vs "
                "without", loop / bare,
                f"{samples} samples; master overhead {per_sample * 1e6:.1f} us/sample beyond "
                f"the controller's own {ctrl / samples * 1e6:.1f} us "
                f"({(loop - bare - ctrl) / loop * 100:.0f}% of the run); "
                f"without controller {bare:.2f} s, with {loop:.2f} s",
                goal="overhead <= 10 us/sample")]


if __name__ == "__main__":
    from common import machine, table

    print(machine())
    print(table(run()))
