"""Newton solves of the equilibrium equations with a CasADi ``rootfinder``.

The rootfinder is built once per (problem, control, options) and called with the
parameter vector, so nothing is rebuilt between load steps.  Its Jacobian is the exact
sparse Hessian of :meth:`Problem.jacobian_function`; the linear systems are solved by
CSparse.  The rootfinder may report success on a tiny step without a small residual, so
every solve is judged by the residual norm computed here.
"""

from __future__ import annotations

import logging
import math
import time
import weakref
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from ..discretisation.problem import Problem
from ..errors import ConvergenceError, InputError
from .interrupts import interruptible
from .options import NewtonOptions, _Options

log = logging.getLogger(__name__)



@dataclass
class NewtonStats:
    """Counters of one stepped solve."""

    steps: int = 0
    failed_steps: int = 0
    iterations: int = 0
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {"solver": "newton", "steps": self.steps, "failed_steps": self.failed_steps,
                "iterations": self.iterations, "seconds": self.seconds}


_SOLVER_CACHES: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def solver_cache(system) -> dict:
    """The solvers built for ``system`` (a problem or a residual system), owned by the solvers.

    Kept beside the system, not in it, and dropped with it; keys name the solver and the
    options that change it.
    """
    if system not in _SOLVER_CACHES:
        _SOLVER_CACHES[system] = {}
    return _SOLVER_CACHES[system]


def control_name(control) -> str:
    """The name of a control object, or the string itself (a path parameter such as ``delta``)."""
    return getattr(control, "name", control)


FLOOR_FACTOR = 4.0  # the accepted residual stays this far above the estimated rounding floor
LARGEST_ACCEPTED = 1e-6  # the default tolerance is raised above the rounding floor up to this, never beyond


def accepted_residual(tolerance: float, system=None) -> float:
    """The residual norm a solve of ``system`` must reach: ``tolerance``, raised above rounding.

    The residual of a fine mesh cannot be made smaller than its rounding floor, about
    ``eps max_i sum_j |J_ij| |y_j|``, which grows like ``N`` (the stiffness is ``~ 1/dZ``;
    at the reference fluid case's start it is ``1e-10`` at ``N = 6400``).  The result is
    ``tolerance`` when ``FLOOR_FACTOR`` times the system's ``residual_floor`` (0 when it has
    none) is below it, and otherwise the smallest ``tolerance * 2^k`` above that, so that
    few distinct values (and few cached solvers) arise.  It is never raised beyond
    ``LARGEST_ACCEPTED``: a case whose floor needs more has magnitudes (material
    constants, pre-stretch, support values) that double precision cannot resolve, and is
    refused with an :class:`~wrinkle_casadi.errors.InputError` rather than called converged.

    >>> accepted_residual(1e-10)
    1e-10
    """
    raw = float(getattr(system, "residual_floor", 0.0) or 0.0)
    floor = FLOOR_FACTOR * raw
    if not np.isfinite(floor):
        floor = math.inf
    if not floor > tolerance:
        return tolerance
    if floor > LARGEST_ACCEPTED:
        raise InputError(f"this case cannot be resolved in double precision: the rounding floor of its residual "
                         f"({raw:.1e}) needs an accepted residual above {LARGEST_ACCEPTED:g}; its material "
                         "constants, pre-stretch or support values are too large")
    return tolerance * 2.0 ** math.ceil(math.log2(floor / tolerance))


def solve_tolerance(options: _Options, system=None) -> float:
    """The residual norm a solve must reach.

    A ``tolerance`` the user gives in ``options`` is kept exactly (a solve that cannot reach
    it fails and says so); the options' default is raised above the rounding floor of the
    system (:func:`accepted_residual`).
    """
    given = options.tolerance
    return float(given) if given is not None else accepted_residual(type(options).default_tolerance, system)


