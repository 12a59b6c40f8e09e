"""Sphinx configuration of kinelab's documentation site (``make docs``).

Sphinx + MyST-NB + the PyData theme: the docstrings are numpydoc, which Sphinx's autodoc and the
numpydoc extension render as they are (the scientific-Python ecosystem kinelab sits in — xarray,
scipy, movement — documents itself the same way), and MyST-NB executes and renders the numbered
notebooks and the pages that make figures. Everything is built offline: no intersphinx
inventories, no remote images, no CDN (the theme ships its assets).

Generated at build time (``_ext/kinelab_docs.py``, into ``_generated/``): one API page per name
in ``kinelab.__all__``, the command-line reference from ``kinelab.cli``'s argparse parser, the
notebook index from ``notebooks/*.ipynb``, the evaluation tables.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))

import kinelab  # noqa: E402

# The notebooks and the figure pages run on the short synthetic sample, as under nbval
# (notebooks/conftest.py); kernels inherit this environment. Values already set win.
os.environ.setdefault("KINELAB_NB_DURATION", "14")
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("COLUMNS", "92")  # argparse's help width in the CLI reference
# the kernels must import this worktree's kinelab, whatever is installed
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
)

project = "kinelab"
author = "kinelab developers"
copyright = "2026, kinelab developers"  # noqa: A001
version = release = kinelab.__version__

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",
    "myst_nb",
    "kinelab_docs",
]

exclude_patterns = [
    "_build",
    "Thumbs.db",
    ".DS_Store",
    "notebooks/README.md",
    "notebooks/conftest.py",
    "notebooks/.ipynb_checkpoints",
    "**.ipynb_checkpoints",
    # included into other pages, not pages of their own
    "_generated/project_toc.md",
    "_generated/evaluation_tables.md",
]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"

# every reference must resolve; third-party types are named in docstrings but have no
# inventory offline (no intersphinx: the build never touches the network)
nitpicky = True
nitpick_ignore_regex = [
    (
        r"py:.*",
        r"(xr|xarray|np|numpy|pd|pandas|matplotlib|mpl|plt|dask|distributed|ipywidgets"
        r"|traitlets|scipy|os|pathlib|collections|typing|datetime)(\..*)?",
    ),
    (r"py:.*", r"(Path|PathLike|Any|Callable|Mapping|Sequence|Iterable|Iterator)"),
]
suppress_warnings = ["mystnb.unknown_mime_type"]

# --- autodoc / numpydoc -----------------------------------------------------------------------
autodoc_typehints = "none"  # the numpydoc sections give the types, with units
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()

# --- MyST / MyST-NB ---------------------------------------------------------------------------
myst_enable_extensions = ["colon_fence", "dollarmath", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = os.environ.get("KINELAB_DOCS_EXECUTE", "cache")
nb_execution_cache_path = str(DOCS / "_build" / ".jupyter_cache")
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_execution_in_temp = False  # each notebook runs in its own folder, so ../data_samples works
nb_merge_streams = True
nb_output_stderr = "remove-warn"

# --- HTML -------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"kinelab {release}"
html_static_path: list[str] = []
html_extra_path = ["_generated/extra"]
html_last_updated_fmt = None
html_copy_source = False
html_show_sourcelink = False
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "navbar_align": "left",
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"**": ["sidebar-nav-bs"]}
