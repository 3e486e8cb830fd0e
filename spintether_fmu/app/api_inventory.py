"""The public API of the packages, name by name, and what each name's docstring lacks.

The documentation's API reference (``docs/``) and the docstring test
(``tests/test_docstrings.py``) both walk the public names from here, so what is documented
and what is checked are the same set:

* the public modules of :data:`API_PACKAGES` (no part of the dotted name starts with ``_``;
  ``__main__`` is left out: importing it runs the command line);
* per module, the names of its ``__all__`` (else the functions and classes it defines);
  a name another module defines is a *re-export*, documented and checked where it is
  defined;
* per public class, the methods and properties it defines (not inherited ones), and
  ``__call__``.

A docstring is deficient (:func:`docstring_problems`) when it is missing, when the numpy
sections its signature calls for are missing (``Parameters`` naming every parameter when
there are parameters, ``Returns`` or ``Yields`` when the code returns a value), or when an
example is skipped (``+SKIP``) without a reason (a comment before the directive:
``>>> run_all()   # takes minutes  # doctest: +SKIP``). The docstrings are parsed by
numpydoc, the reference parser of the numpy docstring format.
"""

from __future__ import annotations

import ast
import functools
import importlib
import inspect
import pkgutil
import re
import warnings
from dataclasses import dataclass
from functools import cached_property

__all__ = ["API_PACKAGES", "PublicName", "public_modules", "module_names", "class_members",
           "public_api", "docstring_problems"]

#: the packages whose public names the API reference documents, in reading order
API_PACKAGES = ("spintether_fmu", "spintether_fmu.cosim", "spintether_fmu.controllers",
                "spintether_fmu.app")

#: a doctest directive line that skips, and one that says why first: doctest takes only
#: options after ``# doctest:``, so the reason is a comment before the directive
#: (``>>> run_all()   # takes minutes  # doctest: +SKIP``)
_SKIP = re.compile(r"#\s*doctest:[^\n]*\+SKIP")
_EXPLAINED_SKIP = re.compile(r"#\s*(?!doctest:)\S[^\n]*#\s*doctest:[^\n]*\+SKIP")
_GENERATED_DOC = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\(.*\)", re.DOTALL)


@dataclass(frozen=True)
class PublicName:
    """One public name of the API.

    Parameters
    ----------
    name : str
        The full dotted name where it is listed, e.g. ``spintether_fmu.cosim.master.Master``
        or ``spintether_fmu.cosim.master.Master.run``.
    obj : object
        What the name refers to.
    kind : str
        ``module``, ``class``, ``exception``, ``function``, ``method``, ``property`` or
        ``data``.
    canonical : str
        The full dotted name where it is defined (equal to ``name`` unless re-exported).
    """

    name: str
    obj: object
    kind: str
    canonical: str

    @property
    def is_reexport(self) -> bool:
        """Whether the name is defined in another module than the one listing it."""
        return self.canonical != self.name

    @property
    def module(self) -> str:
        """The module listing the name (the name itself for a module)."""
        if self.kind == "module":
            return self.name
        if self.kind in ("method", "property"):
            return self.name.rsplit(".", 2)[0]
        return self.name.rpartition(".")[0]


def public_modules() -> list[str]:
    """The public modules of :data:`API_PACKAGES`, each package before its modules.

    Returns
    -------
    list of str
        Installed dotted module names.
    """
    found = []
    for package in API_PACKAGES:
        found.append(package)
        pkg = importlib.import_module(package)
        for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name):
            # subpackages are listed in API_PACKAGES; private and __main__ modules are not API
            if not info.ispkg and not info.name.startswith("_"):
                found.append(f"{package}.{info.name}")
    return found


def _kind(obj: object) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if inspect.isroutine(obj):
        return "function"
    if inspect.ismodule(obj):
        return "module"
    return "data"


def _imported_names(module) -> set[str]:
    """Names a module binds by an import statement at its top level."""
    try:
        tree = ast.parse(inspect.getsource(module))
    except (OSError, TypeError):
        return set()
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
    return names


@functools.cache
def _data_homes() -> dict[str, list[tuple[str, object]]]:
    """Public data names -> the modules that assign (not import) them, with the values."""
    out: dict[str, list[tuple[str, object]]] = {}
    for modname in public_modules():
        module = importlib.import_module(modname)
        imported = _imported_names(module)
        for name, value in vars(module).items():
            if not name.startswith("_") and name not in imported and _kind(value) == "data":
                out.setdefault(name, []).append((modname, value))
    return out


def _data_home(name: str, value: object, listing: str) -> str:
    for modname, defined in _data_homes().get(name, []):
        if defined is value:
            return modname
    return listing


def _listed(module) -> list[str]:
    names = getattr(module, "__all__", None)
    if names is not None:
        return list(names)
    return [n for n, o in vars(module).items() if not n.startswith("_")
            and (inspect.isclass(o) or inspect.isfunction(o))
            and o.__module__ == module.__name__]


