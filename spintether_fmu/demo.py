"""The main demo: build every FMU, then simulate the two-bar tether and plot it."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def run_demo(out: Path, orbits: float = 10.0, eps: float = 0.3) -> dict[str, Path]:
    """Build all FMUs and simulate the ProSEDS two-bar tether under a constant current.

    Parameters
    ----------
    out : path
        Folder for ``two_bar.png`` and ``two_bar.csv``.
    orbits : float
        Simulated time in orbits (FMU time ν = 2π per orbit).
    eps : float
        The current parameter ε1 of the conductive inner bar (ε2 = 0, ProSEDS).

    Returns
    -------
    dict
        Paths of what was written.
    """
    import fmpy
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .registry import fmu_path, models

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for name in models():
        print(f"built {fmu_path(name)}")
    fmu = fmu_path("TwoBarTether")
    stop = 2 * np.pi * orbits
    inputs = np.array([(0.0, eps, 0.0), (stop, eps, 0.0)],
                      dtype=[("time", float), ("eps1", float), ("eps2", float)])
    names = ["theta1", "phi1", "theta2", "phi2", "jacobi"]
    result = fmpy.simulate_fmu(str(fmu), fmi_type="CoSimulation", stop_time=stop,
                               output_interval=stop / 2000, input=inputs, output=names)
    orbit = result["time"] / (2 * np.pi)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for k, (name, label) in enumerate((("theta", "in-plane angle θ [deg]"),
                                        ("phi", "out-of-plane angle φ [deg]"))):
        for bar in (1, 2):
            axes[k].plot(orbit, np.degrees(result[f"{name}{bar}"]), label=f"bar {bar}")
        axes[k].set_ylabel(label)
        axes[k].grid(True, alpha=0.3)
        axes[k].legend()
    axes[1].set_xlabel("orbits")
    fig.suptitle(f"ProSEDS two-bar tether, constant current ε1 = {eps}")
    fig.tight_layout()
    png = out / "two_bar.png"
    fig.savefig(png, dpi=120)
    plt.close(fig)
    csv = out / "two_bar.csv"
    fmpy.util.write_csv(str(csv), result)
    print(f"wrote {png} and {csv}")
    return {"plot": png, "csv": csv}
