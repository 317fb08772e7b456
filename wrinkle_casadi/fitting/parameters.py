r"""Free parameters of a fit, and the case's parameter vector as a CasADi function of them.

A free parameter is a flat constant of the case's material (``alpha``, ``jm``, ``mu_1``,
...), ``M`` of the linear thickness law, the pre-stretch ``delta``, or, for dimensional
data, the modulus ``c1_mpa``.  They enter the equilibrium equations through the parameter
vector of the case's :class:`~wrinkle_casadi.discretisation.problem.Problem`: the material
entries, the element thicknesses ``h_e = M + 2 (1 - M) Z_e/L``, the top ``z_N = delta L``,
and the disks' radius ``Af``, which the pre-stretch fixes (``docs/theory.md`` section 8).

The pre-stretch is the uniform-tension cylinder: ``h_e Wbar'(l_e) = tau`` for each
element, ``sum l_e dZ_e = delta L``, and at the thinnest section ``h* Wbar'(l*) = tau``;
then ``Af = l*^-1/2`` and ``Vpre = pi Af^2 delta L``.  These ``N + 2`` equations in the
*pre-stretch unknowns* ``q = (l_1..l_N, tau, l*)`` are written symbolically
(:meth:`ParameterMap.prestretch_residual`), so that every derivative with respect to a
free parameter is exact: through the implicit function theorem in the reduced problem, as
constraints in the simultaneous one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

from ..case import Case, Dimensions
from ..discretisation.prestretch import natural_stretches, uniform_tension_stretches
from ..errors import InputError
from ..membrane import Membrane
from ..model.controls import control_of
from ..model.material import uniaxial_energy
from ..model.supports import support_of
from ..model.thickness import LinearThickness, UniformThickness
from .data import FitData

CASE_PARAMETERS = ("M", "delta", "fluid_density")  # free parameters of the case besides the material's constants
DIMENSIONAL_PARAMETERS = ("c1_mpa",)
VALID = {"M": (0.0, 2.0, True, True), "delta": (1.0, math.inf, False, False),
         "fluid_density": (0.0, math.inf, True, False), "c1_mpa": (0.0, math.inf, True, False)}  # (lower, upper, lower excluded, upper excluded)


@dataclass(frozen=True)
class Free:
    """One free parameter: its name, first value and bounds (both within its valid range)."""

    name: str
    initial: float
    lower: float
    upper: float


def valid_range(case: Case, name: str) -> tuple[float, float, bool, bool]:
    """``(lower, upper, lower excluded, upper excluded)`` of a free parameter's values."""
    if name in VALID:
        return VALID[name]
    p = case.material.declaration(name)
    return (p.minimum, math.inf, p.strict, False)


def nonzero(case: Case, name: str) -> bool:
    """Whether a free parameter's value must not be zero (an Ogden exponent)."""
    return name not in VALID and case.material.declaration(name).nonzero


def _range_words(bounds: tuple[float, float, bool, bool]) -> str:
    lower, upper, open_lower, open_upper = bounds
    words = []
    if lower > -math.inf:
        words.append(f"{'>' if open_lower else '>='} {lower:g}")
    if upper < math.inf:
        words.append(f"{'<' if open_upper else '<='} {upper:g}")
    return " and ".join(words) or "finite"


def _inside(value: float, bounds: tuple[float, float, bool, bool]) -> bool:
    lower, upper, open_lower, open_upper = bounds
    above = value > lower if open_lower else value >= lower
    below = value < upper if open_upper else value <= upper
    return above and below


def current_value(case: Case, dimensions: Dimensions | None, name: str) -> float:
    """The value of a free parameter in ``case`` (and ``dimensions``)."""
    if name == "delta":
        return float(case.delta)
    if name == "M":
        return float(case.thickness.M) if isinstance(case.thickness, LinearThickness) else 1.0
    if name == "c1_mpa":
        return float(dimensions.c1_mpa)
    if name == "fluid_density":
        return float(case.fluid_density)
    return float(dict(zip(case.material.parameter_names, case.material.parameter_values()))[name])


