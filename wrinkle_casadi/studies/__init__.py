"""The paper's studies (``docs/studies.md``), one module a question.

Each module has ``NAME``, ``QUESTION`` (one line), ``main(argv=None) -> dict`` and
``section(result, figures="figures") -> str``.  ``main`` parses ``--outdir`` and
``--nodes`` (a coarse mesh for a quick run), computes, saves its data (``.npz``/CSV) and
figures (``<name>_*.png``) under the output folder, and returns the numbers behind its
claims (also written as ``<name>.json``).  ``section`` builds the study's part of
``docs/studies.md`` from those numbers (the JSON as read back), so every number on the
page comes from a run; ``scripts/studies_page.py`` puts the sections together.  Modules
use only the public API.  Run one with ``wrinkle-casadi study NAME --outdir DIR`` or
``python scripts/NAME.py``.
"""

from __future__ import annotations

import importlib

NAMES = ("prestretch", "medium", "thickness", "end_conditions", "relaxed_vs_standard", "softening",
         "routes", "mesh_convergence", "dimensional", "modes")


def load(name: str):
    """The study module called ``name``.

    Parameters
    ----------
    name : str
        One of :data:`NAMES`.

    Returns
    -------
    module
        The module, with ``NAME``, ``QUESTION``, ``main(argv=None) -> dict`` and ``section``.

    Raises
    ------
    InputError
        If ``name`` is not a study.

    Examples
    --------
    >>> load("medium").QUESTION.startswith("Gas or fluid at equal volume")
    True
    """
    if name not in NAMES:
        from .. import InputError

        raise InputError(f"study must be one of {', '.join(NAMES)} or all, got {name!r}")
    return importlib.import_module(f".{name}", __name__)