def newton_rootfinder(name: str, residual: ca.Function, jacobian: ca.Function, *, tolerance: float,
                      max_iter: int, linear_solver: str = "csparse", line_search: bool = True) -> ca.Function:
    """A CasADi ``newton`` rootfinder with the exact Jacobian function, stopping at ``tolerance``.

    It stops when the infinity norm of the residual is at most ``tolerance``, the same
    test the callers apply afterwards.  A tighter stop does not help: at ``N >= 1600``
    the rounding floor of the residual is about ``1e-11``, and a stop below it makes the
    line search backtrack on rounding noise (fourteen halvings in one iteration, seen at
    ``N = 1600``) and Newton run to ``max_iter``.  ``line_search=False`` takes full steps.
    """
    options = {"jacobian_function": jacobian, "linear_solver": linear_solver, "abstol": tolerance,
               "abstolStep": 1e-16, "max_iter": max_iter, "error_on_fail": False, "show_eval_warnings": False}
    if not line_search:
        options["line_search"] = False
    return ca.rootfinder(name, "newton", residual, options)


def rootfinder(problem: Problem, control, options: NewtonOptions | dict | None = None) -> ca.Function:
    """The cached CasADi rootfinder of a control: ``solve(y0, parameters) -> y``."""
    opts = NewtonOptions.of(options)
    tolerance = solve_tolerance(opts, problem)
    key = ("rootfinder", control_name(control), tolerance, opts.max_iter, opts.linear_solver, opts.line_search)
    cache = solver_cache(problem)
    if key not in cache:
        cache[key] = newton_rootfinder(
            f"newton_{control_name(control).replace('-', '_')}", problem.residual_function(control),
            problem.jacobian_function(control), tolerance=tolerance, max_iter=opts.max_iter,
            linear_solver=opts.linear_solver, line_search=opts.line_search)
    return cache[key]


def residual_norm(problem: Problem, control, y: np.ndarray, parameters: np.ndarray) -> float:
    """Infinity norm of the residual (NaN if it is not finite)."""
    r = np.asarray(problem.residual_function(control)(y, parameters)).ravel()
    return float(np.max(np.abs(r))) if np.all(np.isfinite(r)) else float("nan")


@dataclass(frozen=True)
class NewtonOutcome:
    """The outcome of one Newton solve: the state, its residual norm, and why it failed.

    ``reason`` is ``None`` for a converged solve, otherwise one line naming why: an
    evaluation error inside CasADi, a non-finite residual or state, a residual above the
    tolerance, or a state that crosses the axis.  ``y`` is the last iterate (``None``
    after an evaluation error).
    """

    y: np.ndarray | None
    iterations: int
    residual_norm: float
    tolerance: float
    reason: str | None = None

    @property
    def converged(self) -> bool:
        return self.reason is None


def newton(system, control, start: np.ndarray, parameters: np.ndarray,
           options: NewtonOptions | dict | None = None) -> NewtonOutcome:
    """One Newton solve of ``system`` (a problem or a residual system) at fixed parameters.

    The rootfinder is cached per system, control and options; the answer is judged by the
    residual norm computed here, whatever the rootfinder reported, and (for a problem) by
    the meridian staying off the axis.  Never raises for a failed solve: see
    :class:`NewtonOutcome`.
    """
    opts = NewtonOptions.of(options)
    tolerance = solve_tolerance(opts, system)
    solver = rootfinder(system, control, opts)
    try:
        with interruptible():
            y = np.asarray(solver(start, parameters)).ravel()
    except RuntimeError as exc:  # evaluation errors inside CasADi
        return NewtonOutcome(None, 0, float("nan"), tolerance, f"Newton failed in CasADi: {str(exc).splitlines()[-1]}")
    iterations = int(solver.stats().get("iter_count", 0))
    norm = residual_norm(system, control, y, parameters)
    if not np.isfinite(norm) or not np.all(np.isfinite(y)):
        return NewtonOutcome(y, iterations, norm, tolerance, "Newton produced a non-finite residual or state")
    if norm > tolerance:
        return NewtonOutcome(y, iterations, norm, tolerance, f"Newton stopped with residual {norm:.2e} > tolerance "
                             f"{tolerance:.1e} after {iterations} iterations")
    smallest = system.smallest_radius(y) if hasattr(system, "smallest_radius") else float("inf")
    if not smallest > 0:
        return NewtonOutcome(y, iterations, norm, tolerance, f"the solution crosses the axis (smallest radius "
                             f"{smallest:.3g}); it is not a physical state")
    return NewtonOutcome(y, iterations, norm, tolerance)


