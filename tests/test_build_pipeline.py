"""The declaration -> generated C/XML -> FMU pipeline (issue: foundation, "Build")."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile

import pytest

import spintether_fmu
from spintether_fmu.build import BuildError, build_fmu, is_stale
from spintether_fmu.declaration import DeclarationError, read_declaration

from fmu_cases import TEST_MODELS


@pytest.fixture()
def src_copy(tmp_path):
    """A private fmu_src with the common layer and the harmonic test model."""
    root = tmp_path / "fmu_src"
    shutil.copytree(spintether_fmu.source_root() / "common", root / "common")
    shutil.copytree(TEST_MODELS / "harmonic", root / "harmonic")
    return root


def test_models_lists_every_model_folder():
    """models() names exactly the folders of fmu_src/ that hold a declaration and model.c."""
    root = spintether_fmu.source_root()
    folders = [p for p in root.iterdir() if (p / "variables.toml").is_file()
               and (p / "model.c").is_file()]
    assert sorted(read_declaration(p).name for p in folders) == spintether_fmu.models()


def test_unknown_model_name_is_a_clear_error():
    with pytest.raises(KeyError, match="no model named 'NoSuchTether'"):
        spintether_fmu.fmu_path("NoSuchTether")


@pytest.mark.long
def test_fmu_is_rebuilt_exactly_when_sources_change(src_copy, tmp_path):
    """is_stale is false right after a build and true after any source edit."""
    out = tmp_path / "out"
    folder = src_copy / "harmonic"
    fmu = build_fmu(folder, out, src_copy)
    decl = read_declaration(folder)
    assert not is_stale(fmu, decl, src_copy)
    (folder / "model.c").write_text((folder / "model.c").read_text() + "\n/* edit */\n")
    assert is_stale(fmu, decl, src_copy)
    build_fmu(folder, out, src_copy)
    assert not is_stale(fmu, decl, src_copy)
    (src_copy / "common" / "scalar.h").write_text(
        (src_copy / "common" / "scalar.h").read_text() + "\n")
    assert is_stale(fmu, decl, src_copy)


@pytest.mark.long
def test_compiler_errors_are_reported_with_the_compiler_output(src_copy, tmp_path):
    folder = src_copy / "harmonic"
    (folder / "model.c").write_text((folder / "model.c").read_text()
                                    + "\nint unused_and_wrong(void) { return undefined_name; }\n")
    with pytest.raises(BuildError, match="undefined_name"):
        build_fmu(folder, tmp_path / "out", src_copy)


@pytest.mark.long
def test_warnings_are_errors(src_copy, tmp_path):
    """-Wall -Wextra -Werror: an unused variable fails the build."""
    folder = src_copy / "harmonic"
    original = (folder / "model.c").read_text()
    text = original.replace("    const real_t w = v[VR_omega];\n",
                            "    const real_t w = v[VR_omega];\n    int unused = 0;\n", 1)
    assert text != original
    (folder / "model.c").write_text(text)
    with pytest.raises(BuildError, match="unused"):
        build_fmu(folder, tmp_path / "out", src_copy)


@pytest.mark.parametrize("edit, message", [
    ('unit = "m"\n', "'unit' is required"),
    ('nominal = 1.0\n', "every state needs a nominal"),
    ('start = 1.0\nnominal', "a start value is required"),
])
def test_bad_declarations_name_the_entry(src_copy, edit, message):
    path = src_copy / "harmonic" / "variables.toml"
    text = path.read_text()
    marker = '[[state]]\nname = "x"\nstart = 1.0\nnominal = 1.0\nunit = "m"\n'
    assert marker in text
    broken = marker.replace(edit, "" if edit != 'start = 1.0\nnominal' else "nominal", 1)
    path.write_text(text.replace(marker, broken))
    with pytest.raises(DeclarationError, match=message) as err:
        read_declaration(src_copy / "harmonic")
    assert "[[state]] #1" in str(err.value)


def test_start_value_outside_range_is_a_declaration_error(src_copy):
    path = src_copy / "harmonic" / "variables.toml"
    path.write_text(path.read_text().replace('name = "omega"\nstart = 1.0',
                                             'name = "omega"\nstart = -1.0'))
    with pytest.raises(DeclarationError, match=r"omega.*outside \(0, inf\)"):
        read_declaration(src_copy / "harmonic")


@pytest.mark.long
def test_cli_list_and_build(tmp_path):
    """`spintether list` names every model; `spintether build --out DIR` writes them."""
    listing = subprocess.run([sys.executable, "-m", "spintether_fmu", "list"],
                             capture_output=True, text=True, check=True).stdout
    for name in spintether_fmu.models():
        assert name in listing
    name = spintether_fmu.models()[0]
    built = subprocess.run([sys.executable, "-m", "spintether_fmu", "build", name,
                            "--out", str(tmp_path)], capture_output=True, text=True, check=True)
    assert (tmp_path / f"{name}.fmu").is_file(), built.stdout
    with zipfile.ZipFile(tmp_path / f"{name}.fmu") as zf:
        assert "modelDescription.xml" in zf.namelist()
    bad = subprocess.run([sys.executable, "-m", "spintether_fmu", "build", "Nope"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "unknown model 'Nope'" in bad.stderr
