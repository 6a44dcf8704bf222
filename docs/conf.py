"""Sphinx configuration of the lambdacirc documentation site (built by scripts/docs.sh)."""

from __future__ import annotations

import os
import pathlib

import lambdacirc

ROOT = pathlib.Path(__file__).resolve().parent.parent

project = "lambdacirc"
author = "the lambdacirc developers"
copyright = "the lambdacirc developers; MIT OR Apache-2.0"
release = lambdacirc.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
    "sphinx_copybutton",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "**.ipynb_checkpoints", "auto_examples/*.md5"]

# Every reference to the package's own names must resolve (warnings are errors).
nitpicky = True

myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
# GitHub's heading anchors, so that links written for GitHub (page.md#anchor) resolve here.
myst_heading_anchors = 4

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "within_subsection_order": "FileNameSortKey",
}

html_theme = "pydata_sphinx_theme"
html_title = f"lambdacirc {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []

os.environ.setdefault("MPLBACKEND", "Agg")
