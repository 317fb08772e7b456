"""The bordered Newton corrector of arclength continuation, and the systems it corrects."""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...discretisation.buffered import BufferedCall
from ...discretisation.problem import Problem
from ...errors import ConvergenceError
from ..inertia import negative_eigenvalues as count_inertia
from ..interrupts import interruptible
from ..newton import control_name, newton_rootfinder, solve_tolerance, solver_cache
from ..options import ContinuationOptions
from .banded import bordered_step
from .steps import weighted_norm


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
    step: ca.Function | None = None  # the compiled banded Newton step (banded.bordered_step), if any

    def __post_init__(self) -> None:  # the loop's calls, without NumPy <-> DM conversions
        self.solve_call = BufferedCall(self.solver)
        self.residual_call = BufferedCall(self.residual)
        self.step_call = BufferedCall(self.step) if self.step is not None else None
        self.crossed_axis = False  # whether the last solve's answer met the tolerance but crossed the axis

    def data(self, base: np.ndarray, direction: np.ndarray, anchor: np.ndarray, tangent: np.ndarray,
             weights: np.ndarray, ds: float) -> np.ndarray:
        return np.concatenate([base, direction, anchor, tangent, weights, [ds]])


def bordered_functions(problem: Problem | ResidualSystem, control, banded: bool = True) -> tuple:
    """``(residual, jacobian, step)`` of the bordered system of ``control``, built once per problem.

    ``residual(u, data) -> G``, ``jacobian(u, data) -> (dG/du, G)`` and, for a compiled
    problem with ``banded``, the banded Newton step (:func:`~.banded.bordered_step`),
    else ``None``.  A compiled problem compiles the three into one library; every
    corrector of the control (the path's and the chord searches') shares them.
    """
    key = ("bordered functions", control_name(control), banded)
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
    step = None
    if compiled:
        step = bordered_step(problem, control, f"bordered_step_{tag}") if banded else None
        loaded = problem.compile([g_fun, j_fun] + ([step] if step is not None else []))
        if loaded is not None:
            g_fun, j_fun = loaded[g_fun.name()], loaded[j_fun.name()]
            step = loaded[step.name()] if step is not None else None
        else:  # interpreted: the fold of the band elimination is no faster than the sparse LU
            step = None
    cache[key] = g_fun, j_fun, step
    return cache[key]


def build_corrector(problem: Problem | ResidualSystem, control, options: ContinuationOptions | dict | None = None
                    ) -> Corrector:
    """The cached bordered-system rootfinder of ``control`` (built once per problem)."""
    opts = ContinuationOptions.of(options)
    tolerance = solve_tolerance(opts, problem)
    key = ("corrector", control_name(control), tolerance, opts.max_iter, opts.linear_solver, opts.line_search,
           opts.banded)
    cache = solver_cache(problem)
    if key in cache:
        return cache[key]
    # without the line search the rootfinder takes one Newton step a call, so that the loop
    # can stop an iteration that diverges (see newton_steps); with it, it iterates alone
    stepwise = not opts.line_search
    g_fun, j_fun, step = bordered_functions(problem, control, opts.banded)
    tag = control_name(control).replace("-", "_")
    solver = newton_rootfinder(f"corrector_{tag}", g_fun, j_fun, tolerance=tolerance,
                               max_iter=1 if stepwise else opts.max_iter, linear_solver=opts.linear_solver,
                               line_search=opts.line_search)
    corrector = Corrector(solver, g_fun, j_fun, g_fun.size1_in(0) - 1, problem.parameter_size,
                          getattr(problem, "radius_indices", None), tolerance, opts.max_iter if stepwise else 0,
                          step if stepwise else None)
    cache[key] = corrector
    return corrector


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


def solve_on_hyperplane(corrector: Corrector, guess: np.ndarray, data: np.ndarray
                        ) -> tuple[np.ndarray | None, int, float]:
    """One corrector solve; ``(u, iterations, residual norm)`` or ``(None, ...)`` on failure.

    The residual must be at most the corrector's tolerance (the one its rootfinder stops
    at: the user's, or the default raised above the rounding floor of a fine mesh).  A
    failed step has a finite norm (the caller halves it); a NaN norm means no finite
    residual was found.  An answer within the tolerance whose meridian reaches or crosses
    the axis is a failure too, and sets ``corrector.crossed_axis``.
    """
    residual = None
    corrector.crossed_axis = False
    fast = banded_steps(corrector, guess, data) if corrector.step_call is not None else None
    try:
        if fast is not None:  # converged by the banded step: judged below like any answer
            u, iterations, residual = fast
        elif corrector.max_iter:
            with interruptible():
                u, iterations, residual = newton_steps(corrector, guess, data)
        else:
            solve = corrector.solve_call
            with interruptible():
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
        corrector.crossed_axis = True
        return None, iterations, norm  # crossed the axis: not a membrane, cut the step
    return (u if norm <= corrector.tolerance else None), iterations, norm


