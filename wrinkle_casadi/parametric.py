r"""Continuation in a case parameter (``delta``, ``M`` or a material parameter) at a fixed load.

Each value of the parameter is a different experiment: the membrane is pre-stretched by
``delta`` (uniform tension, ``docs/theory.md`` section 8), glued to disks of radius ``Af``, and
loaded.  So the pre-stretch is part of the continued system: besides the membrane's
unknowns ``y``, the element stretches ``l_e`` of the pre-stretch and the stretch ``l_A``
of the thinnest end are unknowns, with the equations

    h_e Wbar'(l_e) = h_{e+1} Wbar'(l_{e+1})      (uniform tension, e = 1..N-1)
    h_thin Wbar'(l_A) = h_1 Wbar'(l_1)           (the thinnest end, h_thin = min(M, 2 - M))
    sum_e l_e dZ_e = delta L

and the disks at ``Af = l_A^-1/2``, the top at ``delta L``, the thickness
``h = M + 2 (1 - M) Z/L``.  The fixed load is a pressure, a fluid level, or a volume ratio
``V*/Vpre`` with ``Vpre = pi Af^2 delta L`` following the parameter.

Writing the tension as a chain (not with ``tau`` as an unknown) leaves a single dense
row, so the exact Jacobian is cheap to colour.  The parameters are
``q = (delta, M, *material values)``, the material's flat values in the order of
``material.parameter_names`` (``alpha`` for Mooney-Rivlin; a list parameter ``mu`` gives
``mu_1, mu_2, ...``).  Only the ``relaxed`` pre-stretch of a uniform or linear thickness is
supported.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .case import Case, Load
from .discretisation.prestretch import uniform_tension_stretches
from .errors import InputError
from .membrane import Membrane, require_membrane, versions
from .model.controls import control_of
from .model.material import uniaxial_energy
from .model.thickness import LinearThickness, UniformThickness
from .path import bound_reached
from .results.branch import Branch
from .results.wrinkles import wrinkled_intervals
from .solvers.continuation import (
    Continuation,
    FollowedPath,
    PathPoint,
    ResidualSystem,
    follow_path,
    progress_observer,
    solve_at,
    turning_points,
)

# ranges of the geometric parameters; a material parameter ranges from its declared minimum
RANGES = {"delta": (1.0, np.inf), "M": (0.0, 2.0)}
OPEN_ENDS = {"M": "so that the thickness stays positive"}  # ranges whose ends are not allowed, and why


def case_parameters(case: Case) -> tuple[str, ...]:
    """The parameters a continuation can follow: ``delta``, ``M`` and the material's flat parameters."""
    return ("delta", "M", *case.material.parameter_names)


def parameter_range(case: Case, parameter: str) -> tuple[float, float]:
    """``(low, high)`` of a case parameter: ``delta`` from 1, ``M`` in ``(0, 2)``, a material
    parameter from its declared minimum (its other limits, such as Ogden's positive shear
    modulus, are checked by :func:`allowed`)."""
    if parameter in RANGES:
        return RANGES[parameter]
    return case.material.declaration(parameter).minimum, np.inf


def case_at(case: Case, parameter: str, value: float) -> Case:
    """The case with one case parameter at ``value`` (validated: raises :class:`InputError`)."""
    if parameter == "delta":
        return case.replace(delta=value)
    if parameter == "M":
        return case.replace(thickness=LinearThickness(value))
    return case.replace(material=case.material.with_value(parameter, value))


def allowed(case: Case, parameter: str, value: float) -> bool:
    """Whether the case is valid with ``parameter`` at ``value`` (the material's own checks, and
    the lock of a locking material for ``delta``)."""
    try:
        case_at(case, parameter, value)
    except InputError:
        return False
    return True


def check_target(case: Case, parameter: str, to: float, low: float, high: float, flag: str = "--to") -> None:
    """Raise :class:`InputError` if a target value lies outside ``[low, high]`` or makes the case invalid."""
    reason = OPEN_ENDS.get(parameter)
    if not (low < to < high if reason else low <= to <= high):
        interval = f"({low:g}, {high:g}) {reason}" if reason else f"[{low:g}, {high:g}]"
        raise InputError(f"{flag} for {parameter} must lie in {interval}, got {to:g}")
    try:
        case_at(case, parameter, to)
    except InputError as exc:
        raise InputError(f"{flag} for {parameter} is not allowed: {exc}") from None


