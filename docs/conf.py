"""Sphinx configuration: the Markdown pages, the API reference and the example gallery.

Build (warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

``WRINKLE_CASADI_DOCS_QUICK=1`` runs the gallery's examples and the page generators at a
small size (few nodes, short paths), for a quick local check; the published pages come
from a build without it.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

from sphinx.util import logging

import wrinkle_casadi

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs"))  # gallery_scrapers
QUICK = os.environ.get("WRINKLE_CASADI_DOCS_QUICK") == "1"
if QUICK:  # the examples read this variable (they run inside this process)
    os.environ["WRINKLE_CASADI_EXAMPLES_QUICK"] = "1"
os.environ.setdefault("MPLBACKEND", "Agg")

project = "wrinkle_casadi"
author = "The wrinkle_casadi developers"
copyright = "The wrinkle_casadi developers, BSD-3-Clause"
version = release = wrinkle_casadi.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

templates_path = ["_templates"]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip",
                    "auto_examples/*.json", "auto_examples/*.md5", "**/sg_execution_times.rst"]

# Markdown: headings get GitHub's anchors, so links like theory.md#52-... resolve
myst_heading_anchors = 4

autosummary_generate = True
# a package's page documents what its modules define, not the names it re-exports (each
# object once under its module; the public names have their own pages)
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()

html_theme = "pydata_sphinx_theme"
html_title = f"wrinkle_casadi {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "image_scrapers": ("gallery_scrapers.detached_figures", "matplotlib"),  # by name: the config stays picklable
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "write_computation_times": False,
}

logger = logging.getLogger(__name__)

# Scripts that write pages (and their figures) from computations, run before the sources
# are read, so the numbers of those pages cannot go stale: (script, arguments).  With
# WRINKLE_CASADI_DOCS_QUICK=1 each gets its
# small-size flag (``--quick``, else ``--nodes 21``, as its ``--help`` offers), and the
# pages it rewrites then hold small-size numbers; scripts/verification_page.py --quick
# rewrites nothing: it checks the page against its template and committed records.  scripts/fit_example.py (docs/fit.md) is
# not among them: its full run takes tens of minutes on two cores, so it is run by hand
# (docs/fit.md says how); WRINKLE_CASADI_DOCS_FIT=1 adds it to a build.
GENERATORS = [
    ("scripts/studies_page.py", ["--page", "docs/studies.md", "--figures", "docs/figures"]),
    ("scripts/maps.py", ["--outdir", "docs/figures", "--sweeps", "docs/_build/maps"]),
    ("scripts/folds_page.py", ["--page", "docs/folds.md"]),
    ("scripts/verification_page.py", ["--page", "docs/verification.md"]),
]
if os.environ.get("WRINKLE_CASADI_DOCS_FIT") == "1":
    GENERATORS.append(("scripts/fit_example.py", ["--out", "docs/fit.md", "--figure", "docs/figures/fit_example.png"]))
QUICK_NODES = "21"


def quick_arguments(command: list[str]) -> list[str]:
    """The small-size flag that a generator's ``--help`` lists, if any."""
    usage = subprocess.run([*command, "--help"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    if "--quick" in usage:
        return ["--quick"]
    if "--nodes" in usage:
        return ["--nodes", QUICK_NODES]
    return []


def run_generators(app) -> None:
    """Run each generator script with this Python, from the repository root (a failure fails the build)."""
    for script, arguments in GENERATORS:
        path = ROOT / script
        command = [sys.executable, str(path)]
        command += [*arguments, *(quick_arguments(command) if QUICK else [])]
        logger.info("running %s", " ".join(command[1:]))
        subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)


def setup(app) -> None:
    app.connect("builder-inited", run_generators)