CONTRACTION = 1.0  # a Newton step longer than this times the one before ends the iteration
NAN_HALVINGS = 8  # halvings of a Newton step back from where the residual is not finite


def banded_steps(corrector: Corrector, guess: np.ndarray, data: np.ndarray
                 ) -> tuple[np.ndarray, int, np.ndarray] | None:
    """Newton on the hyperplane by the compiled banded step; ``None`` where it does not converge.

    The fast path of :func:`solve_on_hyperplane`: each call of ``corrector.step`` takes
    a Newton step and returns the residual at the new iterate, judged here in NumPy.
    Returns ``(u, iterations, residual)`` at convergence (``iterations`` counts the
    residual tests, as :func:`newton_steps` counts the rootfinder's Jacobian
    evaluations, so the step control is the same on both paths).  Anything else (a
    non-finite residual or step, a step longer than ``CONTRACTION`` times the one
    before, ``max_iter`` steps) returns ``None``, and the caller solves again with the
    sparse LU of the whole bordered matrix, which pivots and says why a step fails.
    """
    step, tolerance = corrector.step_call, corrector.tolerance
    u = np.array(guess, dtype=float)
    g = corrector.residual_call(u, data)[0]
    previous = math.inf
    for k in range(corrector.max_iter + 1):
        if not np.all(np.isfinite(g)):
            return None
        if float(np.max(np.abs(g))) <= tolerance:
            return u, k + 1, g.copy()
        if k == corrector.max_iter:
            break
        new, g = step(u, data)
        if not np.all(np.isfinite(new)):
            return None
        length = float(np.max(np.abs(new - u)))
        if length > CONTRACTION * previous:
            return None
        previous = length
        u[:] = new
    return None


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


def negative_count(problem: Problem | ResidualSystem, control: str, u: np.ndarray, base: np.ndarray,
                   direction: np.ndarray) -> int:
    """Negative eigenvalues of the (symmetric) Jacobian ``J_y`` at ``u``."""
    return count_inertia(problem.jacobian_function(control)(u[:-1], base + u[-1] * direction)[0])


PIVOT_CANDIDATES = 9  # indices, spread over the unknowns, whose pivots pivot_switch tries


def pivot_switch(problem: Problem | ResidualSystem, control: str, base: np.ndarray, direction: np.ndarray):
    """A continuous test function of a bifurcation, for ``locate_change`` on the sign of ``det J_y``.

    For an index ``p``, ``g_p = 1 / (J_y^-1)_pp = det J_y / det J_y^(p)`` (``J_y^(p)``:
    without row and column ``p``), the last pivot of an ``L D L^T`` that eliminates ``p``
    last.  It vanishes where ``det J_y`` does and is smooth where the state of every
    element is kept (it has poles where ``det J_y^(p)`` vanishes).  Given the two ends of a
    bracket, returns ``g_p`` (negative at the first end) for the first of
    ``PIVOT_CANDIDATES`` indices whose ``g_p`` changes sign between them, or ``None``.
    """
    jacobian = problem.jacobian_function(control)

    def pivots(u: np.ndarray, index: np.ndarray) -> np.ndarray:
        """``g_p`` at ``u``: 0 where ``J_y`` is singular to rounding, NaN where it is not finite."""
        j = jacobian(u[:-1], base + u[-1] * direction)[0]
        if not np.all(np.isfinite(np.array(j.nonzeros()))):
            return np.full(index.size, np.nan)
        e = np.zeros((j.size1(), index.size))
        e[index, np.arange(index.size)] = 1.0
        try:
            x = np.asarray(ca.solve(j, ca.DM(e), "csparse"))[index, np.arange(index.size)]
        except RuntimeError:
            return np.zeros(index.size)
        with np.errstate(all="ignore"):
            return np.where(np.isfinite(x), 1.0 / x, 0.0)

    def indicator(u_a: np.ndarray, u_b: np.ndarray):
        n = u_a.size - 1
        index = np.unique(np.linspace(0, n - 1, PIVOT_CANDIDATES).astype(int))
        g_a, g_b = pivots(u_a, index), pivots(u_b, index)
        changes = np.flatnonzero(np.isfinite(g_a) & np.isfinite(g_b) & (np.sign(g_a) * np.sign(g_b) < 0))
        if changes.size == 0:
            return None
        p = index[changes[:1]]
        orientation = -float(np.sign(g_a[changes[0]]))
        return lambda u: orientation * float(pivots(u, p)[0])
    return indicator