class ParametricSystem:
    """The membrane at a fixed load with ``q = (delta, M, *material values)`` as parameters."""

    def __init__(self, membrane: Membrane, load: Load):
        case = membrane.case
        if case.prestretch != "relaxed":
            raise InputError(f"continuation in a case parameter needs prestretch 'relaxed', got {case.prestretch!r}")
        if not isinstance(case.thickness, (UniformThickness, LinearThickness)):
            raise InputError(f"continuation in a case parameter needs a uniform or linear thickness, got "
                             f"{case.thickness.kind!r}")
        control = control_of(load.kind)
        if control.fluid and control.constrained:
            raise InputError("continuation in a case parameter takes a pressure, volume-ratio or fluid-level load")
        load.check_against(case)
        self.membrane, self.load = membrane, load
        self.control = control
        problem = membrane.problem
        n_y = problem.residual_function(self.control).size1_in(0)
        n_e = problem.elements
        self.sizes = (n_y, n_e)
        unknowns = ca.MX.sym("Y", n_y + n_e + 1)
        self.names = case_parameters(case)
        q = ca.MX.sym("q", len(self.names))
        delta, m, material_values = q[0], q[1], q[2:]
        y = unknowns[:n_y]
        stretches = unknowns[n_y : n_y + n_e]
        end_stretch = unknowns[-1]
        s_mid = ca.DM(problem.midpoints / case.aspect)
        thickness = m + 2 * (1 - m) * s_mid
        thin = ca.fmin(m, 2 - m)
        l, values = ca.SX.sym("l"), ca.SX.sym("material", len(self.names) - 2)
        wbar = uniaxial_energy(case.material, l, *(values[k] for k in range(values.numel())))
        force = ca.Function("uniaxial_force", [l, values], [ca.gradient(wbar, l)])
        tension = thickness * force.map(n_e)(stretches.T, material_values).T
        equations = ca.vertcat(
            tension[:-1] - tension[1:],
            thin * force(end_stretch, material_values) - tension[0],
            (ca.dot(stretches, ca.DM(problem.element_lengths)) - delta * case.aspect) / case.aspect,
        )
        radius = end_stretch**-0.5
        prestretch_volume = np.pi * radius**2 * delta * case.aspect
        lay = problem.parameter_layout
        entries = [ca.MX(v) for v in membrane.parameters()]
        material_entries = [(name, material_values[k]) for k, name in enumerate(self.names[2:])]
        for name, value in [("bottom_radius", radius), ("top_radius", radius), ("top_position", delta * case.aspect),
                            *material_entries]:
            entries[lay[name].start] = value
        for k in range(n_e):
            entries[lay["thickness"].start + k] = thickness[k]
        value = control.load_value(load.value, 1.0, 1.0)  # a volume ratio times Vpre, which follows q
        entries[lay[control.parameter].start] = value * prestretch_volume if control.ratio else ca.MX(value)
        full = ca.vertcat(*entries)
        # the symbolic residual (differentiable), also when the membrane solves with compiled kernels
        residual = problem.symbolic_functions(self.control)[0](y, full)
        self.system = ResidualSystem(ca.Function("parametric_residual", [unknowns, q], [ca.vertcat(residual, equations)]),
                                     residual_floor=problem.residual_floor)
        self.full_parameters = ca.Function("full_parameters", [unknowns, q], [full, prestretch_volume])

    def start(self) -> tuple[np.ndarray, np.ndarray]:
        """Unknowns and ``q`` at the membrane's own case (one solve at the load)."""
        membrane, case = self.membrane, self.membrane.case
        _, y, _, _ = membrane.equilibrium(self.load)
        stretches, _ = uniform_tension_stretches(membrane.problem)
        end_stretch = membrane.prestretch.bottom_radius ** -2
        m = case.thickness.M if isinstance(case.thickness, LinearThickness) else 1.0
        return (np.concatenate([y, stretches, [end_stretch]]),
                np.array([case.delta, m, *case.material.parameter_values()]))


