"""Sphinx configuration of the documentation site (``make docs`` -> build/docs/index.html).

The pages are the Markdown files of docs/ as they are (MyST), the landing page is README.md, the API
reference comes from the numpydoc docstrings (docs/reference/), and the tutorials
(docs/tutorials/*.py, jupytext percent scripts) are executed on every build, so a tutorial that no
longer runs fails the build. ``make docs`` passes ``-W --keep-going``: every warning is an error.
Tool choice: docs/dependencies.md.
"""

from __future__ import annotations

import os

import gearcosim

project = "gearcosim"
author = "the gearcosim authors"
copyright = "the gearcosim authors, MIT licence"
version = release = gearcosim.__version__

extensions = [
    "myst_nb",  # Markdown (myst-parser) and executed notebooks/percent scripts
    "sphinx.ext.autodoc",
    "numpydoc",
    "sphinx.ext.viewcode",
    "sphinx.ext.mathjax",
]

# Which files are pages: the Markdown files and the tutorials, percent scripts read through jupytext as
# notebooks. The tutorials' suffix is jupytext's .pct.py, not .py: with .py every link to a source file
# (../orchestrator/api.py) would be taken for a link to a page and fail; with .pct.py it is what MyST
# makes of a link to any file that is not a page, a download (the file copied into the site), and a
# link to a missing file fails the build.
source_suffix = {".md": "myst-nb", ".pct.py": "myst-nb"}
nb_custom_formats = {".pct.py": ["jupytext.reads", {"fmt": "py:percent"}]}
exclude_patterns = ["_build", "conf.py", "**/.ipynb_checkpoints"]

# --- MyST --------------------------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "colon_fence"]
# Anchors for the headings (#a-section) as GitHub makes them, so in-page and cross-page links such as
# scenarios.md#types work on the site as they do when the Markdown is read on a code host.
myst_heading_anchors = 4

# --- the tutorials -----------------------------------------------------------------------------------
nb_execution_mode = "force"  # run at every build: never stale
nb_execution_raise_on_error = True  # a cell that raises fails the build
nb_execution_timeout = 600  # s per cell
nb_execution_show_tb = True  # the traceback in the build log when a cell fails
nb_merge_streams = True
# The kernel inherits this process's environment: CI exports MPLBACKEND=Agg, under which a notebook
# shows no figure; the kernel's own inline backend does.
os.environ["MPLBACKEND"] = "module://matplotlib_inline.backend_inline"

# --- API reference -----------------------------------------------------------------------------------
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # the numpydoc sections give the types; signatures stay readable
autodoc_preserve_defaults = True
numpydoc_show_class_members = False  # autodoc lists the members; numpydoc's own tables would repeat them
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# --- HTML --------------------------------------------------------------------------------------------
html_theme = "furo"
html_title = f"gearcosim {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