def free_parameters(case: Case, dimensions: Dimensions | None, data: FitData, names: list[str],
                    initial: dict[str, float] | None = None, bounds: dict[str, tuple[float, float]] | None = None
                    ) -> list[Free]:
    """The free parameters, checked against the case and the data.

    Parameters
    ----------
    case, dimensions : Case, Dimensions or None
        The case (and its dimensional data, for ``c1_mpa``).
    data : FitData
        The measurements (at least as many points as free parameters).
    names : list of str
        The free parameters.
    initial : dict, optional
        First values by name (default: the case's values).
    bounds : dict, optional
        ``(lower, upper)`` by name, within the valid range (default: the valid range).

    Raises
    ------
    InputError
        For a name the case does not have, a repeated name, an initial value or bound
        outside the valid range, initial values or bounds of parameters that are not free,
        or fewer data points than free parameters.
    """
    initial, bounds = dict(initial or {}), dict(bounds or {})
    allowed = [*case.material.parameter_names, "M", "delta", *(("fluid_density",) if case.fluid_density else ()),
               *(DIMENSIONAL_PARAMETERS if dimensions else ())]
    if not names:
        raise InputError(f"give at least one free parameter; this case has {', '.join(allowed)}")
    for name in names:
        if name not in allowed:
            extra = "; c1_mpa is free only with dimensional data" if name == "c1_mpa" else ""
            raise InputError(f"free parameter {name!r} is not a parameter of this case; allowed: "
                             f"{', '.join(allowed)}{extra}")
    if len(set(names)) != len(names):
        raise InputError(f"free parameter {next(n for n in names if names.count(n) > 1)!r} is given twice")
    for given, what in ((initial, "initial value"), (bounds, "bounds")):
        for name in given:
            if name not in names:
                raise InputError(f"{what} of {name!r}, which is not free; the free parameters: {', '.join(names)}")
    if "M" in names and not isinstance(case.thickness, (LinearThickness, UniformThickness)):
        raise InputError("M is free only with the linear thickness law (or the uniform one, M = 1), "
                         f"not with a {type(case.thickness).__name__}")
    if "fluid_density" in names and data is not None and not data.fluid:
        raise InputError("fluid_density is free only with fluid data (columns fluid_volume_ratio, fluid_level): "
                         "gas under volume control carries no fluid")
    if "c1_mpa" in names and (data is None or not data.dimensional):
        raise InputError("c1_mpa is free only with dimensional data (columns volume_ml, pressure_kpa)")
    if data is not None and data.points < len(names):
        raise InputError(f"{data.points} data points cannot determine {len(names)} free parameters "
                         f"({', '.join(names)}); give at least {len(names)}")
    out = []
    for name in names:
        valid = valid_range(case, name)
        value = float(initial.get(name, current_value(case, dimensions, name)))
        if not (math.isfinite(value) and _inside(value, valid)):
            raise InputError(f"initial value of {name} must be {_range_words(valid)}, got {value!r}")
        lower, upper = (float(b) for b in bounds.get(name, (valid[0], valid[1])))
        if name in bounds:
            for bound, label in ((lower, "lower"), (upper, "upper")):
                if not math.isfinite(bound):
                    raise InputError(f"{label} bound of {name} must be a finite number, got {bound!r} "
                                     "(leave the bound out for no bound)")
                if not _inside(bound, valid):
                    raise InputError(f"{label} bound of {name} must be {_range_words(valid)}, got {bound!r}")
        if not lower < upper:
            raise InputError(f"bounds of {name} must have lower < upper, got {lower!r}:{upper!r}")
        if name in bounds and not lower <= value <= upper:
            raise InputError(f"initial value of {name} {value!r} is outside its bounds {lower!r}:{upper!r}")
        if nonzero(case, name):  # a value that must not be 0: the bounds keep the first value's sign
            if value == 0:
                raise InputError(f"initial value of {name} must be nonzero, got {value!r}")
            if lower < 0 < upper:
                if name in bounds:
                    raise InputError(f"bounds of {name} must not contain 0 (it must be nonzero), got "
                                     f"{lower!r}:{upper!r}")
                lower, upper = (0.0, upper) if value > 0 else (lower, 0.0)
                valid = (lower, upper, True, True)
        # a valid range that excludes its end is kept off it by a relative margin
        open_lower = lower == valid[0] and valid[2] and math.isfinite(lower)
        open_upper = upper == valid[1] and valid[3] and math.isfinite(upper)
        lo = lower + 1e-9 * max(1.0, abs(lower)) if open_lower else lower
        hi = upper - 1e-9 * max(1.0, abs(upper)) if open_upper else upper
        out.append(Free(name, value, lo, hi))
    return out


