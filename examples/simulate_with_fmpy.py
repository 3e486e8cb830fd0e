"""Simulate one of our FMUs with plain FMPy, as any FMPy user would.

    python examples/simulate_with_fmpy.py --orbits 5 --out out/examples

The ProSEDS two-bar tether (the FMU's default parameters) with no current conserves its
Jacobi integral; the script prints its drift and writes a CSV (and a plot with --plot).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import fmpy
import numpy as np

import spintether_fmu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orbits", type=float, default=5.0)
    parser.add_argument("--inclination-deg", type=float, default=20.0)
    parser.add_argument("--out", default="out/examples")
    parser.add_argument("--plot", action="store_true")
    args = parser.parse_args(argv)

    fmu = spintether_fmu.fmu_path("TwoBarTether")        # built on first use
    stop = 2 * np.pi * args.orbits                         # FMU time is nu: 2 pi per orbit
    result = fmpy.simulate_fmu(
        str(fmu), stop_time=stop, output_interval=stop / 1000, relative_tolerance=1e-10,
        start_values={"inclination": np.radians(args.inclination_deg),
                      "phi1": 0.05, "theta1": 0.1})
    drift = np.max(np.abs(result["jacobi"] - result["jacobi"][0]))
    print(f"TwoBarTether, {args.orbits:g} orbits: max |jacobi - jacobi(0)| = {drift:.3e}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fmpy.util.write_csv(str(out / "two_bar_fmpy.csv"), result)
    print(f"wrote {out / 'two_bar_fmpy.csv'}")
    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(8, 4))
        for name in ("theta1", "phi1", "theta2", "phi2"):
            ax.plot(result["time"] / (2 * np.pi), np.degrees(result[name]), label=name)
        ax.set_xlabel("orbits")
        ax.set_ylabel("angle [deg]")
        ax.legend()
        fig.savefig(out / "two_bar_fmpy.png", dpi=110)
        print(f"wrote {out / 'two_bar_fmpy.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
