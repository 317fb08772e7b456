"""The continuation driver: steps along a path, with a monitor at every accepted point."""

from __future__ import annotations

import contextlib
import logging
from contextvars import ContextVar
from dataclasses import dataclass

import numpy as np

from ...discretisation.problem import Problem
from ..options import ContinuationOptions
from .corrector import ResidualSystem, build_corrector, first_tangent, solve_on_hyperplane
from .steps import adapted_step, arclength_weights, extrapolate, weighted_norm

log = logging.getLogger(__name__)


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
                    if corrector.crossed_axis:
                        message = (f"the meridian reaches the axis (r <= 0) near load {last.u[-1]:.6g}: the "
                                   f"smallest step tried, ds = {2 * ds:.2g}, crosses it")
                    else:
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
            ds = adapted_step(ds, iterations, opts, ds_max)
            cap = step_cap(point) if step_cap else None
            if cap is not None:
                ds = max(min(ds, cap), ds_min)
    except KeyboardInterrupt:
        termination, message = "interrupted", "interrupted by the user"
    return Trace(points, termination, message)


def next_step(point: PathPoint, options: ContinuationOptions | dict | None = None, ds_max: float = 1.0) -> float:
    """The step length the path takes after ``point`` (used to restart a path)."""
    return adapted_step(point.ds, point.iterations, ContinuationOptions.of(options), ds_max)


@dataclass
class Continuation:
    """A continuation problem: a system, its line of parameters, a start and what each point records.

    Load paths, parameter paths and fold curves are different ``Continuation``\\ s handed to
    the same driver, :func:`follow_path`.

    Parameters
    ----------
    system : Problem or ResidualSystem
        The residual ``R(y, parameters)`` and its exact derivatives.
    control : object
        The key of ``system``'s functions (a control, or the name of a case parameter).
    base, direction : numpy.ndarray
        The parameters at load ``t`` are ``base + t * direction``.
    history : list of PathPoint
        Converged points the path starts from, oldest first (one for a fresh start; up
        to four for a restart, so that the predictor is the original path's).
    record : callable
        ``record(u) -> dict``: the quantities of a point ``u = (y, load)``.
    solve_fixed : callable, optional
        ``solve_fixed(guess, load) -> (y, residual norm)`` or ``None``: the equilibrium at
        a fixed load from a guess of ``y`` (for a target load).
    load_scale : float
        Scale of the load in the arclength metric.
    """

    system: Problem | ResidualSystem
    control: object
    base: np.ndarray
    direction: np.ndarray
    history: list[PathPoint]
    record: object
    solve_fixed: object = None
    load_scale: float = 1.0

    @property
    def weights(self) -> np.ndarray:
        return arclength_weights(self.history[-1].u.size - 1, self.load_scale)


@dataclass
class FollowedPath:
    """The points of :func:`follow_path`, their records, and why the path ended."""

    points: list[PathPoint]
    records: list[dict]
    termination: str
    message: str = ""
    reached: bool = False  # the last point is the target (set before the observers see it)


def follow_path(problem: Continuation, *, to: float | None = None, increasing: bool = True, inside=None,
                observers=(), ds: float = 0.05, ds_max: float = 1.0, max_steps: int = 200,
                options: ContinuationOptions | dict | None = None, step_cap=None) -> FollowedPath:
    """Follow ``problem`` from its history with :func:`trace`, observing every accepted point.

    At each accepted point, in turn:

    * ``inside(load)`` (if given) false before the target is reached ends the path
      (``bound``), without the point;
    * the load reaching ``to`` (from the start's side) is a target hit: the point is
      replaced by the exact solution at ``to`` (``problem.solve_fixed``, at its own
      arclength from the previous point; the overshooting point is kept if that fails),
      recorded, shown to the observers, and the path ends (``reached target``);
    * otherwise the point is recorded and each observer ``observer(path, point, record)``
      is called; the first that returns a reason (a string) ends the path.

    The watchers of :func:`watching` are observers of every path, after ``observers``.

    ``step_cap(path, point)`` may bound the next step.  Returns every point and record
    (the history's included).
    """
    history = list(problem.history)
    observers = (*observers, *_WATCHERS.get())
    path = FollowedPath(history, [problem.record(p.u) for p in history], "max steps")
    sign = 1.0 if increasing else -1.0
    weights = problem.weights

    def monitor(point: PathPoint) -> str | None:
        previous = path.points[-1]
        reached = to is not None and (point.load - to) * sign >= 0
        if not reached and inside is not None and not inside(point.load):
            return "bound"
        # a point joins the path with its record (an interrupt between the two keeps neither)
        if reached:
            w = (to - previous.load) / (point.load - previous.load)
            guess = (previous.u + w * (point.u - previous.u))[:-1]
            solved = problem.solve_fixed(guess, to) if problem.solve_fixed else None
            if solved is not None:
                u = np.append(solved[0], to)
                point = PathPoint(u, previous.s + weighted_norm(u - previous.u, weights), point.iterations,
                                  point.ds, solved[1])
            record = problem.record(point.u)
            path.points.append(point)
            path.records.append(record)
            path.reached = True
            for observer in observers:
                if observer:
                    observer(path, path.points[-1], record)
            return "reached target"
        record = problem.record(point.u)
        path.points.append(point)
        path.records.append(record)
        log.debug("point %d: load %.6g, ds %.3g, %d Newton iterations, residual %.1e", len(path.records) - 1,
                  point.load, point.ds, point.iterations, point.residual_norm)
        for observer in observers:
            reason = observer(path, point, record) if observer else None
            if reason:
                return reason
        return None

    cap = (lambda point: step_cap(path, point)) if step_cap else None
    start = history[-1]
    raw = trace(problem.system, problem.control, start.u[:-1], start.load, problem.base, problem.direction, ds=ds,
                ds_max=ds_max, max_steps=max_steps, increasing=increasing, options=options, monitor=monitor,
                load_scale=problem.load_scale, history=history, step_cap=cap)
    path.termination, path.message = raw.termination, raw.message
    del path.points[len(path.records):]  # an interrupt between the two appends
    return path


def progress_observer(callback):
    """An observer that reports ``callback(index, record)`` for the start and every new point.

    The start (the point the path continues from, index 0 on a fresh path) is reported
    with the first new point, just before it.  ``None``: no observer.
    """
    if callback is None:
        return None
    started = []

    def observe(path: FollowedPath, point: PathPoint, record: dict) -> None:
        index = len(path.records) - 1
        if not started:
            started.append(index - 1)
            callback(index - 1, path.records[index - 1])
        callback(index, record)

    return observe


_WATCHERS: ContextVar[tuple] = ContextVar("path_watchers", default=())


@contextlib.contextmanager
def watching(watcher):
    """Within the block, ``watcher(path, point, record)`` sees every accepted point of every path.

    A watcher is an observer of :func:`follow_path` (after the path's own) that every path
    traced in this thread or task gets: a progress report of a computation that traces
    paths it does not expose (a study).  A watcher that returns a reason ends the path.

    Examples
    --------
    >>> with watching(print):
    ...     _WATCHERS.get() == (print,)
    True
    >>> _WATCHERS.get()
    ()
    """
    token = _WATCHERS.set(_WATCHERS.get() + (watcher,))
    try:
        yield watcher
    finally:
        _WATCHERS.reset(token)
