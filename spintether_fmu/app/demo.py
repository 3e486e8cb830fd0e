"""The flagship demo: an electrodynamic tether driven into its lateral instability by a
constant drag current, and the same mean current modulated by a controller.

``spintether demo`` builds every FMU, then co-simulates three ProSEDS two-bar tethers
(i = 45°, mean ε1 = 0.5, 0 <= ε1 <= 1) for 50 orbits with Python controllers in the loop:

* ``constant``: ε1 = 0.5 held: the periodic orbit is unstable (largest Floquet multiplier
  ~1.07 per orbit, the out-of-plane skip-rope mode), the lateral motion grows;
* ``energy``: the energy-rate modulation baseline (``spintether_fmu.controllers.baselines``);
* ``lqr``: a periodic LQR about the exact periodic orbit (``spintether_fmu.controllers.lqr``), designed
  from the FMU's own directional derivatives.

It writes ``lateral_motion.png`` (lateral deviation per orbit, log scale, and the commanded
currents), ``two_bar_<law>.csv`` results, and prints the figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

PROSEDS = {"Lambda": 1 / 3, "delta1": 10 / 20.4, "delta2": 2 / 20.4,
           "inclination": math.radians(45.0)}
MEAN_EPS = 0.5
ORBIT = 2 * math.pi


def _lateral_deviation(result, states, x_orbit) -> np.ndarray:
    """Relative bend of the bars (θ2 − θ1, φ2 − φ1) away from its value on the periodic
    orbit at the same phase [rad]: the free lateral (skip-rope) motion."""
    X = np.column_stack([result[f"t.{s}"] for s in states])
    P = np.resize(x_orbit, X.shape)
    return np.hypot((X[:, 2] - X[:, 0]) - (P[:, 2] - P[:, 0]),
                    (X[:, 3] - X[:, 1]) - (P[:, 3] - P[:, 1]))


def run_demo(out: Path, orbits: int = 50, kick: float = 0.005) -> dict[str, object]:
    """Build all FMUs and run the comparison.

    Parameters
    ----------
    out : path
        Folder for the plot and the CSV results.
    orbits : int
        Simulated orbits (FMU time ν = 2π per orbit).
    kick : float
        Initial lateral offset of φ2 from the periodic orbit [rad].

    Returns
    -------
    dict
        ``{"plot": path, "growth": {law: last/first orbit's peak deviation},
        "per_orbit": {law: each orbit's peak deviation [rad]}, "mean_eps": {law: mean
        command}, "multipliers": {"open loop": largest |Floquet multiplier| at constant
        current, "periodic LQR": the closed loop's}}``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..controllers.baselines import ConstantCommand, EnergyCurrentModulation
    from ..controllers.lqr import PeriodicOrbitLQR
    from ..cosim.master import Master

    from ..registry import fmu_path, models

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in models():
        print(f"FMU ready: {fmu_path(name)}")   # built here if missing or stale
    lqr = PeriodicOrbitLQR("TwoBarTether", PROSEDS, nominal={"eps1": MEAN_EPS},
                           bounds={"eps1": [0.0, 2 * MEAN_EPS]},
                           symmetry=[1, -1, 1, -1, 1, -1, 1, -1], samples=128)
    multipliers = {"open loop": float(np.max(np.abs(lqr.open_loop_multipliers))),
                   "periodic LQR": float(np.max(np.abs(lqr.gain.closed_loop_multipliers)))}
    print(f"periodic orbit at eps1 = {MEAN_EPS}: largest Floquet multiplier "
          f"{multipliers['open loop']:.4f} per orbit (open loop), "
          f"{multipliers['periodic LQR']:.3f} with the LQR")
    x0 = lqr.orbit.x0.copy()
    x0[3] += kick
    laws = {
        "constant current": (ConstantCommand({"eps1": MEAN_EPS}, period=lqr.h), {}),
        "energy-rate law": (EnergyCurrentModulation(MEAN_EPS, gain=1.0, period=lqr.h),
                            {"power": "t.power_electrodynamic"}),
        "periodic LQR": (lqr, {s: f"t.{s}" for s in lqr.states}),
    }
    per_orbit, commands, growth, mean_eps = {}, {}, {}, {}
    for label, (ctrl, measurements) in laws.items():
        with Master() as m:
            m.add_fmu("t", "TwoBarTether", kind="CoSimulation",
                      parameters={**PROSEDS, **dict(zip(lqr.states, x0))})
            m.add_controller(ctrl, measurements, {"eps1": "t.eps1"}, period=lqr.h,
                             name="ctrl")
            r = m.run(stop_time=orbits * ORBIT, output_interval=lqr.h,
                      outputs=[f"t.{s}" for s in lqr.states] + ["t.eps1", "t.bend_angle"])
        dev = _lateral_deviation(r, lqr.states, lqr.x_orbit)
        per_orbit[label] = dev[: orbits * 128].reshape(orbits, 128).max(axis=1)
        commands[label] = (r.time, r["t.eps1"])
        growth[label] = float(per_orbit[label][-1] / per_orbit[label][0])
        mean_eps[label] = float(np.mean(r.controllers["ctrl"].commands["eps1"]))
        r.to_csv(out / f"two_bar_{label.split()[0]}.csv")
        print(f"{label:17s}: lateral deviation {np.degrees(per_orbit[label][0]):.3f} deg "
              f"(orbit 1) -> {np.degrees(per_orbit[label][-1]):.3g} deg (orbit {orbits}), "
              f"x{growth[label]:.3g}; mean eps1 {mean_eps[label]:.4f}; "
              f"wall {r.metadata['wall_seconds']:.2f} s")

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 7),
                                   gridspec_kw={"height_ratios": [2, 1]})
    n = np.arange(1, orbits + 1)
    for label, dev in per_orbit.items():
        ax1.semilogy(n, np.degrees(dev), marker="o", ms=3, label=label)
    floor = per_orbit["periodic LQR"]
    if floor[-1] < 1e-9 * floor[0]:        # the LQR reaches what the integration resolves
        ax1.annotate("the accuracy of the integration", (orbits, np.degrees(floor[-1])),
                     xytext=(0, 8), textcoords="offset points", ha="right", fontsize="small")
    ax1.set_ylabel("peak lateral deviation from\nthe periodic orbit, per orbit [deg]")
    ax1.set_xlabel("orbit")
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend()
    for label, (t, eps) in commands.items():
        ax2.plot(t / ORBIT, eps, lw=0.8, label=label)
    ax2.set_ylabel("commanded ε1")
    ax2.set_xlabel("orbits (the first six)")
    ax2.legend(fontsize="small", ncol=3, loc="lower right")
    ax2.set_xlim(0, 6)
    ax2.grid(True, alpha=0.3)
    fig.suptitle("ProSEDS two-bar tether, i = 45°, mean drag current ε1 = 0.5:\n"
                 "constant current vs current modulation (co-simulated FMUs + Python "
                 "controllers)")
    fig.tight_layout()
    png = out / "lateral_motion.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    print(f"wrote {png}")
    return {"plot": png, "growth": growth, "mean_eps": mean_eps, "multipliers": multipliers,
            "per_orbit": {law: dev.tolist() for law, dev in per_orbit.items()}}
