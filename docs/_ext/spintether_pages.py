"""Sphinx extension: the pages written from the code when the build starts.

* ``models/generated/<Model>.md``: one reference page per model of
  :func:`spintether_fmu.models` (:func:`spintether_fmu.app.model_reference.model_reference`:
  the declaration, the README, the built FMU), and ``how_models_are_declared.md`` from
  ``fmu_src/README.md``;
* ``api/generated/<module>.rst``: one page per public module of
  :func:`spintether_fmu.app.api_inventory.public_modules`, every public name on it by
  autodoc, re-exports linked to where they are defined.

Both folders, and the ``contents.rst.inc`` toctrees that list their pages, are build
products (not committed): a new model or module appears without editing the docs.

References to our own names resolve as Python resolves the names: a re-export
(``spintether_fmu.fmu_path``) links to where it is defined, and a short name that no module
or class around it defines links to the one public object of that name. A reference that
still resolves to nothing stays a broken reference (``-n -W`` fails the build), except one
to a real but non-public name of ours, which is shown as code without a link.
"""

from __future__ import annotations

import importlib
import inspect
import re
from functools import cache
from pathlib import Path

from docutils import nodes
from sphinx.util import logging

_LOG = logging.getLogger(__name__)

from spintether_fmu import models, source_root
from spintether_fmu.app.api_inventory import (API_PACKAGES, class_members, module_names,
                                              public_modules)
from spintether_fmu.app.model_reference import model_reference
from spintether_fmu.constants import read_constants, substitute

#: a data value whose repr is longer than this is shown without it
_LONGEST_VALUE = 70
_DIRECTIVE = {"class": "autoclass", "exception": "autoexception", "function": "autofunction",
              "data": "autodata", "module": "automodule"}
_ROLE = {"class": "class", "exception": "exc", "function": "func", "data": "data",
         "module": "mod"}


def _write(folder: Path, files: dict[str, str]) -> None:
    """Write ``files`` into ``folder`` (unchanged files untouched, so that an incremental
    build rereads only what changed) and remove the files of an earlier build."""
    folder.mkdir(parents=True, exist_ok=True)
    for stale in set(p.name for p in folder.iterdir()) - set(files):
        (folder / stale).unlink()
    for name, text in files.items():
        path = folder / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")


def _toctree(entries: list[str | tuple[str, str]], caption: str | None = None,
             depth: int = 1) -> list[str]:
    """A toctree of generated pages; an entry is a page name or (title, page name)."""
    lines = [".. toctree::", f"   :maxdepth: {depth}"]
    if caption:
        lines.append(f"   :caption: {caption}")
    lines.append("")
    for e in entries:
        lines.append(f"   {e[0]} <generated/{e[1]}>" if isinstance(e, tuple)
                     else f"   generated/{e}")
    return lines + [""]


def model_pages() -> dict[str, str]:
    """The model reference pages and their toctree, by file name."""
    src = source_root()
    readme = (src / "README.md").read_text(encoding="utf-8")
    pages = {"how_models_are_declared.md": substitute(readme, read_constants(src),
                                                      str(src / "README.md"))}
    for name in models():
        pages[f"{name}.md"] = model_reference(name)
    pages["contents.rst.inc"] = "\n".join(
        _toctree(models(), "Models")
        + _toctree(["how_models_are_declared"], "Writing a model"))
    pages["summary.rst.inc"] = model_summary()
    return pages


def _rst_text(text: str) -> str:
    """Plain text in reST: the inline markup characters escaped."""
    return re.sub(r"([\\`*_|])", r"\\\1", " ".join(text.split()))


def model_summary() -> str:
    """A table of the models (for the front page): name, description, FMU time."""
    from spintether_fmu import describe

    lines = [".. list-table::", "   :header-rows: 1", "   :widths: 20 62 18", "",
             "   * - model", "     - what it is", "     - FMU time, states"]
    for name in models():
        decl = describe(name)
        lines += [f"   * - :ref:`{name} <{name}-reference>`",
                  f"     - {_rst_text(decl.description)}",
                  f"     - {_rst_text(re.split(r'[,(;]', decl.time_description)[0])} "
                  f"[``{decl.time_unit}``]; {len(decl.states)} states"]
    return "\n".join(lines) + "\n"


def _title(text: str, char: str = "=") -> list[str]:
    return [text, char * len(text), ""]


def api_page(modname: str) -> str:
    """The reST page of one public module."""
    entries = module_names(modname)
    own = [e for e in entries if not e.is_reexport]
    lines = _title(modname) + [f".. automodule:: {modname}", "   :no-members:", ""]
    subpackage = [m for m in public_modules() if m.rpartition(".")[0] == modname]
    if subpackage:
        lines += [".. rubric:: Modules", "", ".. autosummary::", ""]
        lines += [f"   {m.rpartition('.')[2]}" for m in subpackage] + [""]
    if own:
        lines += [".. rubric:: Contents", "", ".. autosummary::", "   :nosignatures:", ""]
        lines += [f"   {e.name.rpartition('.')[2]}" for e in own] + [""]
    again = [e for e in entries if e.is_reexport]
    if again:
        lines += [".. rubric:: Also importable from here", ""]
        lines += [f"* :py:{_ROLE[e.kind]}:`{e.name.rpartition('.')[2]} <{e.canonical}>` "
                  f"(defined in :py:mod:`{e.canonical.rpartition('.')[0]}`)"
                  if e.kind != "module" else f"* :py:mod:`{e.canonical}`" for e in again]
        lines.append("")
    for e in own:
        short = e.name.rpartition(".")[2]
        lines.append(f".. {_DIRECTIVE[e.kind]}:: {short}")
        if e.kind in ("class", "exception"):
            lines += ["   :members:", "   :undoc-members:"]
            if e.obj.__bases__ != (object,):
                lines.append("   :show-inheritance:")
            if any(m.name.endswith(".__call__") for m in class_members(e)):
                lines.append("   :special-members: __call__")
        elif e.kind == "data" and len(repr(e.obj)) > _LONGEST_VALUE:
            lines.append("   :no-value:")
        lines.append("")
    return "\n".join(lines)


