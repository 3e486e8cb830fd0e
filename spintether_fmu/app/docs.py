"""``spintether docs``: build the documentation site into a folder a browser opens.

The site's sources are ``docs/`` of a source checkout (Sphinx; the tutorials run while it
builds). They are copied into ``<out>/source`` first, so that the pages generated at build
time (model reference, API pages, executed tutorials) go there and not into the checkout;
the HTML goes to ``<out>/html``. A wheel carries no ``docs/``: the command then says that
it needs a checkout.
"""

from __future__ import annotations

import argparse
import filecmp
import shutil
import subprocess
import sys
from pathlib import Path

__all__ = ["DocsError", "docs_source", "build_docs", "add_docs_command", "GENERATED"]

#: what a build writes into its source folder (paths relative to it): never copied from
#: the checkout, never removed as stale
GENERATED = ("auto_tutorials", "models/generated", "api/generated", "sg_execution_times.rst",
             "_build")


class DocsError(RuntimeError):
    """The documentation cannot be built: no sources, no Sphinx, or the build failed."""


def docs_source() -> Path:
    """The ``docs/`` folder of the source checkout this package runs from.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    DocsError
        When the package is installed from a wheel (no ``docs/`` beside it).
    """
    docs = Path(__file__).resolve().parents[2] / "docs"
    if not (docs / "conf.py").is_file():
        raise DocsError("the documentation sources (docs/) are part of a source checkout, "
                        "not of the installed package: clone the repository, "
                        "pip install -e '.[docs]' there and run `spintether docs` in it")
    return docs


def _generated(relative: Path) -> bool:
    text = relative.as_posix()
    return any(text == g or text.startswith(g + "/") for g in GENERATED)


def _sync(src: Path, dst: Path) -> None:
    """Make ``dst`` a copy of ``src`` outside the generated paths; files that did not change
    keep their modification time, so Sphinx and sphinx-gallery rebuild only what changed."""
    wanted = set()
    for path in src.rglob("*"):
        relative = path.relative_to(src)
        if _generated(relative) or "__pycache__" in relative.parts or path.is_dir():
            continue
        wanted.add(relative)
        target = dst / relative
        if not target.is_file() or not filecmp.cmp(path, target, shallow=False):
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, target)
    for path in sorted(dst.rglob("*"), reverse=True):
        relative = path.relative_to(dst)
        if path.is_file() and not _generated(relative) and relative not in wanted \
                and "__pycache__" not in relative.parts:
            path.unlink()


def build_docs(out: str | Path, *, strict: bool = True, quiet: bool = False) -> Path:
    """Build the HTML site into ``out/html``.

    Parameters
    ----------
    out : path
        Build folder: ``source/`` (the copied and generated sources), ``html/``, and
        Sphinx's cache ``.doctrees/`` (a second build rereads only what changed).
    strict : bool
        Warnings are errors and every cross-reference must resolve (``-W -n``), as in the
        test suite.
    quiet : bool
        Print only warnings and errors.

    Returns
    -------
    pathlib.Path
        ``out/html/index.html``.

    Raises
    ------
    DocsError
        No ``docs/`` (not a checkout), Sphinx not installed, or the build failed (its
        output went to standard error).
    """
    source = docs_source()
    try:
        import sphinx  # noqa: F401  (only to give a clear message)
    except ImportError as exc:
        raise DocsError("Sphinx is not installed: pip install -e '.[docs]'") from exc
    out = Path(out).resolve()
    copy = out / "source"
    _sync(source, copy)
    command = [sys.executable, "-m", "sphinx", "-b", "html", "-d", str(out / ".doctrees"),
               "--keep-going", *(["-W", "-n"] if strict else []), *(["-q"] if quiet else []),
               str(copy), str(out / "html")]
    status = subprocess.run(command, check=False).returncode
    if status != 0:
        raise DocsError(f"sphinx-build exited with status {status} (its messages are above)")
    return out / "html" / "index.html"


def _cmd_docs(args: argparse.Namespace) -> int:
    try:
        index = build_docs(args.out, strict=not args.lenient)
    except DocsError as exc:
        print(f"spintether docs: {exc}", file=sys.stderr)
        return 2
    print(f"open {index.as_uri()}")
    return 0


def add_docs_command(sub, formatter=argparse.ArgumentDefaultsHelpFormatter) -> None:
    """Register ``spintether docs`` on the command line's subparsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        What ``ArgumentParser.add_subparsers`` returned.
    formatter : type
        The help formatter of the subcommand.
    """
    p = sub.add_parser("docs", help="build the documentation site (from a checkout)",
                       formatter_class=formatter,
                       epilog="example:\n  spintether docs --out out/docs   # then open "
                              "out/docs/html/index.html")
    p.add_argument("--out", default="out/docs",
                   help="build folder; the site is <out>/html/index.html")
    p.add_argument("--lenient", action="store_true",
                   help="do not treat warnings and broken references as errors")
    p.set_defaults(func=_cmd_docs)
