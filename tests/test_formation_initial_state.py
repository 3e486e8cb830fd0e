"""The formation's initial-state solver, separated from the dynamics (issue: Structure):
it is compiled by the build as its own source, ships in sources/, and reports failure
through ModelDiag (the once ignored gravity evaluation)."""

from __future__ import annotations

import subprocess
import zipfile
from pathlib import Path

import pytest

import spintether_fmu

from fmu_cases import program_with_shipped_sources


@pytest.fixture(scope="module")
def solver(tmp_path_factory) -> Path:
    """tests/c/formation_initial_state.c linked with the FMU's shipped model.c and
    initial_state.c."""
    return program_with_shipped_sources("TetheredFormation", "formation_initial_state.c",
                                        tmp_path_factory.mktemp("formation_init"),
                                        ("model.c", "initial_state.c"))


def test_initial_state_solver_is_its_own_source_file():
    """initial_state.c is listed in both interfaces' SourceFiles, next to model.c, which
    keeps the equations (no initial-state code, and the dynamics it calls)."""
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(spintether_fmu.fmu_path("TetheredFormation")) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
        assert "sources/initial_state.c" in zf.namelist()
    for interface in ("ModelExchange", "CoSimulation"):
        files = {f.get("name") for f in root.find(interface).iter("File")}
        assert {"model.c", "initial_state.c"} <= files, interface
    model = (spintether_fmu.model_folder("TetheredFormation") / "model.c").read_text()
    assert "int MODEL_FN(derivatives)" in model and "static int gravity_difference" in model
    assert "rigid_motion_tensions" not in model and "pretension" not in model.lower().replace(
        "pretension_fraction", "")


def test_solver_places_the_default_formation(solver):
    """The default parameters give MODEL_OK and a frame rate near omega_c."""
    out = subprocess.run([str(solver)], capture_output=True, text=True, check=True).stdout
    status, rate = out.splitlines()[0].split()[1:]
    decl = spintether_fmu.describe("TetheredFormation")
    r = decl.variable("orbit_radius").start
    wc = (spintether_fmu.constants.MU_EARTH / r**3) ** 0.5
    assert int(status) == 0 and abs(float(rate) / wc - 1) < 1e-4


def test_solver_reports_a_body_at_the_earth_centre(solver):
    """A formation whose end body lands on the Earth's centre: MODEL_ERROR (2) and a
    message naming the body and the orbit radius."""
    out = subprocess.run([str(solver)], capture_output=True, text=True, check=True).stdout
    line = out.splitlines()[1]
    assert line.startswith("centre 2 the initial position of body e2 ("), line
    assert "is at the Earth's centre (orbit_radius = 40000 m)" in line, line
