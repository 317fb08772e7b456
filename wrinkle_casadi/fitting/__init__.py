r"""Fit material constants, the thickness law and the pre-stretch to measured data (``docs/fit.md``).

>>> import wrinkle_casadi as w
>>> truth = w.Case(nodes=21, aspect=4, delta=1.2)
>>> data = synthetic(truth, None, [1.5, 2.0, 2.5, 3.0])
>>> found = fit(w.Case(nodes=21, aspect=4, delta=1.2, material=w.MooneyRivlin(0.3)), data, ["alpha"])
>>> found.converged, round(found.parameters["alpha"], 6)
(True, 0.1)

:func:`fit` builds the case at the first values, follows a volume-controlled path to the
largest measured volume for the first states, and solves the sequential problem
(:func:`~wrinkle_casadi.fitting.routes.sequential`), the simultaneous one
(:func:`~wrinkle_casadi.fitting.routes.simultaneous`), or by default the first and, if it
does not converge, the second; the uncertainty comes from the exact reduced Jacobian at the
optimum (:mod:`~wrinkle_casadi.fitting.statistics`).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ..case import Case, Dimensions, case_from_dict
from ..errors import InputError
from ..membrane import Membrane, versions
from ..results.files import write_npz
from .data import KINDS, FitData
from .parameters import ParameterMap, check_fit_case, free_parameters, with_values
from .routes import Reduced, initial_states, sequential, simultaneous
from .statistics import IDENTIFIABLE_CONDITION, Uncertainty, uncertainty

METHODS = ("auto", "sequential", "simultaneous")
FORMAT = "wrinkle_casadi.fitting/1"

__all__ = ["FitData", "FitResult", "IDENTIFIABLE_CONDITION", "METHODS", "fit", "synthetic"]


@dataclass
class FitResult:
    """A fit: the parameters found, their uncertainty, the data and the model at them.

    Attributes
    ----------
    converged : bool
        Whether the route converged (with every equilibrium equation met).
    parameters : dict
        Name to value: the fitted values (the best point found when not converged).
    initial : dict
        Name to first value.
    uncertainty : Uncertainty or None
        Standard errors, correlation, RMS and identifiability (``None`` when not converged).
    data : FitData
        The measurements.
    model : numpy.ndarray
        The model's value at each data point.
    iterations : int
        Ipopt iterations (simultaneous) or misfit evaluations (sequential).
    method : str
        ``simultaneous`` or ``sequential``.
    message : str
        The route's own word on how it ended.
    case : dict
        The case at the fitted values.
    timing : dict
        Seconds: ``setup_s`` (build, first path and states), ``solve_s`` (the route),
        ``statistics_s``, ``total_s``.
    route : dict
        The route's statistics: Ipopt's attempts and the largest equation residual
        (simultaneous), Jacobian evaluations and failed solves (sequential).
    """

    IDENTIFIABLE_CONDITION: ClassVar[float] = IDENTIFIABLE_CONDITION

    converged: bool
    parameters: dict[str, float]
    initial: dict[str, float]
    uncertainty: Uncertainty | None
    data: FitData
    model: np.ndarray
    iterations: int
    method: str
    message: str
    case: dict
    dimensions: dict | None = None
    timing: dict = field(default_factory=dict)
    states: np.ndarray | None = None
    prestretch_volume: float | None = None  # Vpre at the fitted values (dimensionless)
    route: dict = field(default_factory=dict)  # the route's own statistics (attempts, evaluations, ...)

    def curve(self, points: int = 200):
        """The volume-controlled path at the fitted values, to the largest measured volume (a Branch)."""
        from ..path import follow
        membrane = Membrane(case_from_dict(self.case))
        control = self.data.control
        if self.data.dimensional:
            largest = float(self.data.load[-1]) * 1000.0 / self.dimensions["radius_mm"] ** 3
        else:
            largest = float(self.data.load[-1]) * membrane.prestretch_volume
        return follow(membrane, control, to=largest, max_steps=10 * points)

    @property
    def residuals(self) -> np.ndarray:
        """``model - measured`` at each data point."""
        return self.model - self.data.measured

    def summary(self) -> dict[str, Any]:
        """The JSON summary of ``fit --json``."""
        u = self.uncertainty
        names = list(self.parameters)
        out: dict[str, Any] = {
            "converged": self.converged, "method": self.method, "message": self.message,
            "parameters": self.parameters, "initial": self.initial,
            "standard_errors": (dict(zip(names, map(float, u.standard_errors)))
                                if u is not None and u.standard_errors is not None else None),
            "correlation": (u.correlation.tolist() if u is not None and u.correlation is not None else None),
            "rms": float(np.sqrt(np.sum(self.data.weight * self.residuals**2) / np.sum(self.data.weight))),
            "points": self.data.points, "iterations": self.iterations,
            "identifiable": None if u is None else u.identifiable,
            "condition_number": None if u is None else u.condition_number,
            "unidentified_combination": None if u is None else u.combination,
            "data": {"kind": self.data.kind, "columns": list(self.data.columns), "source": self.data.source},
            "route": self.route, "timing": self.timing, "case": self.case,
        }
        if self.dimensions is not None:
            out["dimensions"] = self.dimensions
        return out

    def save(self, path: str, overwrite: bool = True) -> str:
        """Write the fit to ``path`` (``.npz`` with a JSON ``metadata`` entry) atomically."""
        metadata = {**self.summary(), "format": FORMAT, "versions": versions()}
        arrays = {"load": self.data.load, "measured": self.data.measured, "weight": self.data.weight,
                  "model": self.model, "metadata": np.array(json.dumps(metadata))}
        if self.states is not None:
            arrays["states"] = self.states
        return write_npz(path, arrays, overwrite)


def _data_of(data: FitData | str | dict) -> FitData:
    if isinstance(data, FitData):
        return data
    if isinstance(data, str):
        return FitData.read(data)
    if isinstance(data, dict):
        return FitData.from_columns(data)
    raise InputError(f"data must be a FitData, a file name or a mapping of columns, got {type(data).__name__}")


def setup(case: Case, data: FitData | str | dict, free: list[str], initial: dict | None = None,
          bounds: dict | None = None, dimensions: Dimensions | None = None
          ) -> tuple[ParameterMap, np.ndarray, np.ndarray]:
    """The parameter map at the first values, its pre-stretch unknowns and the first states.

    Raises
    ------
    InputError
        For data, free parameters or bounds the case cannot take (see
        :func:`~wrinkle_casadi.fitting.parameters.free_parameters`), or volumes not above the
        pre-stretched volume.
    ConvergenceError
        If the first states cannot be found.
    """
    if not isinstance(case, Case):
        raise InputError(f"case must be a Case, got {type(case).__name__}")
    data = _data_of(data)
    check_fit_case(case)
    if data.dimensional and dimensions is None:
        raise InputError("dimensional data (volume_ml, pressure_kpa) needs the dimensional case "
                         "(radius_mm, length_mm, thickness_mm, c1_mpa)")
    if data.fluid and case.fluid_density is None:
        raise InputError("fluid data (fluid_volume_ratio, fluid_level) needs the fluid density of the case")
    specs = free_parameters(case, dimensions, data, list(free), initial, bounds)
    first_case, first_dimensions = with_values(case, dimensions, {f.name: f.initial for f in specs})
    membrane = Membrane(first_case)
    mapping = ParameterMap(membrane, first_dimensions if dimensions is not None else None, data, specs)
    theta = mapping.initial
    q = mapping.prestretch(theta)
    vpre = mapping.prestretch_volume(theta, q)
    if data.dimensional:
        volumes = data.load * 1000.0 / dimensions.radius_mm**3
        if np.any(volumes <= vpre):
            row = int(np.flatnonzero(volumes <= vpre)[0])
            raise InputError(f"volume_ml {float(data.load[row])!r} is not above the pre-stretched volume "
                             f"{vpre * dimensions.radius_mm**3 / 1000.0:.6g} ml at the first values")
    elif not data.fluid and np.any(data.load <= 1.0):  # a fluid volume is any part of Vpre and more
        load_name = data.columns[0]
        row = int(np.flatnonzero(data.load <= 1.0)[0])
        raise InputError(f"{data.source}: {load_name} must be above 1 (above the pre-stretched volume), got "
                         f"{float(data.load[row])!r}")
    states = initial_states(mapping, theta, q)
    return mapping, q, states


def fit(case: Case, data: FitData | str | dict, free: list[str], *, initial: dict | None = None,
        bounds: dict | None = None, dimensions: Dimensions | None = None, method: str = "auto",
        max_iter: int = 200, progress=None) -> FitResult:
    """Fit the free parameters of ``case`` to ``data``.

    Parameters
    ----------
    case : Case
        The membrane (the relaxed energy with the relaxed pre-stretch and a fixed end); its
        values of the free parameters are the first values unless ``initial`` gives them.
    data : FitData, str or dict
        The measurements, or a data file, or columns by name (:mod:`~wrinkle_casadi.fitting.data`).
    free : list of str
        The free parameters: flat material constants, ``M``, ``delta``, and ``c1_mpa`` for
        dimensional data.
    initial : dict, optional
        First values by name.
    bounds : dict, optional
        ``(lower, upper)`` by name, within each parameter's valid range.
    dimensions : Dimensions, optional
        The dimensional case, for ``volume_ml, pressure_kpa`` data.
    method : {"auto", "sequential", "simultaneous"}
        The route (``docs/fit.md``): ``sequential`` solves every point at each trial of the
        parameters; ``simultaneous`` is one Ipopt problem in the parameters and all the
        states; ``auto`` (the default) runs the sequential route and, if it does not
        converge, the simultaneous one from the same first values (each converged where the
        other did not). ``FitResult.method`` is the route of the answer, ``route["tried"]``
        every route run.
    max_iter : int
        Ipopt iterations, or misfit evaluations of the sequential route.
    progress : callable, optional
        ``progress(route, count, rms)``: ``route`` ``"sequential"`` after each misfit
        evaluation (``count`` evaluations so far), ``"simultaneous"`` at the first point
        and after each Ipopt iteration (``count`` iterations of the attempt), with the RMS
        misfit there (in the units of the measured column; ``nan`` where the points could
        not be solved). Nothing is reported without it.

    Returns
    -------
    FitResult
        ``converged`` false when the route did not converge: then ``parameters`` is the
        best point it found and there is no ``uncertainty``.

    Raises
    ------
    InputError
        For bad data or parameters (see :func:`setup`), or an unknown ``method``.
    ConvergenceError
        If the first states (a path at the first values) cannot be found.
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    began = time.perf_counter()
    mapping, q, states = setup(case, data, free, initial, bounds, dimensions)
    setup_s = time.perf_counter() - began
    routes = {"sequential": sequential, "simultaneous": simultaneous}
    reduced = Reduced(mapping)  # built once: the routes and the statistics share it
    tried = []
    for name in (("sequential", "simultaneous") if method == "auto" else (method,)):
        outcome = routes[name](mapping, states, q, max_iter=max_iter, reduced=reduced, progress=progress)
        tried.append(f"{name}: {'converged' if outcome.converged else outcome.message}")
        if outcome.converged:
            break
    method = name
    outcome.stats["tried"] = tried
    statistics_began = time.perf_counter()
    model, rates = reduced.rates(outcome.theta, outcome.q, outcome.states)
    found = uncertainty(mapping.names, outcome.theta, model - mapping.data.measured, rates,
                        mapping.data.weight) if outcome.converged else None
    fitted_case, fitted_dimensions = mapping.case_at(outcome.theta)
    now = time.perf_counter()
    timing = {"setup_s": setup_s, "solve_s": outcome.seconds, "statistics_s": now - statistics_began,
              "total_s": now - began}
    return FitResult(outcome.converged, mapping.values(outcome.theta), mapping.values(mapping.initial), found,
                     mapping.data, model, outcome.iterations, method, outcome.message, fitted_case.to_dict(),
                     None if fitted_dimensions is None else fitted_dimensions.to_dict(), timing, outcome.states,
                     mapping.prestretch_volume(outcome.theta, outcome.q), outcome.stats)


