"""Rebuild a source FMU from its sources/ as another tool would, then run it.

    python examples/rebuild_source_fmu.py OneBarTether --work out/rebuild

Extracts the FMU, deletes its binary, compiles sources/ with FMPy's CMake build (the
headers are the importer's own), simulates the rebuilt FMU and compares it with ours.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import fmpy
import numpy as np
from fmpy.build import build_platform_binary

import spintether_fmu


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model", nargs="?", default="OneBarTether",
                        choices=spintether_fmu.models())
    parser.add_argument("--work", default="out/rebuild")
    args = parser.parse_args(argv)

    work = Path(args.work).resolve()      # CMake runs in its build folder
    shutil.rmtree(work, ignore_errors=True)
    unzipdir = work / args.model
    fmpy.extract(str(spintether_fmu.fmu_path(args.model)), unzipdir=str(unzipdir))
    shutil.rmtree(unzipdir / "binaries")
    (work / "cmake").mkdir(parents=True)
    build_platform_binary(unzipdir, build_dir=work / "cmake")
    md = fmpy.read_model_description(str(unzipdir))
    stop = float(md.defaultExperiment.stopTime)
    ours = fmpy.simulate_fmu(str(spintether_fmu.fmu_path(args.model)), stop_time=stop)
    theirs = fmpy.simulate_fmu(str(unzipdir), stop_time=stop)
    worst = max(float(np.max(np.abs(ours[n] - theirs[n]))) for n in ours.dtype.names)
    print(f"{args.model}: rebuilt from sources/, max difference to our binary {worst:.3e}")
    return 0 if worst < 1e-9 else 1


if __name__ == "__main__":
    raise SystemExit(main())
