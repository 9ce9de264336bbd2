"""Sphinx configuration of the gfs_control documentation.

Build (from the repository root, offline; warnings are errors in CI)::

    pip install '.[docs]'
    python -m sphinx -W -b html docs docs/_build/html

The API pages are written from ``gfs_control.__all__`` before each build
(``_ext/gfs_api.py``), and the notebooks of ``notebooks/`` are copied in and
executed, so the rendered outputs are those of the installed package.
"""

import builtins
import os
import shutil
import sys

import sphinx.ext.autosummary

# The notebooks' kernels inherit this; the matrices are small and OpenBLAS
# threads contend on a shared machine (as in conftest.py).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "_ext"))

import gfs_control  # noqa: E402
import gfs_api  # noqa: E402

project = "gfs_control"
author = "gfs_control developers"
copyright = "gfs_control developers"
release = version = gfs_control.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "gfs_api",      # bare names in docstrings found on the face or in a namespace
]
# No intersphinx: the build must not need the network, and the inventories
# of numpy, scipy and python-control are only online.  Every reference to
# this package must resolve (nitpicky); those to other packages cannot.
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(control|ct|numpy|np|scipy|matplotlib|slycot)(\..*)?"),
    (r"py:.*", "|".join(n for n in dir(builtins) if not n.startswith("_"))),
    # private helpers and unexported constants named in docstrings: no page
    (r"py:.*", r"(.*\.)?_\w+"),
    (r"py:data", r"ZERO_DB"),
]

# -- API pages -------------------------------------------------------------
gfs_api.write_api(os.path.join(HERE, "api"))

autosummary_generate = True
# The docstrings cite "eq. (8)" in their first sentences; autosummary would end
# the summary at "eq." (it knows only "e.g.", "i.e.", "et al." and "vs.").
sphinx.ext.autosummary.WELL_KNOWN_ABBREVIATIONS += (" eq.", " eqs.", " ref.", " refs.")
autosummary_imported_members = True
templates_path = ["_templates"]
autodoc_typehints = "none"
autodoc_member_order = "bysource"
# Class members are documented by the class template (autoclass :members:),
# not by numpydoc's member tables, whose stubs autosummary would not write.
numpydoc_show_class_members = False
numpydoc_attributes_as_param_list = True
numpydoc_xref_param_type = False

# -- Notebooks -------------------------------------------------------------
NOTEBOOKS = os.path.join(HERE, "..", "notebooks")
_nb_out = os.path.join(HERE, "notebooks")
os.makedirs(_nb_out, exist_ok=True)
_sources = {f for f in os.listdir(NOTEBOOKS) if f.endswith(".ipynb")}
for f in os.listdir(_nb_out):             # notebooks removed from notebooks/
    if f.endswith(".ipynb") and f not in _sources:
        os.remove(os.path.join(_nb_out, f))
for f in sorted(_sources):
    src, dst = os.path.join(NOTEBOOKS, f), os.path.join(_nb_out, f)
    if not os.path.exists(dst) or open(src, "rb").read() != open(dst, "rb").read():
        shutil.copyfile(src, dst)

nb_execution_mode = "force"          # outputs of the package as installed
nb_execution_timeout = 600           # per cell; all notebooks take about 2-3 min
nb_execution_raise_on_error = True   # a failing notebook fails the build
nb_execution_show_tb = True
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath", "deflist"]
myst_heading_anchors = 3

# -- HTML ------------------------------------------------------------------
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "_ext", "**.ipynb_checkpoints"]
html_theme = "pydata_sphinx_theme"
html_title = f"gfs_control {version}"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "navbar_align": "left",
}
html_show_sourcelink = False
# Pages without sub-pages: no empty navigation column, wider code.
html_sidebars = {"user_guide": [], "method": [], "results": [],
                 "equations": [], "changelog": []}