def module_names(modname: str) -> list[PublicName]:
    """The public names a module lists (``__all__``, else what it defines).

    Parameters
    ----------
    modname : str
        A module of :func:`public_modules`.

    Returns
    -------
    list of PublicName
        In the order of ``__all__`` (else of definition).
    """
    module = importlib.import_module(modname)
    own = vars(module)
    imported = _imported_names(module)
    out = []
    for name in _listed(module):
        obj = getattr(module, name)
        kind = _kind(obj)
        full = f"{modname}.{name}"
        if kind in ("class", "exception", "function"):
            canonical = f"{obj.__module__}.{obj.__qualname__}"
        elif kind == "module":
            canonical = obj.__name__
        elif name in own and name not in imported:
            canonical = full
        else:                              # imported, or loaded lazily by __getattr__
            canonical = f"{_data_home(name, obj, modname)}.{name}"
        out.append(PublicName(full, obj, kind, canonical))
    return out


def class_members(entry: PublicName) -> list[PublicName]:
    """The public methods and properties a class defines itself (and ``__call__``).

    Parameters
    ----------
    entry : PublicName
        A class or exception.

    Returns
    -------
    list of PublicName
        In definition order; ``kind`` is ``method`` or ``property``.
    """
    out = []
    for name, value in vars(entry.obj).items():
        if name.startswith("_") and name != "__call__":
            continue
        if isinstance(value, (staticmethod, classmethod)):
            value, kind = value.__func__, "method"
        elif isinstance(value, (property, cached_property)):
            kind = "property"
        elif inspect.isfunction(value):
            kind = "method"
        else:
            continue                       # class attributes: the class docstring's job
        out.append(PublicName(f"{entry.name}.{name}", value, kind,
                              f"{entry.canonical}.{name}"))
    return out


def public_api() -> list[PublicName]:
    """Every public name once, where it is defined: modules, their names, class members.

    Returns
    -------
    list of PublicName
        Re-exports left out (they are documented where they are defined).
    """
    out = []
    for modname in public_modules():
        out.append(PublicName(modname, importlib.import_module(modname), "module", modname))
        for entry in module_names(modname):
            if entry.is_reexport:
                continue
            out.append(entry)
            if entry.kind in ("class", "exception"):
                out += class_members(entry)
    return out


def _attribute_docs(module: str) -> dict[tuple[str, str], list[str]]:
    """The ``#:`` comments (or strings after assignments) of a module, by (class, name):
    what Sphinx shows for data and for class fields."""
    from sphinx.pycode import ModuleAnalyzer   # the docs' own reader of attribute comments

    return ModuleAnalyzer.for_module(module).find_attr_docs()


def _attribute_doc(entry: PublicName) -> str:
    lines = _attribute_docs(entry.module).get(("", entry.name.rpartition(".")[2]), [])
    return "\n".join(lines).strip()


def _split_names(params) -> set[str]:
    # numpydoc allows "x, y : float" for several parameters of one description
    return {n.strip() for p in params for n in p.name.split(",") if n.strip()}


def docstring_problems(entry: PublicName) -> list[str]:
    """What the docstring of a public name lacks (empty: nothing).

    Parameters
    ----------
    entry : PublicName

    Returns
    -------
    list of str
        One sentence per problem: no docstring; parameters missing from ``Parameters``
        (for a class, ``Attributes`` documents its fields too); no ``Returns``
        (``Yields``) section although a value is returned (yielded); an example skipped
        without a reason.
    """
    if entry.kind == "data":
        return [] if _attribute_doc(entry) else ["no docstring (a '#:' comment before it)"]
    raw = inspect.getdoc(entry.obj) if entry.kind != "property" else \
        inspect.getdoc(entry.obj.fget if isinstance(entry.obj, property) else entry.obj.func)
    if entry.kind in ("class", "exception"):
        own = entry.obj.__doc__
        # inherited from a base class, or the signature dataclasses and named tuples write
        if own is None or _GENERATED_DOC.fullmatch(own.strip()) and \
                own.strip().startswith(entry.obj.__name__ + "("):
            raw = None
    if not raw or not raw.strip():
        return ["no docstring"]
    problems = []
    if any(_SKIP.search(line) and not _EXPLAINED_SKIP.search(line)
           for line in raw.splitlines()):
        problems.append("an example is skipped (+SKIP) without a reason (a comment before "
                        "the directive)")
    if entry.kind in ("module", "property"):
        return problems
    from numpydoc.validate import Validator, get_doc_object

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")    # numpydoc warns about unknown sections
        v = Validator(get_doc_object(entry.obj))
        documented = _split_names(v.doc["Parameters"]) | _split_names(v.doc["Other Parameters"])
        if entry.kind in ("class", "exception"):
            qualname = entry.obj.__qualname__
            documented |= _split_names(v.doc["Attributes"]) | {
                attr for (cls, attr), lines in _attribute_docs(entry.obj.__module__).items()
                if cls == qualname and lines}
        # a leading underscore marks a parameter as internal (not part of the API)
        signature = [p for p in v.signature_parameters
                     if p.lstrip("*") not in ("self", "cls") and not p.lstrip("*").startswith("_")]
        missing = [p for p in signature if p not in documented and p.lstrip("*") not in
                   documented]
        if missing:
            problems.append(f"Parameters: {', '.join(missing)} not documented")
        if entry.kind in ("function", "method"):
            if v.is_generator_function and not v.yields:
                problems.append("no Yields section")
            elif not v.is_generator_function and v.method_returns_something and not v.returns:
                problems.append("no Returns section")
    return problems