def synthetic(case: Case, dimensions: Dimensions | None, loads: list[float], kind: str | None = None,
              noise: float = 0.0, seed: int = 0) -> FitData:
    """Data computed by the model itself at ``loads``, with Gaussian noise of standard deviation ``noise``.

    ``kind`` defaults to ``gas`` (``gas-dimensional`` with ``dimensions``, ``fluid`` for a
    case with a fluid density).  The loads are ``V/Vpre`` (``Vf/Vpre``), or ml.
    """
    kind = kind or ("gas-dimensional" if dimensions is not None else "fluid" if case.fluid_density else "gas")
    if kind not in KINDS:
        raise InputError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if (kind == "gas-dimensional") != (dimensions is not None):
        raise InputError("synthetic gas-dimensional data need the dimensions, and only they do: "
                         f"kind {kind!r} with dimensions {'given' if dimensions is not None else 'missing'}")
    load_name, measured_name = KINDS[kind]
    stand_in = FitData.from_columns({load_name: list(loads), measured_name: np.zeros(len(loads))})
    if kind == "gas" and np.any(stand_in.load <= 1.0):
        raise InputError(f"{load_name} must be above 1 (above the pre-stretched volume), got "
                         f"{float(stand_in.load[0])!r}")
    check_fit_case(case)
    membrane = Membrane(case)
    mapping = ParameterMap(membrane, dimensions, stand_in, free_parameters(case, dimensions, stand_in,
                                                                           ["delta"]))
    q = mapping.prestretch(mapping.initial)
    states = initial_states(mapping, mapping.initial, q)
    model = mapping.model(states, mapping.initial)
    noisy = model + noise * np.random.default_rng(seed).standard_normal(model.size)
    return FitData.from_columns({load_name: stand_in.load, measured_name: noisy}, source="synthetic")