def follow_parameter(membrane: Membrane, parameter: str, load: Load, *, to: float | None = None,
                     max_steps: int = 200, ds: float = 0.05, ds_max: float = 1.0,
                     max_volume_ratio: float | None = None, max_radius: float | None = None,
                     options: dict | None = None, progress=None) -> Branch:
    """Trace equilibria at a fixed ``load`` as ``parameter`` varies.

    ``parameter`` is ``delta``, ``M`` or a flat parameter of the case's material
    (:func:`case_parameters`).  Starts at the membrane's own value and goes towards ``to``
    (increasing if ``to`` is not given).  Ends as :func:`~wrinkle_casadi.path.follow` does,
    and with ``bound`` when the parameter leaves its range (``delta >= 1``, ``0 < M < 2``,
    a material parameter's declared minimum) or the case becomes invalid (:func:`allowed`:
    a material's own checks, a pre-stretch at the lock of a locking material).
    """
    require_membrane(membrane, "follow_parameter")
    names = case_parameters(membrane.case)
    if parameter not in names:
        raise InputError(f"case parameter must be one of {', '.join(names)}, got {parameter!r}")
    began = time.perf_counter()
    para = ParametricSystem(membrane, load)
    u0, q0 = para.start()
    index = names.index(parameter)
    start_value = float(q0[index])
    if to is not None and to == start_value:
        raise InputError(f"--to must differ from the start value {start_value:g} of {parameter}")
    low, high = parameter_range(membrane.case, parameter)
    if to is not None:
        check_target(membrane.case, parameter, to, low, high)
    increasing = to is None or to > start_value
    base, direction = q0.copy(), np.zeros(q0.size)
    base[index], direction[index] = 0.0, 1.0
    problem = membrane.problem
    n_y, _ = para.sizes

    def quantities(u: np.ndarray) -> dict:
        full, vpre = para.full_parameters(u[:-1], base + u[-1] * direction)
        full = np.asarray(full).ravel()
        y = u[:n_y]
        effective = membrane.effective_parameters(para.control, y, full)
        out = problem.energy(y[: problem.size], effective)
        nodes = np.asarray(out[5]).ravel()
        l1, l2 = np.asarray(out[6]).ravel(), np.asarray(out[7]).ravel()
        return {"load": float(u[-1]), "pressure": problem.parameter(effective, "pressure"),
                "volume_ratio": float(out[2]) / float(vpre),
                "fluid_level": problem.parameter(effective, "level") if membrane.case.fluid_density else np.nan,
                "top_position": float(nodes[-1]), "max_radius": float(np.max(nodes[0::2])),
                "r": nodes[0::2], "z": nodes[1::2], "wrinkled": wrinkled_intervals(l1, l2, problem.grid),
                "negative_eigenvalues": membrane.negative_eigenvalues(para.control, y, full)}

    def inside(value: float) -> bool:
        return (low < value < high or (parameter != "M" and value == low)) and allowed(membrane.case, parameter, value)

    def fixed(guess: np.ndarray, value: float) -> tuple[np.ndarray, float] | None:
        exact = solve_at(para.system, parameter, guess, base + value * direction)
        return None if exact is None else (exact, 0.0)

    def bounds(path: FollowedPath, point: PathPoint, record: dict) -> str | None:
        return bound_reached(record, max_volume_ratio, max_radius)

    start = [PathPoint(np.append(u0, start_value), 0.0, 0, ds, 0.0)]
    continuation = Continuation(para.system, parameter, base, direction, start, record=quantities, solve_fixed=fixed)
    followed = follow_path(continuation, to=to, increasing=increasing, inside=inside,
                           observers=(progress_observer(progress), bounds), ds=ds, ds_max=ds_max, max_steps=max_steps,
                           options=options)
    points, collected = followed.points, followed.records
    loads = np.array([p.load for p in points])
    limit_points = []
    for _, u, kind in turning_points(para.system, parameter, points, base, direction, continuation.weights):
        if u is not None:
            q = quantities(u)
            limit_points.append({"load": q["load"], parameter: q["load"], "pressure": q["pressure"],
                                 "volume_ratio": q["volume_ratio"],
                                 "fluid_level": None if np.isnan(q["fluid_level"]) else q["fluid_level"],
                                 "kind": kind})
    arrays = {"load": loads, "arclength": np.array([p.s for p in points]),
              "iterations": np.array([p.iterations for p in points]), "step": np.array([p.ds for p in points]),
              "residual_norm": np.array([p.residual_norm for p in points]),
              "unknowns": np.array([p.u[:-1] for p in points])}
    for name in ("pressure", "volume_ratio", "fluid_level", "top_position", "max_radius", "r", "z",
                 "negative_eigenvalues"):
        arrays[name] = np.array([q[name] for q in collected])
    termination = followed.termination
    return Branch(case=membrane.case.to_dict(), control=parameter, termination=termination, message=followed.message,
                  arrays=arrays, wrinkled=[q["wrinkled"] for q in collected], limit_points=limit_points,
                  timing={"build_s": membrane.build_seconds, "path_s": time.perf_counter() - began,
                          "steps": len(points) - 1, "newton_iterations": int(sum(p.iterations for p in points))},
                  prestretch_volume=membrane.prestretch_volume, versions=versions(), fixed_load=load.to_dict())
