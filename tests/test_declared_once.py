"""Physical constants and shared variables are declared once (issue: Structure, "declared
once"): constants in fmu_src/common/constants.toml, read by the build (constants.h) and by
Python; variables of several models in a shared module's fragment, taken in by
``include``; C shared through fmu_src/shared/, never by one model reaching into another."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

import spintether_fmu
from spintether_fmu import constants, formation, spinning, two_bar
from spintether_fmu.build import build_fmu, is_stale
from spintether_fmu.constants import format_number, read_constants
from spintether_fmu.declaration import DeclarationError, read_declaration

from fmu_cases import TEST_MODELS, fmu_file

ROOT = Path(__file__).resolve().parent.parent
SRC = spintether_fmu.source_root()
TOML = read_constants(SRC)


def _code_files():
    """The C, TOML and Python files of the FMU sources and the package (tests excluded:
    they check values independently)."""
    for path in sorted(SRC.rglob("*")):
        if path.suffix in (".c", ".h", ".hpp", ".cpp", ".toml", ".py") and path.is_file():
            yield path
    yield from sorted((ROOT / "spintether_fmu").glob("*.py"))


def _where(path: Path) -> str:
    """A scanned file as the checkout names it: fmu_src/... for the model sources wherever
    they are installed (an sdist's tests scan the installed copy), else relative to the
    checkout."""
    if SRC in path.parents:
        return f"fmu_src/{path.relative_to(SRC).as_posix()}"
    return str(path.relative_to(ROOT)) if ROOT in path.parents else str(path)


def _literals(value: float) -> set[str]:
    """How a value may be written in C, TOML or Python."""
    forms = {repr(value), format_number(value)}
    if value == int(value) and abs(value) >= 1000:
        forms.add(str(int(value)))
    digits, _, exponent = f"{value:.15e}".partition("e")
    digits = digits.rstrip("0").rstrip(".")
    exp = int(exponent)
    for mantissa in {digits, digits + ".0" if "." not in digits else digits}:
        forms |= {f"{mantissa}e{exp}", f"{mantissa}e+{exp}", f"{mantissa}E{exp}"}
    return forms


@pytest.mark.parametrize("name", sorted(TOML))
def test_each_constant_is_written_only_in_constants_toml(name):
    """The value of every constant appears as a number literal only in constants.toml."""
    pattern = re.compile("|".join(rf"(?<![\w.]){re.escape(t)}(?![\w.])"
                                  for t in sorted(_literals(TOML[name].value), key=len,
                                                  reverse=True)))
    found = [f"{_where(p)}:{n}"
             for p in _code_files() for n, line in enumerate(p.read_text().splitlines(), 1)
             if pattern.search(line)]
    assert [f for f in found if not f.startswith("fmu_src/common/constants.toml")] == [], \
        found
    assert any(f.startswith("fmu_src/common/constants.toml") for f in found)


def test_python_modules_export_the_constants_of_the_toml():
    """two_bar, spinning, formation and spintether_fmu.constants export the values of
    constants.toml under the names other code imports."""
    for module, names in ((two_bar, ["MU_EARTH", "DIPOLE_MOMENT_EARTH"]),
                          (spinning, ["MU_EARTH", "DIPOLE_MOMENT_EARTH", "EARTH_ROTATION_RATE",
                                      "EARTH_RADIUS"]),
                          (formation, ["MU_EARTH"]), (constants, sorted(TOML))):
        for name in names:
            assert name in module.__all__
            assert getattr(module, name) == TOML[name].value, (module.__name__, name)
    with open(SRC / "common" / "constants.toml", "rb") as f:
        assert tomllib.load(f)["MU_EARTH"]["value"] == 3.986004418e14


@pytest.mark.parametrize("case", ["SpinningTether", "TetheredFormation"])
def test_constants_h_in_the_fmu_has_the_toml_values(case):
    """The generated sources/constants.h defines every constant with its exact value."""
    with zipfile.ZipFile(fmu_file(case)) as zf:
        header = zf.read("sources/constants.h").decode()
    defined = {m.group(1): float(m.group(2))
               for m in re.finditer(r"#define (\w+) (\S+)   /\*", header)}
    assert defined == {name: c.value for name, c in TOML.items()}


def test_declarations_refer_to_constants_by_name():
    """A start value naming a constant takes its value; ${NAME} in a description is
    replaced by the value."""
    decl = spintether_fmu.describe("SpinningTether")
    assert decl.variable("dipole_moment").start == TOML["DIPOLE_MOMENT_EARTH"].value
    assert decl.variable("earth_rotation_rate").start == TOML["EARTH_ROTATION_RATE"].value
    assert "mu = 3.986004418e+14 m3/s2" in decl.variable("mean_motion").description
    assert "${" not in " ".join(v.description for m in spintether_fmu.models()
                                for v in spintether_fmu.describe(m).variables)


def _model_entries():
    for path in sorted(SRC.glob("*/variables.toml")):
        data = tomllib.loads(path.read_text())
        for kind, entries in data.items():
            if kind != "model":
                for entry in entries:
                    yield path.parent.name, kind, entry


#: Identical entries left in two models on purpose: the one-bar model is the two-bar
#: model's rigid limit, and these three sit between entries that differ (B_x, the other
#: current parameters): a fragment would split the tip coordinates and the current
#: parameters in the value-reference order for three lines of TOML.
KNOWN_COPIES = {("one_bar", "two_bar", "current_modulation_peak"),
                ("one_bar", "two_bar", "B_y"), ("one_bar", "two_bar", "B_z")}


def test_no_variable_entry_is_copied_between_models():
    """No two models' variables.toml hold an identical entry (shared ones live in a
    fragment of fmu_src/shared/), except the three listed in KNOWN_COPIES."""
    seen: dict[str, str] = {}
    copies = set()
    for folder, kind, entry in _model_entries():
        key = kind + repr(sorted(entry.items()))
        if key in seen and seen[key] != folder:
            copies.add((seen[key], folder, entry["name"]))
        seen.setdefault(key, folder)
    assert copies == KNOWN_COPIES


def test_spinning_models_share_the_fragment_in_the_documented_order():
    """The three spinning models take the 19 variables of shared/spinning/variables.toml,
    with identical attributes, first in each table (the documented value-reference order);
    the two that resolve the spin also take shared/spin_resolved/, the two on a prescribed
    orbit shared/kepler_orbit/ (3 variables), next."""
    fragment = tomllib.loads((SRC / "shared" / "spinning" / "variables.toml").read_text())
    shared = {kind: [e["name"] for e in entries] for kind, entries in fragment.items()}
    assert sum(len(n) for n in shared.values()) == 19
    includes = {"SpinningTether": ["spinning", "spin_resolved", "kepler_orbit"],
                "SpinPlaneAveraged": ["spinning", "kepler_orbit"],
                "SpinningTetherOrbit": ["spinning", "spin_resolved"]}
    decls = [spintether_fmu.describe(m) for m in includes]
    for decl in decls:
        assert [p.name for p in decl.shared] == includes[decl.name]
        for kind, names in shared.items():
            of_kind = [v.name for v in decl.by_kind(kind)]
            assert of_kind[:len(names)] == names, (decl.name, kind)
    for name in (n for names in shared.values() for n in names):
        first, *others = (d.variable(name) for d in decls)
        for b in others:
            assert (first.kind, first.description, first.start, first.min, first.max,
                    first.unit, first.causality) == \
                (b.kind, b.description, b.start, b.min, b.max, b.unit, b.causality), name


def test_no_model_folder_reaches_into_another():
    """No links in fmu_src/; a model's C includes only its own files, the common layer's,
    those of the shared modules it includes, and the generated headers."""
    assert [p for p in SRC.rglob("*") if p.is_symlink()] == []
    generated = {"config.h", "constants.h", "fmi2Functions.h"}
    common = {p.name for p in (SRC / "common").iterdir()} | generated | {"model.c"}
    for model in spintether_fmu.models():
        decl = spintether_fmu.describe(model)
        visible = common | {p.name for f in (decl.folder, *decl.shared) for p in f.iterdir()}
        for folder in (decl.folder, *decl.shared):
            for path in folder.iterdir():
                if path.suffix in (".c", ".h"):
                    included = set(re.findall(r'#include "([^"]+)"', path.read_text()))
                    assert included <= visible, (path, included - visible)


@pytest.fixture()
def src_with_module(tmp_path):
    """A private fmu_src: the common layer, a shared module and the harmonic test model
    including it."""
    root = tmp_path / "fmu_src"
    shutil.copytree(SRC / "common", root / "common")
    shutil.copytree(TEST_MODELS / "harmonic", root / "harmonic")
    module = root / "shared" / "extra"
    module.mkdir(parents=True)
    (module / "variables.toml").write_text(
        '[[parameter]]\nname = "g_earth"\nstart = "MU_EARTH"\nunit = "m3/s2"\n'
        'description = "mu = ${MU_EARTH}"\n\n[[output]]\nname = "twice_x"\nunit = "m"\n'
        'description = "2 x (declared in the fragment)"\n')
    (module / "extra.h").write_text("static inline double twice(double x) { return 2 * x; }\n")
    toml = root / "harmonic" / "variables.toml"
    toml.write_text(toml.read_text().replace('event_indicators = 1\n',
                                             'event_indicators = 1\ninclude = ["extra"]\n'))
    model = root / "harmonic" / "model.c"
    model.write_text(model.read_text().replace(
        '#include "model_api.h"\n', '#include "model_api.h"\n#include "extra.h"\n').replace(
        "    v[VR_x_out] = v[VR_x];\n", "    v[VR_x_out] = v[VR_x];\n"
        "    v[VR_twice_x] = 2.0 * v[VR_x];\n    (void)twice;\n"))
    return root


def test_included_fragment_and_shared_header_are_built_and_hashed(src_with_module, tmp_path):
    """The fragment's variables are in the FMU (parameters first, outputs first); its
    header is in sources/; editing the fragment, the shared header or constants.toml makes
    the FMU stale."""
    folder = src_with_module / "harmonic"
    out = tmp_path / "out"
    fmu = build_fmu(folder, out, src_with_module)
    decl = read_declaration(folder, src_with_module)
    assert decl.by_kind("parameter")[0].name == "g_earth"
    assert decl.by_kind("output")[0].name == "twice_x"
    with zipfile.ZipFile(fmu) as zf:
        assert "sources/extra.h" in zf.namelist()
    assert not is_stale(fmu, decl, src_with_module)
    for path in (src_with_module / "shared" / "extra" / "variables.toml",
                 src_with_module / "shared" / "extra" / "extra.h",
                 src_with_module / "common" / "constants.toml"):
        original = path.read_text()
        path.write_text(original + "\n# edit\n" if path.suffix == ".toml"
                        else original + "\n/* edit */\n")
        assert is_stale(fmu, read_declaration(folder, src_with_module), src_with_module), path
        path.write_text(original)
        assert not is_stale(fmu, read_declaration(folder, src_with_module), src_with_module)


def test_declaration_errors_name_the_module_or_constant(src_with_module):
    toml = src_with_module / "harmonic" / "variables.toml"
    text = toml.read_text()
    toml.write_text(text.replace('include = ["extra"]', 'include = ["nowhere"]'))
    with pytest.raises(DeclarationError, match="there is no shared/nowhere/"):
        read_declaration(toml.parent, src_with_module)
    toml.write_text(text)
    fragment = src_with_module / "shared" / "extra" / "variables.toml"
    fragment.write_text(fragment.read_text().replace('"MU_EARTH"', '"MU_MARS"'))
    with pytest.raises(DeclarationError, match="MU_MARS.*neither a number nor a constant"):
        read_declaration(toml.parent, src_with_module)


def test_a_linked_c_file_is_refused(src_with_module, tmp_path):
    """Sharing by a symbolic link is refused with a pointer to shared modules."""
    link = src_with_module / "harmonic" / "linked.h"
    link.symlink_to(src_with_module / "shared" / "extra" / "extra.h")
    from spintether_fmu.build import BuildError

    with pytest.raises(BuildError, match="is a link: share C files through a module"):
        build_fmu(src_with_module / "harmonic", tmp_path / "out", src_with_module)


def test_wheel_packages_every_source_file(tmp_path):
    """The wheel's spintether_fmu/_fmu_src holds every file of fmu_src/ that git tracks
    (shared modules, constants.toml, the dependency tracer)."""
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w",
                    str(tmp_path), str(ROOT)], check=True)
    wheel = next(tmp_path.glob("spintether_fmu-*.whl"))
    with zipfile.ZipFile(wheel) as zf:
        packaged = {n[len("spintether_fmu/_fmu_src/"):] for n in zf.namelist()
                    if n.startswith("spintether_fmu/_fmu_src/")}
    git = subprocess.run(["git", "ls-files", "fmu_src"], cwd=ROOT, capture_output=True,
                         text=True)
    if git.returncode == 0 and git.stdout:
        tracked = git.stdout.split()
    else:        # an unpacked sdist: its fmu_src/ is what the project ships
        tracked = [p.relative_to(ROOT).as_posix() for p in (ROOT / "fmu_src").rglob("*")
                   if p.is_file() and "__pycache__" not in p.parts]
    wanted = {t[len("fmu_src/"):] for t in tracked if not t.endswith(".py")}
    assert wanted - packaged == set()