def api_pages() -> dict[str, str]:
    """The API pages and their toctree, by file name."""
    modules = public_modules()
    pages = {f"{m}.rst": api_page(m) for m in modules}
    toc = []
    for package in API_PACKAGES:
        inside = [m for m in modules if m.rpartition(".")[0] == package
                  and m not in API_PACKAGES]
        toc += _toctree([(f"{package} (package)", package)]
                        + [(m.rpartition(".")[2], m) for m in inside], package)
    pages["contents.rst.inc"] = "\n".join(toc)
    return pages


@cache
def _aliases() -> dict[str, str]:
    """Every re-exported name -> where it is defined."""
    return {e.name: e.canonical for m in public_modules() for e in module_names(m)
            if e.is_reexport}


@cache
def _modules() -> frozenset[str]:
    return frozenset(public_modules())


def _ours(target: str) -> bool:
    return any(target == p or target.startswith(p + ".") for p in API_PACKAGES)


def _exists(target: str) -> bool:
    """Whether ``target`` is a real name defined in our packages (public or not; not a
    module of another project that one of ours imports)."""
    parts = target.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        home = obj.__name__
        try:
            for name in parts[k:]:
                obj = getattr(obj, name)
                home = getattr(obj, "__module__", None) or home
                if inspect.ismodule(obj):
                    home = obj.__name__
        except AttributeError:
            return False
        return _ours(home)
    return False


def _resolve(app, env, node, contnode):
    """``missing-reference``: the re-export, the unique short name, or code for a real
    non-public name (see the module docstring)."""
    if node.get("refdomain") != "py":
        return None
    domain = env.get_domain("py")
    target = re.sub(r"\s+", "", node["reftarget"])   # a role wrapped over two lines
    module, cls = node.get("py:module") or "", node.get("py:class") or ""
    candidates = [target] + [f"{scope}.{target}" for scope in
                             (f"{module}.{cls}" if cls else "", module) if scope]
    for name in list(candidates):
        head, _, tail = name.rpartition(".")
        for alias, canonical in _aliases().items():
            if name == alias or name.startswith(alias + "."):
                candidates.append(canonical + name[len(alias):])
        if head in _aliases():
            candidates.append(f"{_aliases()[head]}.{tail}")
    for name in candidates:
        if name in domain.objects:
            return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                       name, node, contnode)
    # a short name: the one module-level object of ours with that name (an attribute of
    # some class is too loose a match)
    short = target.rpartition(".")[2]
    found = [n for n in domain.objects if n.endswith("." + short) and _ours(n)
             and (n.endswith("." + target) or "." not in target)
             and n.rpartition(".")[0] in _modules()]
    if len(found) == 1:
        _LOG.verbose("%s: %r resolved to %s (unique short name)", node["refdoc"], target,
                     found[0])
        return domain.resolve_xref(env, node["refdoc"], app.builder, node["reftype"],
                                   found[0], node, contnode)
    if any(_exists(name) for name in candidates if _ours(name)):
        _LOG.verbose("%s: %r is not public: shown without a link", node["refdoc"], target)
        return nodes.literal(target, contnode.astext())
    return None


_LITERAL = re.compile(r"(``.*?``)")


def _escape_bars(app, what, name, obj, options, lines) -> None:
    """``autodoc-process-docstring``: in our docstrings ``|x|`` is an absolute value or a
    norm, never a reST substitution (none is defined), so bars outside inline literals are
    escaped; a line block (a line starting with ``| ``) is left alone."""
    for k, line in enumerate(lines):
        if "|" not in line or line.lstrip().startswith("| "):
            continue
        parts = _LITERAL.split(line)
        lines[k] = "".join(p if p.startswith("``") else p.replace("|", "\\|")
                           for p in parts)


def _signature(app, what, name, obj, options, signature, annotation):
    """``autodoc-process-signature``: a dataclass field's ``default_factory`` shows as
    ``<factory>``, which is no Python expression and breaks Sphinx's signature parser."""
    if signature and "<factory>" in signature:
        return signature.replace("<factory>", "..."), annotation
    return None


def _generate(app) -> None:
    src = Path(app.srcdir)
    _write(src / "models" / "generated", model_pages())
    _write(src / "api" / "generated", api_pages())


def setup(app):
    app.connect("builder-inited", _generate)
    app.connect("missing-reference", _resolve)
    app.connect("autodoc-process-docstring", _escape_bars)
    app.connect("autodoc-process-signature", _signature)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
