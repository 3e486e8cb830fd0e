"""Co-simulate a tether FMU with a Python controller in the loop, from a script.

    python examples/controller_in_the_loop.py --orbits 20 --gain 1.0 --out out/examples

The two-bar tether (ProSEDS) carries a mean drag current eps0; the controller modulates
it with the in-plane libration rate, eps1 = eps0 + gain * theta1', clipped to [0, 2 eps0]
and sampled 20 times per radian of orbit, which damps the libration the current excites.
The script runs the open loop (gain 0) and the closed loop and prints both.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from spintether_fmu.controllers.baselines import LinearFeedback
from spintether_fmu.cosim.master import Master


def run(gain: float, orbits: float, eps0: float, inclination: float):
    with Master() as m:
        m.add_fmu("tether", "TwoBarTether", parameters={"inclination": inclination})
        law = LinearFeedback({"rate": gain}, command="eps1", offset=eps0, limit=2 * eps0,
                             period=0.05)
        m.add_controller(law, measurements={"rate": "tether.theta1_rate"},
                         commands={"eps1": "tether.eps1"}, name="libration_damper")
        return m.run(stop_time=2 * np.pi * orbits, output_interval=0.05,
                     outputs=["tether.theta1", "tether.phi1", "tether.eps1"])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orbits", type=float, default=20.0)
    parser.add_argument("--gain", type=float, default=1.0)
    parser.add_argument("--eps0", type=float, default=0.3)
    parser.add_argument("--inclination-deg", type=float, default=30.0)
    parser.add_argument("--out", default="out/examples")
    args = parser.parse_args(argv)
    out = Path(args.out)
    spreads = {}
    for label, gain in (("open loop", 0.0), ("closed loop", args.gain)):
        r = run(gain, args.orbits, args.eps0, np.radians(args.inclination_deg))
        late = r.time >= r.time[-1] * 0.75
        spreads[label] = float(np.ptp(r["theta1"][late]))
        print(f"{label:11s}: theta1 peak-to-peak over the last quarter "
              f"{np.degrees(spreads[label]):.4f} deg, mean eps1 {np.mean(r['eps1']):.4f}")
        r.save(out / f"two_bar_{label.replace(' ', '_')}.npz")
    print(f"libration reduced {spreads['open loop'] / spreads['closed loop']:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
