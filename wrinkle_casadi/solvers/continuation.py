r"""Arclength continuation of ``R(y, P(load)) = 0`` with a cubic extrapolation predictor.

The path is ``u(s) = (y(s), load(s))``.  Each step

1. predicts ``u_pred`` by extrapolating the last four converged points with a polynomial
   in the arclength (linear, then quadratic, for the first steps; the first step follows
   the tangent from ``J_y dy = -R_load``);
2. corrects on the hyperplane ``t . W (u - u_last) = ds`` with ``t`` the unit (weighted)
   direction from ``u_last`` to ``u_pred``: a CasADi rootfinder on the bordered system

       [ R(y, P(load))                 ]        [ J_y      R_load ]
       [ t . W (u - u_last) - ds       ]  with  [ (W t)^T         ]  as its exact Jacobian,

   built once; a path step calls it one full Newton step at a time (at most 6), stops a
   diverging iteration, and halves a step back from where the residual is not finite
   (:func:`newton_steps`);
3. checks the residual itself, adapts ``ds`` to the corrector's effort (target 4
   iterations; factor between 0.5 and 2) and halves it on failure down to ``ds_min``;
   a NaN or infinity in the residual or Jacobian that the halving cannot avoid ends the
   path at once (``non-finite residual``), keeping every converged point.

The weights ``W`` are ``1/n`` on the ``n`` unknowns and ``1/load_scale^2`` on the load,
so the arclength does not grow with the mesh or with the units of the load.  ``P(load) = base + load * direction`` is affine; everything
in it is a parameter of the bordered system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..discretisation.buffered import BufferedCall
from ..discretisation.problem import Problem
from ..errors import ConvergenceError
from .inertia import negative_eigenvalues as count_inertia
from .newton import accepted_residual, control_name, newton_rootfinder, solve_tolerance, solver_cache
from .options import ContinuationOptions

# max_iter 6: a corrector needing more is on a step too long, and halving the step is
# cheaper than more iterations (AUTO's default is 5).  No line search: from the
# predictor full Newton steps converge, and where they do not, backtracking only spends
# residual evaluations (up to eight an iteration at N = 1600) before the step is halved;
# CasADi's line search also cannot see NaN (its norm skips them), see newton_steps
CONTINUATION_DEFAULTS = ContinuationOptions()
SEARCH_MAX_ITER = 20  # corrector iterations of a point on a chord (limit, bifurcation and event searches)


class ResidualSystem:
    """Any residual ``R(y, parameters)`` (a CasADi Function) as a continuation system.

    The continuation needs only ``residual_function``, ``jacobian_function`` (exact,
    sparse; ``casadi.jacobian`` unless given), ``load_derivative_function`` and
    ``tangent_system_function`` (built from them) and ``parameter_size``; a
    :class:`~wrinkle_casadi.discretisation.problem.Problem` provides the same.

    >>> import casadi as ca
    >>> y, p = ca.MX.sym("y", 1), ca.MX.sym("p", 1)
    >>> system = ResidualSystem(ca.Function("fold", [y, p], [y**2 + p - 1]))
    >>> system.size, system.parameter_size
    (1, 1)
    """

    def __init__(self, residual: ca.Function, jacobian: ca.Function | None = None, residual_floor: float = 0.0):
        if residual.n_in() != 2 or residual.n_out() != 1:
            raise ValueError("residual must be a Function (y, parameters) -> residual")
        self.size = residual.size1_in(0)
        self.parameter_size = residual.size1_in(1)
        if jacobian is None:
            y = ca.MX.sym("y", self.size)
            params = ca.MX.sym("parameters", self.parameter_size)
            r = residual(y, params)
            jacobian = ca.Function("jacobian", [y, params], [ca.jacobian(r, y), r])
        self._residual, self._jacobian = residual, jacobian
        params = ca.MX.sym("parameters", self.parameter_size)
        direction = ca.MX.sym("direction", self.parameter_size)
        y = ca.MX.sym("y", self.size)
        self._load_derivative = ca.Function("load_derivative", [y, params, direction],
                                            [ca.jtimes(residual(y, params), params, direction)])
        j, r = jacobian(y, params)
        self._tangent_system = ca.Function("tangent_system", [y, params, direction],
                                           [j, r, self._load_derivative(y, params, direction)])
        # rounding floor of the residual (see Problem.residual_floor): raises the default tolerance
        self.residual_floor = float(residual_floor)

    def residual_function(self, control: str | None = None) -> ca.Function:
        return self._residual

    def jacobian_function(self, control: str | None = None) -> ca.Function:
        return self._jacobian

    def load_derivative_function(self, control: str | None = None) -> ca.Function:
        return self._load_derivative

    def tangent_system_function(self, control: str | None = None) -> ca.Function:
        """``(y, parameters, direction) -> (J, R, dR/dload)``, as for a Problem."""
        return self._tangent_system


@dataclass
class Corrector:
    """The bordered Newton corrector of one (problem, control, load direction)."""

    solver: ca.Function
    residual: ca.Function  # (u, data) -> G
    jacobian: ca.Function  # (u, data) -> (dG/du, G), the rootfinder's own Jacobian function
    size: int
    parameter_size: int
    radius_indices: np.ndarray | None = None  # unknowns that must stay positive
    tolerance: float = 0.0  # where the rootfinder stops: no answer is accepted below it
    max_iter: int = 0  # Newton steps of a stepwise corrector (0: the rootfinder iterates alone)

    def __post_init__(self) -> None:  # the loop's calls, without NumPy <-> DM conversions
        self.solve_call = BufferedCall(self.solver)
        self.residual_call = BufferedCall(self.residual)

    def data(self, base: np.ndarray, direction: np.ndarray, anchor: np.ndarray, tangent: np.ndarray,
             weights: np.ndarray, ds: float) -> np.ndarray:
        return np.concatenate([base, direction, anchor, tangent, weights, [ds]])


def build_corrector(problem: Problem | ResidualSystem, control, options: ContinuationOptions | dict | None = None
                    ) -> Corrector:
    """The cached bordered-system rootfinder of ``control`` (built once per problem)."""
    opts = ContinuationOptions.of(options)
    tolerance = solve_tolerance(opts, problem)
    key = ("corrector", control_name(control), tolerance, opts.max_iter, opts.linear_solver, opts.line_search)
    cache = solver_cache(problem)
    if key in cache:
        return cache[key]
    symbolic = getattr(problem, "symbolic_functions", None)
    compiled = bool(getattr(problem, "compiled", False)) and symbolic is not None
    if compiled:  # build the bordered system from the symbolic kernels, then compile it whole
        residual = symbolic(control)[0]
    else:
        residual = problem.residual_function(control)
    n = residual.size1_in(0)
    m = problem.parameter_size
    u = ca.MX.sym("u", n + 1)
    data = ca.MX.sym("data", 2 * m + 3 * (n + 1) + 1)
    base, direction = data[:m], data[m : 2 * m]
    offset = 2 * m
    anchor = data[offset : offset + n + 1]
    tangent = data[offset + n + 1 : offset + 2 * (n + 1)]
    weights = data[offset + 2 * (n + 1) : offset + 3 * (n + 1)]
    ds = data[-1]
    y, load = u[:n], u[n]
    params = base + load * direction
    # each piece from its own function, so that the residual alone stays cheap
    arc = ca.dot(weights * tangent, u - anchor) - ds
    g = ca.vertcat(residual(y, params), arc)  # the residual alone (line search): gradient kernel only
    # J_y, R and R_load from one pass of the Hessian kernel
    j_y, r_y, r_load = problem.tangent_system_function(control)(y, params, direction)
    j = ca.vertcat(ca.horzcat(j_y, r_load), (weights * tangent).T)
    tag = control_name(control).replace("-", "_")
    g_fun = ca.Function(f"bordered_residual_{tag}", [u, data], [g], ["u", "data"], ["residual"])
    j_fun = ca.Function(f"bordered_jacobian_{tag}", [u, data], [j, ca.vertcat(r_y, arc)], ["u", "data"],
                        ["jacobian", "residual"])
    if compiled:
        from ..discretisation.compiled import compiled as compile_functions

        loaded = compile_functions([g_fun, j_fun])
        g_fun, j_fun = loaded[g_fun.name()], loaded[j_fun.name()]
    # without the line search the rootfinder takes one Newton step a call, so that the loop
    # can stop an iteration that diverges (see newton_steps); with it, it iterates alone
    stepwise = not opts.line_search
    solver = newton_rootfinder(f"corrector_{tag}", g_fun, j_fun, tolerance=tolerance,
                               max_iter=1 if stepwise else opts.max_iter, linear_solver=opts.linear_solver,
                               line_search=opts.line_search)
    corrector = Corrector(solver, g_fun, j_fun, n, m, getattr(problem, "radius_indices", None), tolerance,
                          opts.max_iter if stepwise else 0)
    cache[key] = corrector
    return corrector


def extrapolate(arclengths: list[float], points: list[np.ndarray], s: float) -> np.ndarray:
    """Lagrange extrapolation through the last (at most four) points, at arclength ``s``."""
    k = min(4, len(points))
    ss = arclengths[-k:]
    us = points[-k:]
    out = np.zeros_like(us[-1])
    for i in range(k):
        weight = 1.0
        for j in range(k):
            if j != i:
                weight *= (s - ss[j]) / (ss[i] - ss[j])
        out = out + weight * us[i]
    return out


def arclength_weights(n: int, load_scale: float = 1.0) -> np.ndarray:
    """Weights of the arclength metric: ``1/n`` per unknown, ``1/load_scale^2`` on the load."""
    return np.concatenate([np.full(n, 1.0 / n), [1.0 / load_scale**2]])


def weighted_norm(v: np.ndarray, weights: np.ndarray) -> float:
    return math.sqrt(float(np.dot(weights * v, v)))


def tangent_load_rate(corrector: Corrector, u: np.ndarray, data: np.ndarray) -> float:
    """``d load / d sigma`` at ``u``: the load component of ``J_b^-1 e_last``.

    ``sigma`` is the distance along the hyperplane normal in ``data``; the rate changes
    sign at a limit point of the load.
    """
    j = corrector.jacobian(u, data)[0]
    rhs = np.zeros(corrector.size + 1)
    rhs[-1] = 1.0
    v = np.asarray(ca.solve(j, ca.DM(rhs), "csparse")).ravel()
    return float(v[-1])


@dataclass
class PathPoint:
    """One converged point of a path: ``u = (y, load)``, its arclength and effort."""

    u: np.ndarray
    s: float
    iterations: int
    ds: float
    residual_norm: float

    @property
    def load(self) -> float:
        return float(self.u[-1])


@dataclass
class Trace:
    """Raw output of :func:`trace`: the points and why the path ended."""

    points: list[PathPoint]
    termination: str
    message: str = ""


def solve_on_hyperplane(corrector: Corrector, guess: np.ndarray, data: np.ndarray
                        ) -> tuple[np.ndarray | None, int, float]:
    """One corrector solve; ``(u, iterations, residual norm)`` or ``(None, ...)`` on failure.

    The residual must be at most the corrector's tolerance (the one its rootfinder stops
    at: the user's, or the default raised above the rounding floor of a fine mesh).  A
    failed step has a finite norm (the caller halves it); a NaN norm means no finite
    residual was found.
    """
    residual = None
    try:
        if corrector.max_iter:
            u, iterations, residual = newton_steps(corrector, guess, data)
        else:
            solve = corrector.solve_call
            u = solve(guess, data)[0].copy()
            iterations = int(solve.stats().get("iter_count", 0))
            if solve.return_code != 0:
                u = None
    except RuntimeError:
        return None, 0, float("nan")
    failed, iterations = iterations < 0, abs(iterations)
    if u is None or not np.all(np.isfinite(u)):
        return None, iterations, float("nan")
    if residual is None:
        residual = corrector.residual_call(u, data)[0]
    if not np.all(np.isfinite(residual)):
        return None, iterations, float("nan")
    norm = float(np.max(np.abs(residual)))
    if failed:  # diverging, or a singular Jacobian: a step to be halved
        return None, iterations, norm
    if norm <= corrector.tolerance and corrector.radius_indices is not None \
            and not np.all(u[corrector.radius_indices] > 0):
        return None, iterations, norm  # crossed the axis: not a membrane, cut the step
    return (u if norm <= corrector.tolerance else None), iterations, norm


CONTRACTION = 1.0  # a Newton step longer than this times the one before ends the iteration
NAN_HALVINGS = 8  # halvings of a Newton step back from where the residual is not finite


def newton_steps(corrector: Corrector, guess: np.ndarray, data: np.ndarray
                 ) -> tuple[np.ndarray | None, int, np.ndarray | None]:
    """Newton on the hyperplane, one step of the CasADi rootfinder a call.

    Each call evaluates the bordered Jacobian and residual at ``u`` and, unless the
    residual is within the tolerance, takes one Newton step.  Returns
    ``(u, iterations, residual)``, the residual at ``u`` where it was evaluated here (at
    convergence), else ``None``:

    * ``(u, iterations, ...)``: converged at ``u``, or the last iterate after
      ``max_iter`` steps (the caller judges it by its residual); ``iterations`` counts the
      Jacobian evaluations, as the rootfinder counts its iterations;
    * ``(None, iterations, None)``: no finite residual could be kept;
    * ``(u, -iterations, None)``: a failed step, to be halved: the Jacobian at ``u`` is
      singular, or the iteration diverges, ``u`` the iterate before the step that grew.  A
      step longer than ``CONTRACTION`` times the one before ends the iteration (the
      monotonicity test of Deuflhard's Newton methods, on the step lengths).  Without
      it a diverging Newton at ``N = 6400`` reached residuals of ``1e19`` by its sixth
      step, where the LU's pivoting filled in and one call took 3.7 s.

    A step that lands where the residual is not finite (a stretch through zero) is
    halved back towards the iterate it came from, up to ``NAN_HALVINGS`` times.  This is
    done here because CasADi's own convergence test and line search take the infinity
    norm without NaN entries: at a point where the residual is NaN the rootfinder
    reports success.
    """
    solve, residual = corrector.solve_call, corrector.residual_call
    u = np.array(guess, dtype=float)
    before: np.ndarray | None = None  # the iterate u came from
    previous = math.inf
    for step in range(corrector.max_iter):
        try:
            new = solve(u, data)[0]
            converged = bool(solve.stats().get("success", False))
        except RuntimeError:  # CSparse refuses a singular matrix
            new, converged = np.full_like(u, np.nan), False
        # a finite step means a finite residual and Jacobian at u (a NaN would reach the
        # step through the solve), so only a success or a non-finite step needs a look
        if not converged and np.all(np.isfinite(new)):
            length = float(np.max(np.abs(new - u)))
            if length > CONTRACTION * previous:
                return u, -(step + 1), None
            previous, before, u = length, u, new.copy()
            continue
        at_u = residual(u, data)[0]
        if np.all(np.isfinite(at_u)):
            if converged:  # no step was taken
                return new.copy(), step + 1, at_u.copy()
            # a singular bordered Jacobian at a finite residual (a bifurcation point on the
            # hyperplane): a failed step like a diverging one, to be halved
            return u, -(step + 1), None
        if before is None:  # the guess itself has a non-finite residual
            return None, step + 1, None
        for _ in range(NAN_HALVINGS):
            u = before + 0.5 * (u - before)
            if np.all(np.isfinite(residual(u, data)[0])):
                break
        else:
            return None, step + 1, None
        previous = float(np.max(np.abs(u - before)))
    return u, corrector.max_iter + 1, None


def first_tangent(problem: Problem | ResidualSystem, control: str, u: np.ndarray, base: np.ndarray, direction: np.ndarray,
                  weights: np.ndarray, sign: float) -> np.ndarray:
    """Unit tangent at a converged point: ``J_y dy = -R_load``, ``d load = sign``."""
    n = u.size - 1
    y, load = u[:n], u[n]
    params = base + load * direction
    j, _, r_load = problem.tangent_system_function(control)(y, params, direction)
    r_load = np.asarray(r_load).ravel()
    try:
        dy = np.asarray(ca.solve(j, ca.DM(-r_load), "csparse")).ravel()
    except RuntimeError as exc:
        raise ConvergenceError("the path cannot start: the Jacobian is singular at the start point") from exc
    t = np.concatenate([dy, [1.0]]) * sign
    return t / weighted_norm(t, weights)


def trace(problem: Problem | ResidualSystem, control: str, start: np.ndarray, start_load: float, base: np.ndarray,
          direction: np.ndarray, *, ds: float = 0.05, ds_min: float = 1e-7, ds_max: float = 1.0,
          max_steps: int = 200, increasing: bool = True, options: dict | None = None,
          history: list[PathPoint] | None = None, monitor=None, load_scale: float = 1.0, step_cap=None) -> Trace:
    """Follow the path from a converged ``start`` (unknowns) at ``start_load``.

    ``monitor(point)`` is called at each accepted point and may return a termination
    reason (a string) to stop.  ``step_cap(point)``, called after it, may return an upper
    bound on the next step length (or ``None``).  ``history`` (earlier points, oldest first, ending with the
    start) lets a restarted path use the same predictor as the original.
    A ``KeyboardInterrupt`` ends the path with reason ``interrupted``, keeping all points.
    """
    opts = ContinuationOptions.of(options)
    if hasattr(problem, "check_direction"):
        problem.check_direction(direction)
    corrector = build_corrector(problem, control, opts)  # the user's options: a given tolerance is kept
    n = corrector.size
    weights = arclength_weights(n, load_scale)
    u0 = np.concatenate([np.asarray(start, dtype=float), [start_load]])
    points = list(history) if history else [PathPoint(u0, 0.0, 0, ds, 0.0)]
    sign = 1.0 if increasing else -1.0
    termination, message = "max steps", ""
    steps = 0
    try:
        while steps < max_steps:
            last = points[-1]
            if len(points) == 1:
                t = first_tangent(problem, control, last.u, base, direction, weights, sign)
                u_pred = last.u + ds * t
            else:
                with np.errstate(all="ignore"):
                    u_pred = extrapolate([p.s for p in points], [p.u for p in points], last.s + ds)
                step = u_pred - last.u
                length = weighted_norm(step, weights)
                if np.isfinite(length) and length > 0:
                    t = step / length
                else:  # degenerate history (repeated arclengths): restart from the tangent
                    t = first_tangent(problem, control, last.u, base, direction, weights, sign)
                    u_pred = last.u + ds * t
            data = corrector.data(base, direction, last.u, t, weights, ds)
            u, iterations, norm = solve_on_hyperplane(corrector, u_pred, data)
            if u is None:
                if not np.isfinite(norm):  # caught at once: a NaN is never a trial to retry
                    termination = "non-finite residual"
                    message = f"NaN or infinity in the residual or Jacobian near load {u_pred[-1]:.6g}"
                    break
                ds *= 0.5
                if ds < ds_min:
                    termination = "step too small"
                    message = f"corrector failed (residual {norm:.2e}) with ds below {ds_min:g}"
                    break
                continue
            true_ds = weighted_norm(u - last.u, weights)
            point = PathPoint(u, last.s + true_ds, iterations, ds, norm)
            points.append(point)
            steps += 1
            reason = monitor(point) if monitor else None
            if reason:
                termination = reason
                break
            factor = min(2.0, max(0.5, opts.target_iterations / max(iterations, 1)))
            ds = min(ds_max, ds * factor)
            cap = step_cap(point) if step_cap else None
            if cap is not None:
                ds = max(min(ds, cap), ds_min)
    except KeyboardInterrupt:
        termination, message = "interrupted", "interrupted by the user"
    return Trace(points, termination, message)


def next_step(point: PathPoint, options: ContinuationOptions | dict | None = None, ds_max: float = 1.0) -> float:
    """The step length the path takes after ``point`` (used to restart a path)."""
    opts = ContinuationOptions.of(options)
    factor = min(2.0, max(0.5, opts.target_iterations / max(point.iterations, 1)))
    return min(ds_max, point.ds * factor)


def negative_count(problem: Problem | ResidualSystem, control: str, u: np.ndarray, base: np.ndarray,
                   direction: np.ndarray) -> int:
    """Negative eigenvalues of the (symmetric) Jacobian ``J_y`` at ``u``."""
    return count_inertia(problem.jacobian_function(control)(u[:-1], base + u[-1] * direction)[0])


class ChordSearch:
    """Points on the hyperplane through ``a`` normal to the chord ``a -> b`` (for locating)."""

    def __init__(self, problem, control: str, a: PathPoint, b: PathPoint, base: np.ndarray, direction: np.ndarray,
                 weights: np.ndarray, tolerance: float | None = None):
        # its guesses lie on a chord (across a fold, far from the curve): more iterations
        # than a path step, which halves its step instead, and the line search (without
        # it the limit of the delta = 1 tube, a slack corner, was not located)
        # the path's own tolerance (None: the default) is kept as given
        options = ContinuationOptions(max_iter=SEARCH_MAX_ITER, line_search=True, tolerance=tolerance)
        self.corrector = build_corrector(problem, control, options)
        self.a, self.base, self.direction, self.weights = a, base, direction, weights
        chord = b.u - a.u
        self.length = weighted_norm(chord, weights)
        self.t = chord / self.length
        self.last = a.u

    def point(self, sigma: float) -> tuple[np.ndarray | None, np.ndarray]:
        data = self.corrector.data(self.base, self.direction, self.a.u, self.t, self.weights, sigma)
        guess = self.last + (sigma - weighted_norm(self.last - self.a.u, self.weights)) * self.t
        u, _, _ = solve_on_hyperplane(self.corrector, guess, data)
        if u is None:  # second try from the straight chord
            u, _, _ = solve_on_hyperplane(self.corrector, self.a.u + sigma * self.t, data)
        if u is not None:
            self.last = u
        return u, data


def locate_limit(search: ChordSearch) -> np.ndarray | None:
    """The limit point between ``a`` and ``b``: zero of ``d load / d sigma`` (Illinois)."""
    def rate(sigma: float) -> tuple[float, np.ndarray] | None:
        u, data = search.point(sigma)
        return None if u is None else (tangent_load_rate(search.corrector, u, data), u)

    length = search.length
    s_lo, s_hi = 1e-9 * length, length
    lo, hi = rate(s_lo), rate(s_hi)
    if lo is None or hi is None or np.sign(lo[0]) == np.sign(hi[0]):
        return None
    (f_lo, best), (f_hi, _) = lo, hi
    for _ in range(60):
        s = s_hi - f_hi * (s_hi - s_lo) / (f_hi - f_lo)
        got = rate(s)
        if got is None:
            return None
        f, best = got
        if f == 0:
            break
        if np.sign(f) == np.sign(f_hi):
            s_hi, f_hi = s, f
            f_lo *= 0.5
        else:
            s_lo, f_lo = s, f
            f_hi *= 0.5
        if abs(s_hi - s_lo) < 1e-7 * length:
            break
    return best


def locate_change(search: ChordSearch, key, load_tolerance: float = 1e-8, max_bisections: int = 60
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """Bisect along the chord for the change of ``key(u)`` between ``a`` and ``b``.

    Returns the bracketing states ``(before, after)``, whose loads differ by at most
    ``load_tolerance * (1 + |load|)``.
    """
    lo_u, hi_u = search.a.u, None
    s_lo, s_hi = 0.0, search.length
    hi_u, _ = search.point(s_hi)
    if hi_u is None:
        return None
    k_lo = key(lo_u)
    if key(hi_u) == k_lo:
        return None
    for _ in range(max_bisections):
        if abs(hi_u[-1] - lo_u[-1]) <= load_tolerance * (1 + abs(hi_u[-1])) and s_hi - s_lo < 1e-6 * search.length:
            break
        s = 0.5 * (s_lo + s_hi)
        u, _ = search.point(s)
        if u is None:
            return None
        if key(u) == k_lo:
            s_lo, lo_u = s, u
        else:
            s_hi, hi_u = s, u
    return lo_u, hi_u


def solve_at(system: Problem | ResidualSystem, control: str, guess: np.ndarray, parameters: np.ndarray,
             tolerance: float = 1e-10) -> np.ndarray | None:
    """Newton at fixed parameters from ``guess`` (cached rootfinder); ``None`` if it fails."""
    tolerance = accepted_residual(tolerance, system)
    key = ("fixed-parameter newton", control_name(control), tolerance)
    cache = solver_cache(system)
    if key not in cache:
        cache[key] = newton_rootfinder(
            f"newton_fixed_{control_name(control).replace('-', '_')}", system.residual_function(control),
            system.jacobian_function(control), tolerance=tolerance, max_iter=30)
    try:
        y = np.asarray(cache[key](guess, parameters)).ravel()
    except RuntimeError:
        return None
    r = np.asarray(system.residual_function(control)(y, parameters)).ravel()
    return y if np.all(np.isfinite(r)) and np.max(np.abs(r)) <= tolerance else None
