"""wrinkle_casadi: wrinkling of pre-stretched cylindrical membranes of non-uniform thickness.

Tension-field (relaxed-energy) membrane model of Patil, Nordmark and Eriksson (2015),
formulated symbolically in CasADi, solved by Newton steps or by Ipopt energy minimisation.

The public names, by topic:

Input
    :class:`Case`, :class:`Load`, :class:`Dimensions`, :func:`case_from_dict`; the
    thickness profiles :class:`UniformThickness`, :class:`LinearThickness`,
    :class:`TabulatedThickness`, :class:`CallableThickness`, :func:`read_thickness_csv`;
    the materials :class:`MooneyRivlin`, :class:`Gent`, :class:`Ogden`; the controls
    :data:`CONTROLS` and :func:`control_of`.
Solving
    :class:`Membrane`, :func:`solve`, :class:`Problem`; the solver options
    :class:`NewtonOptions`, :class:`IpoptOptions`, :class:`ContinuationOptions`;
    :data:`DEFAULT_MODES` (the wave numbers ``1..64`` that ``solve`` checks) and
    :data:`MAX_MODES`; :data:`MAX_NODES`, the largest mesh.
Paths
    :func:`follow` (a load path by arclength continuation), :func:`follow_parameter` (a
    case parameter at a fixed load), :func:`follow_fold` (a limit point in a second
    parameter), :func:`ipopt_volume_sequence` (Ipopt minimisations at given volumes).
Results
    :class:`Result`, :class:`Branch`, :class:`FoldCurve` (NumPy only, saved as ``.npz``);
    the records :class:`Stability` (``Result.stability``) and :class:`WrinkledInterval`
    (``Result.wrinkled``, ``Branch.wrinkled``), read as attributes or as mappings.
Figures
    :func:`plot_profile` (:func:`plot_meridian` and :func:`plot_stretches` of a result),
    :func:`plot_path` (:func:`plot_load_path` and :func:`plot_band_map` of a path),
    :func:`path_figure`, :func:`plot_modes` (:func:`plot_wave_eigenvalues`,
    :func:`plot_mode_shape` and :func:`plot_mode_surface` of a result checked per wave
    number), :func:`plot_surface` and :func:`plot_surface3d` (the deformed membrane in 3D,
    coloured by state) (Matplotlib; drawn on the caller's axes or on figures that no ``pyplot``
    state holds, with the backend left alone).
Fits
    :func:`fit` (free material constants, ``M``, ``delta`` or ``c1_mpa`` fitted to measured
    points, :class:`FitData`, with standard errors in a :class:`FitResult`),
    :func:`synthetic_data` (points computed by the model, with noise), :func:`sensitivities`
    (exact derivatives of an output with respect to case parameters), :func:`plot_fit`.
Code, sweeps and studies
    :func:`export_code` (C source of the residual, band and energy), :func:`run_sweep`
    and :func:`load_spec` (parameter sweeps), :func:`load_study` (a study of the paper).
Errors
    :class:`WrinkleError` and its subclasses :class:`InputError`,
    :class:`ConvergenceError`, :class:`ResultFileError`.

``import wrinkle_casadi`` needs NumPy alone: the names that need CasADi (or Matplotlib,
or the sweep machinery) load on first use, so that results can be read where CasADi is
not installed.

>>> import wrinkle_casadi as w
>>> w.control_of("volume-ratio").name
'volume'
>>> sorted(w.CONTROLS)
['fluid-level', 'fluid-volume', 'pressure', 'volume']
"""

from __future__ import annotations

from typing import Any

__version__ = "0.1.0"

from .case import Case, Dimensions, Load, case_from_dict  # noqa: E402
from .errors import ConvergenceError, InputError, ResultFileError, WrinkleError  # noqa: E402
from .model.controls import CONTROLS, control_of  # noqa: E402
from .model.material import Gent, MooneyRivlin, Ogden  # noqa: E402
from .model.names import DEFAULT_MODES, MAX_MODES, MAX_NODES  # noqa: E402
from .model.thickness import (  # noqa: E402
    CallableThickness,
    LinearThickness,
    TabulatedThickness,
    UniformThickness,
    read_thickness_csv,
)
from .results.branch import Branch  # noqa: E402
from .results.records import Stability, WrinkledInterval  # noqa: E402
from .results.result import Result  # noqa: E402
from .solvers.options import ContinuationOptions, IpoptOptions, NewtonOptions  # noqa: E402

# name -> "module" (the attribute of that name) or "module:attribute", loaded on first use
_LAZY = {
    "Membrane": "membrane", "solve": "membrane", "Problem": "discretisation.problem",
    "follow": "path", "ipopt_volume_sequence": "path", "follow_parameter": "parametric",
    "follow_fold": "folds", "FoldCurve": "folds", "export_code": "codegen:export",
    "run_sweep": "sweep", "load_spec": "sweep",
    "plot_profile": "plotting", "plot_meridian": "plotting", "plot_stretches": "plotting",
    "plot_path": "plotting", "plot_load_path": "plotting", "plot_band_map": "plotting", "path_figure": "plotting",
    "plot_modes": "plotting", "plot_wave_eigenvalues": "plotting", "plot_mode_shape": "plotting",
    "plot_mode_surface": "plotting", "plot_critical_wave_number": "plotting",
    "load_study": "studies:load",
    "fit": "fitting", "FitData": "fitting.data", "FitResult": "fitting", "synthetic_data": "fitting:synthetic",
    "sensitivities": "fitting.sensitivity", "plot_fit": "plotting", "plot_surface": "plotting",
    "plot_surface3d": "plotting",
}

__all__ = ["Case", "Dimensions", "Load", "case_from_dict", "ConvergenceError", "InputError",
           "ResultFileError", "WrinkleError", "CONTROLS", "control_of", "DEFAULT_MODES", "MAX_MODES", "MAX_NODES", "Gent", "MooneyRivlin", "Ogden",
           "CallableThickness", "LinearThickness", "TabulatedThickness", "UniformThickness",
           "read_thickness_csv", "Branch", "Result", "Stability", "WrinkledInterval", "ContinuationOptions", "IpoptOptions",
           "NewtonOptions", *_LAZY]


def __getattr__(name: str) -> Any:
    """The lazily loaded names of :data:`_LAZY`, imported on each access (PEP 562)."""
    if name in _LAZY:
        import importlib

        module, _, attribute = _LAZY[name].partition(":")
        return getattr(importlib.import_module(f".{module}", __name__), attribute or name)
    raise AttributeError(f"module 'wrinkle_casadi' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})
