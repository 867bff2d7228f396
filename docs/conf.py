"""Sphinx configuration of the psp3-noc documentation site.

Build it from the repository's top folder (warnings are errors):

    pip install -e ".[docs]" && sphinx-build -W -b html docs docs/_build/html

The pages are Markdown (MyST), the API reference comes from the docstrings (autodoc, napoleon
for the Google style, sphinx-autodoc-typehints for the annotations), the command-line
reference from the argparse parsers (sphinx-argparse), and the notebooks of ``notebooks/``
(linked as ``docs/notebooks``) are executed at build time by myst-nb, with a cache in
``docs/_build/.jupyter_cache`` that a rebuild refreshes when a notebook changes.
"""

import os
import sys
from pathlib import Path

import noc
import psp3_pin

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "psp3-noc"
author = "psp3-noc developers"
copyright = "2026, psp3-noc developers"  # noqa: A001 (Sphinx's name)
release = psp3_pin.__version__
version = release
assert noc.__version__ == release, "noc and psp3_pin must share one version"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",          # Google-style docstrings; before the typehints extension
    "sphinx_autodoc_typehints",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",       # MathJax 3 copied into the site: formulas render offline
    "sphinxarg.ext",                # the command-line reference, from the argparse parsers
    "sphinx_copybutton",
    "myst_nb",                      # Markdown pages (it loads myst-parser) and the notebooks
    "public_api",                   # docs/_ext: every name of each __all__, each object once
    "argparse_text",                # docs/_ext: the parsers' help as plain text, not reST
]

source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "jupyter_execute", "**.ipynb_checkpoints"]

# MyST: $...$ maths in the pages, ::: fences, anchors for the headings of the pages
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# autodoc: the public-api directive lists what each page documents (its module's __all__)
autodoc_default_options = {
    "member-order": "bysource",
}
autodoc_member_order = "bysource"
autoclass_content = "class"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
# "Attributes:" sections become attribute entries (targets with their descriptions); autodoc
# adds no undocumented members, so that a dataclass field is described once
napoleon_use_ivar = False
typehints_use_signature = False
typehints_use_signature_return = False
always_document_param_types = False
typehints_defaults = None

# myst-nb: execute the notebooks at build time (cached; a changed notebook runs again), fail
# the build on an error in a cell, and stop a cell that runs for more than 5 minutes (the
# slowest notebook, 06, takes about 25 s in all; the whole site builds in 40-95 s)
nb_execution_mode = "cache"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# the pages are full of command lines: "--force" must not become an en dash
smartquotes = False

html_theme = "furo"
html_title = f"psp3-noc {release}"
html_static_path = []
