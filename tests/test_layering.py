"""One-way layering of the Python packages (architecture: spintether_fmu ← cosim ←
controllers ← application layer, an arrow pointing at what is imported).

The layers, lowest first: the FMU layer ``spintether_fmu`` (build, registry, FMI handle,
physical-parameter constructors), the master and analyses ``spintether_fmu.cosim``, the
controllers ``spintether_fmu.controllers``, and the application layer
``spintether_fmu.app`` (CLI, demo, report; also ``python -m spintether_fmu``). A module may
import its own layer and the layers below, never one above: every import statement of
every module is checked, also those inside functions."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: repository folder -> installed package
FOLDERS = {"spintether_fmu": "spintether_fmu", "cosim": "spintether_fmu.cosim",
           "controllers": "spintether_fmu.controllers"}
LAYERS = ["spintether_fmu", "spintether_fmu.cosim", "spintether_fmu.controllers",
          "spintether_fmu.app"]


def layer_of(module: str) -> int | None:
    """Index in LAYERS of an installed module name (None: not ours)."""
    if module == "spintether_fmu.__main__":
        return LAYERS.index("spintether_fmu.app")
    best = None
    for k, name in enumerate(LAYERS):
        if module == name or module.startswith(name + "."):
            best = k
    return best


def modules() -> list[tuple[str, Path, bool]]:
    """(installed module name, file, is a package __init__) of every module."""
    out = []
    for folder, package in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("").parts
            is_init = rel[-1] == "__init__"
            parts = rel[:-1] if is_init else rel
            out.append((".".join((package,) + parts), path, is_init))
    return out


def imports(module: str, path: Path, is_init: bool) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in the file, relative ones resolved."""
    package = module if is_init else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            # "from pkg import sub" may import a submodule: check both readings
            found.append((node.lineno, target))
            found += [(node.lineno, f"{target}.{a.name}") for a in node.names
                      if layer_of(f"{target}.{a.name}") is not None]
    return found


@pytest.mark.parametrize("module,path,is_init", modules(), ids=[m for m, _, _ in modules()])
def test_no_import_against_the_layering(module, path, is_init):
    """Every import of a module points at its own layer or one below it; the repository
    folders' old top-level names (``cosim``, ``controllers``) are never imported."""
    own = layer_of(module)
    bad = []
    for line, target in imports(module, path, is_init):
        top = target.split(".")[0]
        if top in ("cosim", "controllers"):
            bad.append(f"line {line}: {target} (install name: spintether_fmu.{target})")
            continue
        other = layer_of(target)
        if other is not None and other > own:
            bad.append(f"line {line}: {target} ({LAYERS[other]} is above {LAYERS[own]})")
    assert not bad, f"{path.relative_to(ROOT)} imports against the layering: {bad}"


def test_the_checker_sees_a_violation(tmp_path):
    """The checker itself: an upward import inside a function, written relatively, is
    found (a test that could not fail would prove nothing)."""
    f = tmp_path / "master.py"
    f.write_text("def f():\n    from ..controllers.lqr import SpinAxisLQR\n")
    found = imports("spintether_fmu.cosim.master", f, False)
    assert (2, "spintether_fmu.controllers.lqr") in found
    assert layer_of("spintether_fmu.controllers.lqr") > layer_of("spintether_fmu.cosim.master")


def test_every_module_is_in_a_layer():
    assert all(layer_of(m) is not None for m, _, _ in modules())
