"""What an FMU tells a tool and its user by itself (issue: packaging and everyday use):
angles declare the display unit deg in modelDescription.xml, and documentation/index.html
stands alone (nothing of the repository: no tests/, derivation scripts or specs) with a
"Using this FMU from a tool" section."""

from __future__ import annotations

import importlib
import math
import re
import xml.etree.ElementTree as ET
import zipfile
from html.parser import HTMLParser

import fmpy
import pytest
from fmpy.validation import validate_fmu

import spintether_fmu
from spintether_fmu.units import display_unit, parse_unit

MODELS = spintether_fmu.models()
#: what only a checkout has: naming it in an FMU points the reader at nothing
REPOSITORY = re.compile(r"tests/|test_\w+\.py|derive\.py|reference_rhs|scripts/|bench/|"
                        r"fmu_src|\bspecs?\b|spec's|\.md\b|repository only", re.I)


def member(model: str, name: str) -> str:
    with zipfile.ZipFile(spintether_fmu.fmu_path(model)) as zf:
        return zf.read(name).decode("utf-8")


def test_display_unit_of_angle_units():
    assert display_unit("rad") == ("deg", pytest.approx(180 / math.pi))
    assert display_unit("rad/s") == ("deg/s", pytest.approx(180 / math.pi))
    assert display_unit("rad2") == ("deg2", pytest.approx((180 / math.pi) ** 2))
    assert display_unit("1") is None and display_unit("kg.m2") is None


@pytest.mark.parametrize("model", MODELS)
def test_angles_declare_degrees_as_display_unit(model):
    """Every Real variable whose unit has rad in it names the deg display unit, which its
    UnitDefinitions entry defines with factor 180/π (FMI 2.0: value in deg = factor × value
    in rad); FMPy reads it, and the modelDescription validates against the FMI schema."""
    root = ET.fromstring(member(model, "modelDescription.xml"))
    defined = {u.get("name"): u for u in root.iter("Unit")}
    angles = 0
    for sv in root.iter("ScalarVariable"):
        real = sv.find("Real")
        if real is None or not parse_unit(real.get("unit"))[1].get("rad"):
            assert real is None or real.get("displayUnit") is None, sv.get("name")
            continue
        angles += 1
        name, factor = display_unit(real.get("unit"))
        assert real.get("displayUnit") == name, sv.get("name")
        shown = defined[real.get("unit")].find(f"DisplayUnit[@name='{name}']")
        assert float(shown.get("factor")) == pytest.approx(factor, rel=1e-15)
    assert angles > 0
    md = fmpy.read_model_description(str(spintether_fmu.fmu_path(model)))
    rad = [u for u in md.unitDefinitions if u.name == "rad"]
    assert not rad or [d.name for d in rad[0].displayUnits] == ["deg"]
    assert validate_fmu(str(spintether_fmu.fmu_path(model))) == []


class _Sections(HTMLParser):
    """Text of the page, and the text under each h2 heading."""

    def __init__(self):
        super().__init__()
        self.text, self.sections, self._h2, self._current = [], {}, False, None

    def handle_starttag(self, tag, attrs):
        self._h2 = tag == "h2"

    def handle_endtag(self, tag):
        self._h2 = False

    def handle_data(self, data):
        self.text.append(data)
        if self._h2:
            self._current = data.strip()
            self.sections[self._current] = []
        elif self._current:
            self.sections[self._current].append(data)


@pytest.mark.parametrize("model", MODELS)
def test_the_documentation_stands_alone_and_says_how_to_use_the_fmu(model):
    """documentation/index.html names nothing that only the repository has, and its
    'Using this FMU from a tool' section gives the time and its unit, every parameter,
    input and settable start value, cs_tolerance, the log categories, and the package's
    helper functions (for the current of the electrodynamic models), each of which
    exists."""
    page = member(model, "documentation/index.html")
    parser = _Sections()
    parser.feed(page)
    text = " ".join(parser.text)
    assert not REPOSITORY.findall(text), REPOSITORY.findall(text)
    usage = " ".join(parser.sections["Using this FMU from a tool"])
    decl = spintether_fmu.describe(model)
    assert decl.time_description in usage
    assert ("unit: dimensionless" if decl.time_unit == "1" else f"unit: {decl.time_unit}") \
        in usage
    for var in decl.variables:
        if var.causality in ("parameter", "input") or (
                var.kind == "state" and var.initial in ("exact", "approx")):
            assert var.name in usage, var.name
    assert "cs_tolerance" in usage and "logStatusDiscard" in usage
    helpers = re.findall(r"spintether_fmu\.(\w+)\.(\w+)", usage)
    if any(v.name.startswith(("eps", "current")) for v in decl.by_kind("input")):
        assert helpers, "no helper named for the current"
    for module, name in helpers:
        assert callable(getattr(importlib.import_module(f"spintether_fmu.{module}"), name))
