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
myst_enable_extensions = ["dollarmath"]

autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_validation_checks: set[str] = set()

html_theme = "pydata_sphinx_theme"
html_title = f"wrinkle_casadi {release}"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}



def detached_figures(block, block_vars, gallery_conf, **kwargs):
    """Image scraper of the Matplotlib figures an example holds that ``pyplot`` does not.

    The package's figure functions (``plot_fit``, ``plot_profile``, ...) return figures of
    their own, outside ``pyplot``; each one held in a variable of the example is saved once,
    after the block that made it.
    """
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    paths = []
    for value in list(block_vars["example_globals"].values()):
        if isinstance(value, Figure) and value.canvas.manager is None and not getattr(value, "_gallery_saved", False):
            path = next(block_vars["image_path_iterator"])
            value.savefig(path)
            value._gallery_saved = True
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "image_scrapers": ("matplotlib", detached_figures),
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "write_computation_times": False,
}

logger = logging.getLogger(__name__)

# Scripts that write pages (and their figures) from computations, run before reading the
# sources so the pages' numbers cannot go stale: (script, arguments, arguments when quick).
GENERATORS = [
    ("scripts/studies_page.py", ["--page", "docs/studies.md", "--figures", "docs/figures"], ["--quick"]),
]


def run_generators(app) -> None:
    """Run each generator script that exists with this Python, from the repository root."""
    for script, arguments, quick in GENERATORS:
        path = ROOT / script
        if not path.exists():
            logger.info("skipping %s: the script does not exist", script)
            continue
        command = [sys.executable, str(path), *arguments, *(quick if QUICK else [])]
        logger.info("running %s", " ".join(command[1:]))
        subprocess.run(command, cwd=ROOT, check=True)


def setup(app) -> None:
    app.connect("builder-inited", run_generators)
