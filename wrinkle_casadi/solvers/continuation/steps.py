"""Step control of arclength continuation: the metric, the predictor and the step length."""

from __future__ import annotations

import math

import numpy as np

from ..options import ContinuationOptions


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


def adapted_step(ds: float, iterations: int, options: ContinuationOptions, ds_max: float) -> float:
    """The next step length: ``ds`` scaled towards the target corrector effort (factor 0.5 to 2)."""
    factor = min(2.0, max(0.5, options.target_iterations / max(iterations, 1)))
    return min(ds_max, ds * factor)
