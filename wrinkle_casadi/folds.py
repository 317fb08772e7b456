r"""Two-parameter continuation of pressure limit points (fold curves) and their cusps.

A limit point of a gas path (control ``pressure``) is a state where the pressure turns:
the Jacobian ``J_Y = dR/dY`` of the equilibrium equations is singular. Held at one
limit point while a case parameter ``q`` (``delta``, ``M`` or a material parameter) varies,
it traces a fold curve. Its unknowns are ``U = (Y, p, phi)``:

    R(Y; p, q)           = 0        equilibrium (n equations)
    J_Y(Y; p, q) phi     = 0        phi is a null vector of J_Y (n equations)
    c . phi - 1          = 0        normalisation, c the initial null vector

``Y`` are the unknowns of :class:`~wrinkle_casadi.parametric.ParametricSystem` (the
membrane's free nodal values, the element stretches of the pre-stretch and the stretch of
the thinnest end), so each value of ``q`` is its own experiment with its own
pre-stretch. The pressure ``p`` is an unknown. ``J_Y phi`` is one forward-mode
directional derivative (``casadi.jtimes``). The extended system is continued in ``q`` by
the same continuation driver as every path (:func:`~wrinkle_casadi.solvers.continuation.follow_path`
on a :class:`~wrinkle_casadi.solvers.continuation.ResidualSystem`). Where two limit points
meet and vanish (a cusp in the ``(q, p)`` plane), the curve in ``(U, q)`` stays smooth and
``q`` turns. The cusp is located as a limit point of ``q`` along the fold curve, by
:func:`~wrinkle_casadi.solvers.continuation.locate_limit`.

Each point also records the curvature ``p''`` of the one-parameter path through the fold
(``psi . R_YY[phi, phi] + psi . R_p p'' = 0`` with ``psi`` the left null vector): negative
at a pressure maximum, positive at a minimum, zero at the cusp.

>>> import wrinkle_casadi as w
>>> from wrinkle_casadi.folds import follow_fold
>>> curve = follow_fold(w.Membrane(w.Case(nodes=21, delta=1.2)), "delta", to=1.3)
>>> curve.termination
'reached target'
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .case import Load
from .errors import ConvergenceError, InputError
from .membrane import Membrane, require_membrane, versions
from .parametric import ParametricSystem, allowed, case_parameters, check_target, parameter_range
from .path import follow, load_direction
from .results.branch import Branch
from .results.files import ArrayAttributes, read_npz, write_npz
from .solvers.continuation import (
    ChordSearch,
    Continuation,
    FollowedPath,
    PathPoint,
    ResidualSystem,
    arclength_weights,
    follow_path,
    locate_limit,
    progress_observer,
    turning_points,
)
from .solvers.newton import newton
from .solvers.options import NewtonOptions

FORMAT = "wrinkle_casadi.fold_curve/1"
FOLD_CONTROL = "pressure"  # a fold is a limit point of the gas pressure, followed in a second parameter
ARRAYS = ("value", "pressure", "volume_ratio", "max_radius", "curvature", "kind", "arclength", "iterations",
          "step", "residual_norm", "unknowns", "r", "z")
KINDS = ("maximum", "minimum")


# ---------------------------------------------------------------------------- the extended system
class FoldSystem:
    """The extended system of a pressure limit point with ``q = (delta, M, *material values)`` as parameters.

    ``system`` is a :class:`ResidualSystem` in ``U = (Y, p, phi)`` with parameters
    ``(q, c)``: the case parameters and the normalisation vector of ``phi``.
    """

    def __init__(self, membrane: Membrane):
        para = ParametricSystem(membrane, Load(FOLD_CONTROL, 0.0))  # the pressure entry is 0: p is added below
        self.membrane, self.parametric = membrane, para
        problem = membrane.problem
        n_y, n_e = para.sizes
        n = n_y + n_e + 1
        k = len(para.names)
        self.n_y, self.n = n_y, n
        self.size = 2 * n + 1
        y = ca.MX.sym("Y", n)
        p = ca.MX.sym("p")
        params = ca.MX.sym("parameters", k + n)
        q = params[:k]
        full, vpre = para.full_parameters(y, q)
        pressure = np.zeros(problem.parameter_size)
        pressure[problem.parameter_layout["pressure"]] = 1.0
        # the membrane rows at the pressure p; the pre-stretch rows do not depend on it
        equations = ca.Function("fold_equations", [y, p, params], [ca.vertcat(
            problem.symbolic_functions(FOLD_CONTROL)[0](y[:n_y], full + p * ca.DM(pressure)),
            para.system.residual_function()(y, q)[n_y:])])
        self.quantities = ca.Function("fold_quantities", [y, params], [full, vpre])
        try:  # scalar expressions: the second derivatives are then cheap to evaluate
            equations = equations.expand()
            sym = ca.SX.sym
        except RuntimeError:
            sym = ca.MX.sym
        y, p, phi, params = sym("Y", n), sym("p"), sym("phi", n), sym("parameters", k + n)
        residual = equations(y, p, params)
        j_phi = ca.jtimes(residual, y, phi)
        u = ca.vertcat(y, p, phi)
        extended = ca.vertcat(residual, j_phi, ca.dot(params[k:], phi) - 1)
        self.system = ResidualSystem(ca.Function("fold_residual", [u, params], [extended]),
                                     ca.Function("fold_jacobian", [u, params], [ca.jacobian(extended, u), extended]))
        # the functions below take the same parameters (q, c); c is not used by them
        self.jacobian_y = ca.Function("fold_jacobian_y", [y, p, params], [ca.jacobian(residual, y)])
        # second derivative along phi and the pressure column, for the curvature p''
        self.second = ca.Function("fold_second", [y, p, phi, params],
                                  [ca.jtimes(j_phi, y, phi), ca.jacobian(residual, p)])

    def split(self, u: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
        """``(Y, p, phi)`` of an extended state."""
        n = self.n
        return u[:n], float(u[n]), u[n + 1 : 2 * n + 1]

    def curvature(self, u: np.ndarray, params: np.ndarray) -> float:
        """``p''`` of the one-parameter path through the fold, for ``phi`` of unit 2-norm.

        From the second derivative of ``R(Y(s), p(s)) = 0`` at ``Y' = phi``, ``p' = 0``:
        ``p'' = -psi . R_YY[phi, phi] / psi . R_p``, ``psi`` the left null vector of ``J_Y``.
        Negative at a pressure maximum, positive at a minimum.
        """
        y, p, phi = self.split(u)
        phi = phi / np.linalg.norm(phi)
        j = self.jacobian_y(y, p, params)
        psi = null_vector(j.T)
        second, column = (np.asarray(v).ravel() for v in self.second(y, p, phi, params))
        return float(-np.dot(psi, second) / np.dot(psi, column))

    def point(self, u: np.ndarray, params: np.ndarray) -> dict:
        """Pressure, ``V/Vpre``, largest radius, nodes and curvature of an extended state at ``(q, c)``."""
        y, p, _ = self.split(u)
        problem = self.membrane.problem
        full, vpre = self.quantities(y, params)
        full = np.asarray(full).ravel()
        full[problem.parameter_layout["pressure"]] = p
        out = problem.energy(y[: problem.size], full)
        curvature = self.curvature(u, params)
        nodes = np.asarray(out[5]).ravel()
        return {"pressure": p, "volume_ratio": float(out[2]) / float(vpre), "max_radius": float(np.max(nodes[0::2])),
                "r": nodes[0::2], "z": nodes[1::2], "curvature": curvature,
                "kind": "maximum" if curvature < 0 else "minimum"}


def null_vector(j: ca.DM, iterations: int = 8) -> np.ndarray:
    """Unit null vector of a (nearly) singular sparse matrix, by inverse iteration.

    Each step is one sparse LU solve (CSparse); the start is a fixed vector of ones with an
    alternating perturbation, so that it is not orthogonal to the null vector by accident.
    """
    n = j.size1()
    v = np.ones(n) + 0.5 * (-1.0) ** np.arange(n)
    v /= np.linalg.norm(v)
    for _ in range(iterations):
        w = np.asarray(ca.solve(j, ca.DM(v), "csparse")).ravel()
        if not np.all(np.isfinite(w)) or not np.any(w):
            break
        v = w / np.linalg.norm(w)
    else:
        return v
    # an exactly singular pivot: fall back to the dense singular value decomposition
    return np.linalg.svd(np.asarray(ca.densify(j)))[2][-1]


def solve_fixed(system: ResidualSystem, guess: np.ndarray, parameters: np.ndarray,
                tolerance: float = 1e-10) -> np.ndarray | None:
    """Plain Newton on the extended system at fixed parameters; ``None`` if it fails.

    Unlike :func:`~wrinkle_casadi.solvers.continuation.solve_at`, without CasADi's line
    search (on by default in its ``newton`` since 3.6): from a guess between two points of
    the curve, the first full step often raises the residual before Newton converges
    quadratically, and the backtracking then stalls far from the solution.
    """
    outcome = newton(system, "fold", guess, parameters, NewtonOptions(tolerance=tolerance, line_search=False))
    return outcome.y if outcome.converged else None


# ---------------------------------------------------------------------------- the result
@dataclass
class FoldCurve(ArrayAttributes):
    """A traced fold curve: per-point parameter, limit pressure, ``V/Vpre`` and kind, NumPy only.

    ``cusps`` are the located turning points of the parameter (where a maximum and a
    minimum of the pressure meet); ``samples`` the fold solved exactly at requested
    parameter values (one entry per crossing).
    """

    case: dict
    parameter: str
    termination: str
    message: str
    arrays: dict[str, np.ndarray]
    cusps: list[dict] = field(default_factory=list)
    samples: list[dict] = field(default_factory=list)
    start: dict = field(default_factory=dict)
    timing: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.arrays["value"].size)

    @property
    def cusp(self) -> dict | None:
        """The first cusp along the curve, or ``None``."""
        return self.cusps[0] if self.cusps else None

    def summary(self) -> dict[str, Any]:
        return {"parameter": self.parameter, "termination": self.termination, "message": self.message,
                "points": len(self), "cusps": self.cusps, "samples": self.samples, "start": self.start,
                "timing": self.timing, "case": self.case, "versions": self.versions}

    def save(self, path: str, overwrite: bool = True) -> str:
        """Write ``path`` (``.npz`` with JSON metadata) atomically; returns the path written."""
        meta = {**self.summary(), "format": FORMAT}
        del meta["points"]
        return write_npz(path, {"metadata": np.array(json.dumps(meta)), **self.arrays}, overwrite)

    @classmethod
    def load(cls, path: str) -> "FoldCurve":
        """Read a file written by :meth:`save` (NumPy only)."""
        meta, arrays = read_npz(path, "fold curve", FORMAT, required=tuple(ARRAYS))
        return cls(case=meta["case"], parameter=meta["parameter"], termination=meta["termination"],
                   message=meta.get("message", ""), arrays=arrays, cusps=meta["cusps"], samples=meta["samples"],
                   start=meta["start"], timing=meta["timing"], versions=meta.get("versions", {}))


# ---------------------------------------------------------------------------- the start
def limit_state(membrane: Membrane, branch: Branch, limit: dict) -> np.ndarray:
    """The located state ``(x, p)`` of a limit point of a pressure path (located again).

    ``branch.limit_points`` keeps only summaries; the state is found again by the same
    root finder on the same chord, so it is the state behind the summary.
    """
    problem = membrane.problem
    points = branch.path_points()
    base, direction = load_direction(membrane, FOLD_CONTROL)
    weights = arclength_weights(problem.residual_function(FOLD_CONTROL).size1_in(0))
    k0, k1 = limit["between"]
    u = locate_limit(ChordSearch(problem, FOLD_CONTROL, points[k0], points[k1], base, direction, weights))
    if u is None:
        raise ConvergenceError(f"the {limit['kind']} at p = {limit['pressure']:.6g} could not be located again")
    return u


def fold_start(fold: FoldSystem, branch: Branch, limit: dict) -> tuple[np.ndarray, np.ndarray]:
    """Extended unknowns ``U0`` and parameters ``(q0, c)`` at a located limit point."""
    u = limit_state(fold.membrane, branch, limit)
    y0, q0 = fold.parametric.start()
    y0[: fold.n_y] = u[:-1]
    p0 = float(u[-1])
    phi = null_vector(fold.jacobian_y(y0, p0, np.concatenate([q0, np.zeros(fold.n)])))
    phi = phi * np.sign(phi[np.argmax(np.abs(phi))])
    return np.concatenate([y0, [p0], phi]), np.concatenate([q0, phi])


# ---------------------------------------------------------------------------- the continuation
def follow_fold(membrane: Membrane, parameter: str = "delta", *, to: float | None = None,
                increasing: bool | None = None, bounds: tuple[float, float] | None = None,
                samples: tuple[float, ...] | list[float] = (), limit: str = "maximum",
                path: Branch | None = None, max_volume_ratio: float = 25.0, max_steps: int = 200,
                ds: float = 0.05, options: dict | None = None, progress=None) -> FoldCurve:
    """Trace the pressure limit point of a gas path as ``parameter`` varies.

    ``parameter`` is ``delta``, ``M`` or a flat parameter of the case's material
    (:func:`~wrinkle_casadi.parametric.case_parameters`).

    The start is the first located ``limit`` (``maximum`` or ``minimum``) of ``path``, or of
    a pressure path of ``membrane`` traced up to ``max_volume_ratio``. The curve goes
    towards ``to`` (or increasing, unless ``increasing`` is false) and ends at the first of:
    the parameter reaching ``to`` (``reached target``, the last point exactly there),
    the parameter leaving ``bounds`` (default its range) or the case becoming invalid
    (:func:`~wrinkle_casadi.parametric.allowed`), or the volume ratio exceeding
    ``max_volume_ratio`` (``bound``), ``max_steps``, or the continuation's own ends
    (``step too small``, ``non-finite residual``, ``interrupted``). Turning points of the
    parameter along the curve are cusps: they are located, and the kind of the limit point
    (``maximum`` where the curvature ``p''`` is negative) flips there. At each value of
    ``samples`` the fold is solved exactly wherever the curve crosses it (twice near a
    cusp); ``curve.samples`` lists them in the order of the curve.
    """
    require_membrane(membrane, "follow_fold")
    case = membrane.case
    names = case_parameters(case)
    if parameter not in names:
        raise InputError(f"case parameter must be one of {', '.join(names)}, got {parameter!r}")
    if limit not in KINDS:
        raise InputError(f"limit must be one of {', '.join(KINDS)}, got {limit!r}")
    began = time.perf_counter()
    fold = FoldSystem(membrane)
    if path is None:
        path = follow(membrane, FOLD_CONTROL, max_volume_ratio=max_volume_ratio)
    elif path.control != FOLD_CONTROL or path.case != membrane.case.to_dict():
        raise InputError("path must be a pressure path of the same case")
    found = [lp for lp in path.limit_points if lp["kind"] == limit and lp.get("located", True)]
    if not found:
        raise ConvergenceError(f"the pressure path has no located {limit} up to V/Vpre = "
                               f"{float(path.arrays['volume_ratio'][-1]):.4g} ({path.termination})")
    index = names.index(parameter)
    u0, params0 = fold_start(fold, path, found[0])
    start_value = float(params0[index])
    low, high = parameter_range(case, parameter) if bounds is None else bounds
    if not low <= start_value <= high:
        raise InputError(f"bounds [{low:g}, {high:g}] must contain the start value {start_value:g} of {parameter}")
    if to is not None:
        if to == start_value:
            raise InputError(f"to must differ from the start value {start_value:g} of {parameter}")
        check_target(case, parameter, to, low, high, flag="to")
        increasing = to > start_value
    elif increasing is None:
        increasing = True
    base, direction = params0.copy(), np.zeros_like(params0)
    base[index], direction[index] = 0.0, 1.0
    system = fold.system
    refined = solve_fixed(system, u0, base + start_value * direction)
    if refined is None:
        raise ConvergenceError(f"the extended system did not converge at the {limit} p = {u0[fold.n]:.6g}")
    u0 = refined
    weights = arclength_weights(u0.size)
    sampled: list[tuple[float, dict]] = []
    wanted = sorted(float(v) for v in samples)

    def exact(guess: np.ndarray, value: float) -> tuple[np.ndarray | None, np.ndarray]:
        params = base + value * direction
        return solve_fixed(system, guess, params), params

    def sample(solved: np.ndarray | None, value: float) -> dict:
        entry: dict = {parameter: value, "converged": solved is not None}
        if solved is not None:
            q = fold.point(solved, base + value * direction)
            entry.update(kind=q["kind"], pressure=q["pressure"], volume_ratio=q["volume_ratio"],
                         curvature=q["curvature"])
        return entry

    view: dict = {}

    def points_now() -> list[PathPoint]:
        return view["path"].points

    def crossings(k: int) -> None:
        """Samples crossed by the step from point ``k`` to ``k + 1``.

        The curve is the polynomial in the arclength through points ``k - 2 .. k + 1`` (as
        the predictor's); the crossings are the roots of its parameter in ``(s_k, s_k+1]``,
        and the states there are the guesses of the exact solves.
        """
        near = points_now()[max(0, k - 2) : k + 2]
        arcs = np.array([p.s for p in near])
        stack = np.array([p.u for p in near])

        def at(s: float) -> np.ndarray:
            weights = [np.prod([(s - arcs[j]) / (arcs[i] - arcs[j]) for j in range(arcs.size) if j != i])
                       for i in range(arcs.size)]
            return np.asarray(weights) @ stack

        grid = np.linspace(arcs[-2], arcs[-1], 17)
        for value in wanted:
            g = [at(s)[-1] - value for s in grid]
            g[0], g[-1] = points_now()[k].load - value, points_now()[k + 1].load - value
            for i in range(grid.size - 1):
                if not (g[i] * g[i + 1] < 0 or (g[i + 1] == 0 and i + 1 < grid.size)):
                    continue
                lo, hi, g_lo = grid[i], grid[i + 1], g[i]
                for _ in range(60 if g[i + 1] else 0):  # bisection in the arclength
                    mid = 0.5 * (lo + hi)
                    g_mid = at(mid)[-1] - value
                    if np.sign(g_mid) == np.sign(g_lo):
                        lo, g_lo = mid, g_mid
                    else:
                        hi = mid
                    if hi - lo < 1e-12 * (1 + abs(hi)):
                        break
                entry = sample(exact(at(hi)[:-1], value)[0], value)
                sampled.append((k + (hi - arcs[-2]) / (arcs[-1] - arcs[-2]), entry))  # (position, entry)

    def turn_crossings(k: int, at: np.ndarray) -> None:
        """Samples crossed by the step ``k -> k + 1`` that turns at ``at``: once on each side.

        Near the turn the parameter is quadratic along the curve, so the guess is
        interpolated in the square root of its distance from the turn.
        """
        for side, sign in ((k, 1.0), (k + 1, -1.0)):
            a, turn = points_now()[side].load, float(at[-1])
            for value in wanted:
                inside = (value - a) * (turn - value) > 0 if side == k else (value - a) * (turn - value) >= 0
                if inside and value != turn:
                    ratio = np.sqrt((turn - value) / (turn - a))
                    entry = sample(exact((at + ratio * (points_now()[side].u - at))[:-1], value)[0], value)
                    sampled.append((side + sign * 0.5 * (1 - ratio), entry))

    def sampling(path: FollowedPath, point: PathPoint, record: dict) -> str | None:
        """Samples crossed by the last step; cusps (sign changes of ``p''``) are sampled once located."""
        view["path"] = path
        k = len(path.points) - 2
        if path.reached or np.sign(record["curvature"]) == np.sign(path.records[-2]["curvature"]):
            crossings(k)
        else:  # the curvature changes sign where the parameter turns
            turning.append(k)
        return None

    def volume_bound(path: FollowedPath, point: PathPoint, record: dict) -> str | None:
        return "bound" if record["volume_ratio"] >= max_volume_ratio else None

    turning: list[int] = []
    if start_value in wanted:
        sampled.append((0.0, sample(u0, start_value)))
    def inside(value: float) -> bool:
        return low <= value <= high and allowed(case, parameter, value)

    def fixed(guess: np.ndarray, value: float) -> tuple[np.ndarray, float] | None:
        solved = exact(guess, value)[0]
        return None if solved is None else (solved, 0.0)

    continuation = Continuation(system, parameter, base, direction, [PathPoint(np.append(u0, start_value), 0.0, 0, ds,
                                                                              0.0)],
                                record=lambda u: fold.point(u[:-1], base + u[-1] * direction), solve_fixed=fixed)
    followed = follow_path(continuation, to=to, increasing=increasing, inside=inside,
                           observers=(sampling, progress_observer(progress), volume_bound), ds=ds,
                           max_steps=max_steps, options=options)
    view["path"] = followed
    points, collected = followed.points, followed.records
    values = np.array([p.load for p in points])
    cusps = []
    for k, u, turn in turning_points(system, parameter, points, base, direction, weights):
        located = u is not None
        at = u if located else points[k].u
        q = fold.point(at[:-1], base + at[-1] * direction)
        cusps.append({parameter: float(at[-1]), "pressure": q["pressure"], "volume_ratio": q["volume_ratio"],
                      "curvature": q["curvature"], "turn": turn, "between": [k - 1, k + 1], "located": located})
        step = next((j for j in (k - 1, k) if j in turning), None)
        if located and step is not None:
            turning.remove(step)
            turn_crossings(step, u)
    for step in turning:  # a sign change of the curvature without a located turn
        crossings(step)
    sampled = [entry for _, entry in sorted(sampled, key=lambda item: item[0])]
    n = fold.n
    arrays = {"value": values, "arclength": np.array([p.s for p in points]),
              "iterations": np.array([p.iterations for p in points]), "step": np.array([p.ds for p in points]),
              "residual_norm": np.array([p.residual_norm for p in points]),
              "unknowns": np.array([p.u[:-1] for p in points])}
    for name in ("pressure", "volume_ratio", "max_radius", "curvature", "r", "z"):
        arrays[name] = np.array([q[name] for q in collected])
    arrays["kind"] = np.array([q["kind"] for q in collected])
    start = {parameter: start_value, "kind": limit, "pressure": float(u0[n]),
             "volume_ratio": collected[0]["volume_ratio"], "path_pressure": found[0]["pressure"]}
    return FoldCurve(case=membrane.case.to_dict(), parameter=parameter, termination=followed.termination,
                     message=followed.message, arrays=arrays, cusps=cusps, samples=sampled, start=start,
                     timing={"build_s": membrane.build_seconds, "fold_s": time.perf_counter() - began,
                             "steps": len(points) - 1,
                             "newton_iterations": int(sum(p.iterations for p in points))},
                     versions=versions())