def newton_solve(problem: Problem, control, start: np.ndarray, parameters: np.ndarray,
                 options: NewtonOptions | dict | None = None) -> tuple[np.ndarray, int, float]:
    """:func:`newton` that raises: returns ``(y, iterations, residual norm)``.

    Raises :class:`ConvergenceError` with the outcome's reason if the solve failed.
    """
    outcome = newton(problem, control, start, parameters, options)
    if not outcome.converged:
        raise ConvergenceError(outcome.reason)
    return outcome.y, outcome.iterations, outcome.residual_norm


def check_physical(problem: Problem, y: np.ndarray) -> None:
    """Raise :class:`ConvergenceError` if the meridian reaches or crosses the axis (``r <= 0``).

    Such a state can satisfy the equations (the relaxed energy of a slack element is
    zero) but is not a membrane.
    """
    smallest = problem.smallest_radius(y)
    if not smallest > 0:
        raise ConvergenceError(f"the solution crosses the axis (smallest radius {smallest:.3g}); "
                               "it is not a physical state")


def step_to(problem: Problem, control, start: np.ndarray,
            parameters_at: Callable[[float], np.ndarray], *, first_step: float = 0.25,
            min_step: float = 1e-6, options: NewtonOptions | dict | None = None,
            first_guess: Callable[[float, np.ndarray], np.ndarray] | None = None,
            ) -> tuple[np.ndarray, NewtonStats]:
    """Newton load stepping in ``t`` from 0 (``start`` is the solution there) to 1.

    ``parameters_at(t)`` gives the parameter vector at ``t``.  Steps grow by 1.5 after an
    easy step (at most 4 iterations) and are halved on failure, down to ``min_step``.
    The predictor extrapolates the last two solutions linearly; ``first_guess(t, y)``
    may replace it for the first step.
    """
    options = NewtonOptions.of(options)
    stats = NewtonStats()
    began = time.perf_counter()
    t, y = 0.0, np.array(start, dtype=float)
    previous: tuple[float, np.ndarray] | None = None
    step = min(first_step, 1.0)
    while t < 1.0:
        target = min(1.0, t + step)
        if previous is not None:
            t_prev, y_prev = previous
            guess = y + (y - y_prev) * (target - t) / (t - t_prev)
        elif first_guess is not None:
            guess = first_guess(target, y)
        else:
            guess = y
        try:
            y_new, iterations, _ = newton_solve(problem, control, guess, parameters_at(target), options)
        except ConvergenceError as exc:
            stats.failed_steps += 1
            step *= 0.5
            log.debug("step to t=%.6g failed (%s); step cut to %.3g", target, exc, step)
            if step < min_step:
                stats.seconds = time.perf_counter() - began
                stalled = ConvergenceError(f"load stepping stalled at {t:.6g} of the way to the target "
                                           f"(step below {min_step:g}): {exc}")
                stalled.stalled_at = t  # the fraction of the load reached
                stalled.state = y  # the state there
                raise stalled from exc
            continue
        previous = (t, y)
        t, y = target, y_new
        stats.steps += 1
        stats.iterations += iterations
        if iterations <= 4:
            step *= 1.5
    stats.seconds = time.perf_counter() - began
    return y, stats
