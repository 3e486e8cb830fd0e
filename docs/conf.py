"""Sphinx configuration of the spintether-fmu documentation (``spintether docs`` builds it).

Why this stack: Sphinx with autodoc/autosummary and numpydoc is what the projects our users
already read are documented with (NumPy, SciPy, python-control, FMPy's API docs), and
numpydoc is the reference parser of the docstring format the code uses; sphinx-gallery runs
the tutorials at build time so their figures come from the run; MyST reads the models'
Markdown READMEs; pydata-sphinx-theme is the theme of that ecosystem.

No intersphinx: it would download the other projects' inventories at build time. External
names in signatures (numpy, fmpy, ...) are therefore not linked, and are not reported as
broken references; every reference to our own API must resolve (``sphinx-build -n -W``).
"""

from __future__ import annotations

import os
import sys
import warnings
from pathlib import Path

import spintether_fmu

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

project = "spintether-fmu"
author = "the spintether-fmu authors"
copyright = "the spintether-fmu authors, BSD-3-Clause"
release = version = spintether_fmu.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "spintether_pages",          # docs/_ext: model and API pages generated from the code
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README.md", "tutorials/GALLERY_HEADER.rst",
                    "auto_tutorials/*.ipynb", "auto_tutorials/*.py", "**/*.inc"]
templates_path = []
nitpicky = True
default_role = "literal"         # `x` in the READMEs' and docstrings' prose is code

# ---- our own API: every reference must resolve; other projects' names are plain text --
_EXTERNAL = ("numpy", "np", "scipy", "fmpy", "matplotlib", "control", "osqp", "daqp", "dask",
             "distributed", "pathlib", "collections", "typing", "concurrent", "argparse",
             "ctypes", "dataclasses", "multiprocessing", "os", "io", "types", "enum",
             "contextlib", "threading", "tomllib", "xml", "datetime", "tqdm", "markdown",
             "functools", "numbers", "sphinx", "docutils", "abc", "re", "inspect")
nitpick_ignore_regex = [(r"py:.*", rf"({'|'.join(_EXTERNAL)})(\..*)?")]

autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
autosummary_generate = False     # the API pages are written by spintether_pages
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

myst_heading_anchors = 3
suppress_warnings = ["myst.header"]   # READMEs may skip a heading level

# ---- tutorials: executed at build time ------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": "tutorials",
    "gallery_dirs": "auto_tutorials",
    "filename_pattern": r"/tutorial_",
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "remove_config_comments": True,
    "download_all_examples": False,
    "reset_modules": ("matplotlib",),
    "doc_module": ("spintether_fmu",),
    "reference_url": {"spintether_fmu": None},
    "show_memory": False,
    "min_reported_time": 1,
    "capture_repr": ("_repr_html_", "__repr__"),
}
os.environ.setdefault("MPLBACKEND", "Agg")
warnings.filterwarnings("ignore", message="Matplotlib is currently using agg")

# ---- HTML -----------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"spintether-fmu {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {"index": [], "getting_started": []}     # pages without subpages
html_static_path = ["_static"]
html_css_files = ["spintether.css"]
html_show_sourcelink = False
html_copy_source = False
html_last_updated_fmt = None