def with_values(case: Case, dimensions: Dimensions | None, values: dict[str, float]
                ) -> tuple[Case, Dimensions | None]:
    """The case (and dimensions) with free parameters set (validated by the case)."""
    material = case.material
    fields: dict[str, Any] = {}
    for name, value in values.items():
        if name == "delta":
            fields["delta"] = float(value)
        elif name == "M":
            fields["thickness"] = LinearThickness(float(value))
        elif name == "fluid_density":
            fields["fluid_density"] = float(value)
        elif name == "c1_mpa":
            dimensions = dataclasses.replace(dimensions, c1_mpa=float(value))
        else:
            material = material.with_value(name, float(value))
    if dimensions is not None:  # the dimensional data of the same material: its moduli in MPa
        dimensions = in_mpa(dimensions, material)
        if dimensions.fluid_density is not None:
            fields["fluid_density"] = dimensions.fluid_density
    return dataclasses.replace(case, material=material, **fields), dimensions


def in_mpa(dimensions: Dimensions, material: Any) -> Dimensions:
    """``dimensions`` whose material (``c2_mpa``, or the moduli in MPa) is ``material`` at its ``c1_mpa``."""
    c1 = dimensions.c1_mpa
    if dimensions.material is None:
        return dataclasses.replace(dimensions, c2_mpa=float(material.alpha) * c1)
    table = material.to_dict()
    for p in material.parameters:
        if p.modulus:
            value = table[p.name]
            table[p.name] = [v * c1 for v in value] if p.sequence else value * c1
    return dataclasses.replace(dimensions, material=table)


def check_fit_case(case: Case) -> None:
    """The cases whose pre-stretched state the fit writes symbolically: a uniform-tension cylinder on fixed disks.

    The support must hold the top disk at ``delta L`` (``top_free`` false) and have no
    options of its own, so that the parameter vector holds no value of the pre-stretched
    state besides the disks' radius and the top's position.
    """
    support = support_of(case.end)
    if case.prestretch != "relaxed" or case.energy != "relaxed" or support.top_free or support.options:
        raise InputError(f"fit needs the relaxed energy with the relaxed pre-stretch and a top held at delta L "
                         f"(end fixed: the uniform-tension cylinder); got energy {case.energy}, prestretch "
                         f"{case.prestretch}, end {case.end}")


