"""Points located on a chord of a path: limit points, changes of a key, fixed-load solves."""

from __future__ import annotations

import numpy as np

from ...discretisation.problem import Problem
from ..newton import newton
from ..options import ContinuationOptions, NewtonOptions
from .corrector import ResidualSystem, build_corrector, solve_on_hyperplane, tangent_load_rate
from .driver import PathPoint
from .steps import weighted_norm

SEARCH_MAX_ITER = 20  # corrector iterations of a point on a chord (limit, bifurcation and event searches)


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
             tolerance: float | None = None) -> np.ndarray | None:
    """Newton at fixed parameters from ``guess`` (:func:`~wrinkle_casadi.solvers.newton.newton`);
    ``None`` if it fails.  ``tolerance=None`` is the default, raised above the rounding floor."""
    outcome = newton(system, control, guess, parameters, NewtonOptions(tolerance=tolerance))
    return outcome.y if outcome.converged else None


def turning_points(system: Problem | ResidualSystem, control, points: list[PathPoint], base: np.ndarray,
                   direction: np.ndarray, weights: np.ndarray, tolerance: float | None = None
                   ) -> list[tuple[int, np.ndarray | None, str]]:
    """Where the load turns along ``points``: ``(k, u, kind)`` for each sampled turn at point ``k``.

    ``u`` is the limit point located on the chord of the neighbours ``k - 1`` and ``k + 1``
    (:func:`locate_limit`), ``None`` if it could not be located; ``kind`` is ``maximum``
    or ``minimum`` of the load.
    """
    loads = np.array([p.load for p in points])
    found = []
    for k in range(1, len(points) - 1):
        if (loads[k] - loads[k - 1]) * (loads[k + 1] - loads[k]) < 0:
            search = ChordSearch(system, control, points[k - 1], points[k + 1], base, direction, weights, tolerance)
            found.append((k, locate_limit(search), "maximum" if loads[k] > loads[k - 1] else "minimum"))
    return found
