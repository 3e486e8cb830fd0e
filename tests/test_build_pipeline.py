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
    with pytest.raises(DeclarationError, match=r"omega.*outside \(0, 1e\+150\]"):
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


def _x_out_dependencies(fmu) -> set[str]:
    import xml.etree.ElementTree as ET

    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    names = {str(k + 1): sv.get("name") for k, sv in enumerate(root.find("ModelVariables"))}
    x_out = next(k for k, n in names.items() if n == "x_out")
    unknown = next(u for u in root.iter("Unknown") if u.get("index") == x_out)
    return {names[i] for i in unknown.get("dependencies").split()}


def test_dependencies_are_traced_and_united_over_the_dependency_points(src_copy, tmp_path):
    """With a branch on a parameter (x_out = v if omega > 2, else x), the traced
    dependencies of x_out are those of the start point's branch ({x}); a
    [[dependency_point]] at omega = 3 adds the other branch's ({x, v}). A point outside
    the declared ranges, or one naming no settable variable, is a declaration error."""
    folder = src_copy / "harmonic"
    model = folder / "model.c"
    text = model.read_text()
    assert "    v[VR_x_out] = v[VR_x];\n" in text
    model.write_text(text.replace("    v[VR_x_out] = v[VR_x];\n",
                                  "    v[VR_x_out] = RE(w) > 2.0 ? v[VR_v] : v[VR_x];\n"))
    assert _x_out_dependencies(build_fmu(folder, tmp_path / "a", src_copy)) == {"x"}
    toml = folder / "variables.toml"
    original = toml.read_text()
    toml.write_text(original + '\n[[dependency_point]]\nwhy = "the fast branch"\n'
                               'parameters = { omega = 3.0 }\n')
    assert _x_out_dependencies(build_fmu(folder, tmp_path / "b", src_copy)) == {"x", "v"}
    for bad, message in (("omega = -3.0", r"omega = -3 outside \(0, 1e\+150\]"),
                         ("energy = 1.0", "'energy' is not a parameter, input or state")):
        toml.write_text(original + f'\n[[dependency_point]]\nwhy = "bad"\nparameters = '
                                   f'{{ {bad} }}\n')
        with pytest.raises(DeclarationError, match=message):
            read_declaration(folder, src_copy)


def test_a_dependency_point_that_fails_is_a_build_error(src_copy, tmp_path):
    """A point where the model cannot be initialized stops the build, naming the point."""
    folder = src_copy / "harmonic"
    model = folder / "model.c"
    model.write_text(model.read_text().replace(
        "    (void)time; (void)v; (void)diag;\n    return MODEL_OK;",
        "    (void)time;\n    if (v[VR_zeta] > 5.0) return model_fail(diag, MODEL_ERROR, "
        "\"zeta too large\");\n    return MODEL_OK;", 1))
    toml = folder / "variables.toml"
    toml.write_text(toml.read_text() + '\n[[dependency_point]]\nwhy = "overdamped"\n'
                                       'parameters = { zeta = 6.0 }\n')
    with pytest.raises(BuildError, match="dependency point 'overdamped'.*zeta too large"):
        build_fmu(folder, tmp_path / "out", src_copy)
