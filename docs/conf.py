"""Sphinx configuration of the lambdacirc documentation site (built by scripts/docs.sh)."""

from __future__ import annotations

import os
import pathlib
import sys

import lambdacirc

ROOT = pathlib.Path(__file__).resolve().parent.parent
# The site's own extensions (docs/_ext: one job per file).
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

project = "lambdacirc"
author = "the lambdacirc developers"
copyright = "the lambdacirc developers; MIT OR Apache-2.0"
release = lambdacirc.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    # MathJax from the site itself (copied into _static/mathjax), not from a CDN: the pages
    # render offline, and the reader's check allows no other host.
    "sphinx-mathjax-offline",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "sphinxarg.ext",
    "sphinx_copybutton",
    "plain_bars",
    "stub_signatures",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_ext", "**.ipynb_checkpoints", "auto_examples/*.md5"]

# Text as written: "--json" stays two hyphens (docutils would make it an en dash).
smartquotes = False

# Every reference to the package's own names must resolve (warnings are errors).
nitpicky = True

myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
# GitHub's heading anchors, so that links written for GitHub (page.md#anchor) resolve here.
myst_heading_anchors = 4

# Classes list their members through autodoc's :members: (each with its own entry), not
# numpydoc's autosummary tables (which would need generated stub pages).
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
autodoc_member_order = "bysource"
# The package's type aliases (lambdacirc._typing) by name, not expanded.
autodoc_type_aliases = {n: n for n in ("ArrayLike", "CArray", "RArray", "PArray", "Number",
                                       "TimeKind", "Convergence", "FormationName")}
autodoc_default_options = {"undoc-members": False}
# The names the reference cannot link to: other projects' (no intersphinx inventory is
# available offline), shown as plain text.
nitpick_ignore_regex = [
    ("py:class", r"(numpy|np|npt|cf|scipy|concurrent|matplotlib|collections|typing|enum|pathlib)\..*"),
    # typing's names as the stubs write them (Optional[...], Sequence[...]).
    ("py:class", r"(Any|Optional|Union|Sequence|Literal|Callable|Iterator|Iterable|Mapping)"),
]

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "within_subsection_order": "FileNameSortKey",
    # The examples' code links the names it uses to this reference (the local build's own
    # inventory: no network).
    "doc_module": ("lambdacirc",),
    "reference_url": {"lambdacirc": None},
}

html_theme = "pydata_sphinx_theme"
html_title = f"lambdacirc {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    # The guide's titles are long: the header shows the first few, the rest under "More".
    "header_links_before_dropdown": 3,
}
html_static_path: list[str] = []
# The theme's colour mode when the reader has chosen none (empty, its script logs an error).
html_context = {"default_mode": "auto"}

os.environ.setdefault("MPLBACKEND", "Agg")
