"""The continuation driver: steps along a path, with a monitor at every accepted point."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...discretisation.problem import Problem
from ..options import ContinuationOptions
from .corrector import ResidualSystem, build_corrector, first_tangent, solve_on_hyperplane
from .steps import adapted_step, arclength_weights, extrapolate, weighted_norm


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