class ParameterMap:
    """The parameter vector of each data point as a CasADi function of the free parameters.

    Parameters
    ----------
    membrane : Membrane
        The membrane at the first values (its problem's functions serve every value).
    dimensions : Dimensions or None
        The dimensional data (``gas-dimensional`` data).
    data : FitData
        The measurements.
    free : list of Free
        The free parameters.
    """

    def __init__(self, membrane: Membrane, dimensions: Dimensions | None, data: FitData | None, free: list[Free],
                 control: str | None = None, absolute: bool = False):
        check_fit_case(membrane.case)
        self.membrane, self.dimensions, self.data, self.free = membrane, dimensions, data, free
        self.names = [f.name for f in free]
        problem, case = membrane.problem, membrane.case
        self.control = control or (data.control if data is not None else "volume")
        in_ml = data is not None and data.dimensional
        self.problem = problem
        self.theta = ca.MX.sym("theta", len(free))
        n = problem.elements
        self.q = ca.MX.sym("q", n + 2)  # l_1..l_N, tau, l*
        value = {name: self.theta[k] for k, name in enumerate(self.names)}
        material_values = [value.get(name, v) for name, v in
                           zip(case.material.parameter_names, case.material.parameter_values())]
        delta = value.get("delta", case.delta)
        length = case.aspect
        s = problem.midpoints / length
        if "M" in value:
            m = value["M"]
            thickness = m + 2 * (1 - m) * ca.DM(s)
            thinnest = ca.fmin(m, 2 - m)
        else:
            thickness = ca.DM(problem.thickness)
            nodal = np.asarray(case.thickness(problem.grid / length), dtype=float)
            thinnest = float(min(np.min(problem.thickness), np.min(nodal)))
        stretch = ca.MX.sym("l")
        parameters = ca.MX.sym("material", len(material_values))
        force = ca.Function("uniaxial_force", [stretch, parameters],
                            [ca.gradient(uniaxial_energy(case.material, stretch, *ca.vertsplit(parameters)), stretch)])
        material = ca.vertcat(*[ca.MX(v) if not isinstance(v, ca.MX) else v for v in material_values])
        stretches, tau, natural = self.q[:n], self.q[n], self.q[n + 1]
        element_forces = force.map(n)(stretches.T, ca.repmat(material, 1, n)).T
        self.prestretch_residual = ca.Function(
            "prestretch_residual", [self.q, self.theta],
            [ca.vertcat(thickness * element_forces - tau, ca.dot(stretches, ca.DM(problem.element_lengths)) - delta * length,
                        thinnest * force(natural, material) - tau)])
        radius = natural**-0.5
        self.vpre = ca.Function("vpre", [self.q, self.theta], [math.pi * radius**2 * delta * length])
        # the parameter vector of a data point at load value v
        load = ca.MX.sym("v")
        layout = problem.parameter_layout
        base = np.asarray(membrane.parameters(), dtype=float)
        entries = [ca.MX(float(x)) for x in base]

        def put(name: str, expression: Any) -> None:
            where = layout[name]
            if name == "thickness":
                for k, index in enumerate(range(where.start, where.stop)):
                    entries[index] = thickness[k]
            else:
                entries[where.start] = expression

        for name, v in zip(case.material.parameter_names, material_values):
            put(name, v)
        if "M" in value:
            put("thickness", thickness)
        put("top_position", delta * length)
        put("bottom_radius", radius)
        put("top_radius", radius)
        control_of_map = control_of(self.control)
        if in_ml:
            scale = dimensions.radius_mm**3 / 1000.0  # ml of one dimensionless volume A0^3
            put(control_of_map.parameter, load / scale)
        elif control_of_map.ratio and not absolute:
            put(control_of_map.parameter, load * self.vpre(self.q, self.theta))
        else:
            put(control_of_map.parameter, load)
        if "fluid_density" in value:
            put("density", value["fluid_density"])
        for held, held_value in control_of_map.held:
            put(held, held_value)
        self.parameters = ca.Function("point_parameters", [self.theta, self.q, load], [ca.vertcat(*entries)])
        # the model's value of the measured quantity from the control's unknown (the pressure or level)
        unknown = ca.MX.sym("xi")
        if in_ml:
            c1 = value.get("c1_mpa", dimensions.c1_mpa)
            measured = unknown * c1 * 1e3 * dimensions.thickness_mm / dimensions.radius_mm
        else:
            measured = unknown
        self.measured = ca.Function("measured", [unknown, self.theta], [measured])

    @property
    def initial(self) -> np.ndarray:
        return np.array([f.initial for f in self.free])

    @property
    def lower(self) -> np.ndarray:
        return np.array([f.lower for f in self.free])

    @property
    def upper(self) -> np.ndarray:
        return np.array([f.upper for f in self.free])

    def values(self, theta: np.ndarray) -> dict[str, float]:
        return {name: float(v) for name, v in zip(self.names, theta)}

    def case_at(self, theta: np.ndarray) -> tuple[Case, Dimensions | None]:
        return with_values(self.membrane.case, self.dimensions, self.values(theta))

    def prestretch(self, theta: np.ndarray) -> np.ndarray:
        """The pre-stretch unknowns ``q`` at ``theta`` (the package's own pre-stretch solve)."""
        case, _ = self.case_at(theta)
        problem = self.problem
        thickness = np.asarray(case.thickness(problem.midpoints / case.aspect), dtype=float)
        stand_in = SimpleNamespace(case=case, elements=problem.elements, thickness=thickness,
                                   element_lengths=problem.element_lengths)
        stretches, tau = uniform_tension_stretches(stand_in)
        nodal = np.asarray(case.thickness(problem.grid / case.aspect), dtype=float)
        thinnest = min(float(np.min(thickness)), float(np.min(nodal)))
        if tau == 0.0:
            natural = 1.0
        else:
            natural = float(natural_stretches(stand_in, np.array([thinnest]), tau, np.array([np.max(stretches)]))[0])
        return np.concatenate([stretches, [tau, natural]])

    def prestretch_volume(self, theta: np.ndarray, q: np.ndarray) -> float:
        return float(self.vpre(q, theta))

    def point_parameters(self, theta: np.ndarray, q: np.ndarray, loads: np.ndarray | None = None) -> np.ndarray:
        """The parameter vectors at ``loads`` (default: the data points), one column each."""
        loads = self.data.load if loads is None else np.atleast_1d(np.asarray(loads, dtype=float))
        return np.asarray(self.parameters.map(loads.size)(theta, q, loads[None, :]))

    def model(self, states: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """The model's measured value at each point: the control's unknown of each column of ``states``."""
        return np.array([float(self.measured(states[-1, i], theta)) for i in range(states.shape[1])])
