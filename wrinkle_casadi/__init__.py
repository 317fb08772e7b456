"""wrinkle_casadi: wrinkling of pre-stretched cylindrical membranes of non-uniform thickness.

Tension-field (relaxed-energy) membrane model of Patil, Nordmark and Eriksson (2015),
formulated symbolically in CasADi, solved by Newton steps or by Ipopt energy minimisation.

The modules that need CasADi (``Membrane``, ``solve``, ``Problem``) load on first use, so
that results can be read and plotted where CasADi is not installed.
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

from .case import Case, Dimensions, Load, case_from_dict  # noqa: E402
from .errors import ConvergenceError, InputError, ResultFileError, WrinkleError  # noqa: E402
from .model.thickness import (  # noqa: E402
    CallableThickness,
    LinearThickness,
    TabulatedThickness,
    UniformThickness,
    read_thickness_csv,
)
from .results.result import Result  # noqa: E402

_LAZY = {"Membrane": "membrane", "solve": "membrane", "Problem": "discretisation.problem",
         "MooneyRivlin": "model.material", "Gent": "model.material",
         "Ogden": "model.material"}

__all__ = ["Case", "Dimensions", "Load", "case_from_dict", "ConvergenceError", "InputError",
           "ResultFileError", "WrinkleError", "CallableThickness", "LinearThickness",
           "TabulatedThickness", "UniformThickness", "read_thickness_csv", "Result", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        module = importlib.import_module(f".{_LAZY[name]}", __name__)
        return getattr(module, name)
    raise AttributeError(f"module 'wrinkle_casadi' has no attribute {name!r}")
