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
INDICATOR_TRIES = 3  # zeros of an indicator tried by locate_change before it bisects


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


def bracketed_root(f, lo: tuple, hi: tuple, x_tolerance: float, f_tolerance: float = 0.0,
                   max_iterations: int = 60) -> tuple[tuple, tuple, tuple] | None:
    """A root of ``f`` between ``lo`` and ``hi``, each ``(x, f(x), payload)`` with ``f`` of opposite signs.

    ``f(x)`` returns ``(value, payload)`` or ``None`` (a failed solve: the search gives up, as
    it does at a value that is not finite).
    Each step takes the secant through the two newest points on one side of the root when it
    falls inside the bracket: it is exact where ``f`` is linear on that side, so it converges
    superlinearly also where ``f`` has a kink at the root (a limit point or a crossing where
    an element changes state, at which Illinois steps converge only linearly).  Otherwise it
    takes the Illinois step, and a bisection when two steps have not halved ``|f|``.
    Stops when the bracket is shorter than ``x_tolerance``, when a secant step would move
    less than that, or when ``|f| <= f_tolerance``.

    Returns the final bracket ``(lo, hi)`` and the last point evaluated (the nearest to the
    root: where ``f`` jumps at the root, the point of smallest ``|f|`` may be far from it).
    """
    if not (np.isfinite(lo[1]) and np.isfinite(hi[1])):
        return None
    for end in (lo, hi):  # an end on the root
        if end[1] == 0:
            return end, end, end
    if np.sign(lo[1]) == np.sign(hi[1]):
        return None
    sides = {np.sign(lo[1]): [lo], np.sign(hi[1]): [hi]}
    weight_lo = weight_hi = 1.0  # Illinois halvings of the retained end
    newest = hi
    sizes = [abs(lo[1]), abs(hi[1])]  # |f| of the evaluated points, in order
    for _ in range(max_iterations):
        width = abs(hi[0] - lo[0])
        if width <= x_tolerance or abs(newest[1]) <= f_tolerance:
            break
        a, b = sorted((lo[0], hi[0]))
        margin = 1e-3 * width
        x = None
        same = sides[np.sign(newest[1])]
        if len(same) >= 2 and same[-1][1] != same[-2][1]:
            (x1, f1, _), (x2, f2, _) = same[-2], same[-1]
            candidate = x2 - f2 * (x2 - x1) / (f2 - f1)
            if a + margin < candidate < b - margin:
                x = candidate
        secant = x is not None
        if x is None:
            f_lo, f_hi = weight_lo * lo[1], weight_hi * hi[1]
            x = hi[0] - f_hi * (hi[0] - lo[0]) / (f_hi - f_lo)
            x = min(max(x, a + margin), b - margin)
        if len(sizes) >= 4 and sizes[-1] > 0.5 * sizes[-3]:
            x, secant = 0.5 * (a + b), False
        if secant and abs(x - newest[0]) <= x_tolerance:
            break
        got = f(x)
        if got is None or not np.isfinite(got[0]):
            return None
        point = (x, got[0], got[1])
        if point[1] == 0:
            return point, point, point
        side = np.sign(point[1])
        sides[side].append(point)
        if side == np.sign(hi[1]):
            hi, weight_hi = point, 1.0
            weight_lo = weight_lo * 0.5 if np.sign(newest[1]) == side else 1.0
        else:
            lo, weight_lo = point, 1.0
            weight_hi = weight_hi * 0.5 if np.sign(newest[1]) == side else 1.0
        newest = point
        sizes.append(abs(point[1]))
    return lo, hi, newest


def locate_limit(search: ChordSearch) -> np.ndarray | None:
    """The limit point between ``a`` and ``b``: zero of ``d load / d sigma`` (:func:`bracketed_root`)."""
    def rate(sigma: float) -> tuple[float, np.ndarray] | None:
        u, data = search.point(sigma)
        return None if u is None else (tangent_load_rate(search.corrector, u, data), u)

    length = search.length
    ends = []
    for sigma in (1e-9 * length, length):
        got = rate(sigma)
        if got is None:
            return None
        ends.append((sigma, *got))
    found = bracketed_root(rate, ends[0], ends[1], 1e-7 * length)
    return None if found is None else found[2][2]


def locate_crossing(search: ChordSearch, value, target: float, tolerance: float = 1e-10) -> np.ndarray | None:
    """The state on the chord where ``value(u)`` reaches ``target`` (below it at ``a``, above it at ``b``).

    A zero of ``value(u(sigma)) - target`` (:func:`bracketed_root`): the last state found if
    it is within ``tolerance * (1 + |target|)`` of the target, else the nearest one above
    it; ``None`` if a solve fails.
    """
    def excess(sigma: float) -> tuple[float, np.ndarray] | None:
        u, _ = search.point(sigma)
        return None if u is None else (value(u) - target, u)

    hi = excess(search.length)
    if hi is None:
        return None
    bound = tolerance * (1 + abs(target))
    found = bracketed_root(excess, (0.0, value(search.a.u) - target, search.a.u), (search.length, *hi),
                           1e-12 * search.length, bound, max_iterations=40)
    if found is None:
        return None
    _, above, last = found
    return last[2] if abs(last[1]) <= bound else above[2]


def locate_change(search: ChordSearch, key, load_tolerance: float = 1e-8, max_bisections: int = 60,
                  indicator=None) -> tuple[np.ndarray, np.ndarray] | None:
    """Locate along the chord the change of ``key(u)`` between ``a`` and ``b``.

    Returns the bracketing states ``(before, after)``, whose loads differ by at most
    ``load_tolerance * (1 + |load|)``.  The search bisects; ``indicator(u_before, u_after)``,
    when given, may return a continuous function ``g(u)``, negative before the change and
    positive after it (the indicator of the one element that changes state), whose zero
    is then found by :func:`bracketed_root` in a few solves instead of the remaining
    bisections.  The bracket shrinks to the side of that zero where ``key`` changes (at most
    ``INDICATOR_TRIES`` indicators are tried).
    """
    lo_u, hi_u = search.a.u, None
    s_lo, s_hi = 0.0, search.length
    hi_u, _ = search.point(s_hi)
    if hi_u is None:
        return None
    k_lo = key(lo_u)
    if key(hi_u) == k_lo:
        return None
    width = 1e-6 * search.length

    def tight() -> bool:
        return abs(hi_u[-1] - lo_u[-1]) <= load_tolerance * (1 + abs(hi_u[-1])) and s_hi - s_lo < width

    def value(sigma: float, g) -> tuple[float, np.ndarray] | None:
        u, _ = search.point(sigma)
        return None if u is None else (g(u), u)

    def root(g) -> tuple[float, np.ndarray, float, np.ndarray] | None:
        """States on both sides of the zero of ``g`` between ``lo_u`` and ``hi_u``, less than ``width`` apart."""
        found = bracketed_root(lambda sigma: value(sigma, g), (s_lo, g(lo_u), lo_u), (s_hi, g(hi_u), hi_u), width)
        if found is None:
            return None
        (x_a, _, u_a), (x_b, _, u_b), (x_r, f_r, u_r) = found

        def changes(x_a: float, u_a, x_b: float, u_b) -> bool:
            return u_a is not None and u_b is not None and key(u_a) == k_lo and key(u_b) != k_lo

        if x_b - x_a < width and changes(x_a, u_a, x_b, u_b):
            return x_a, u_a, x_b, u_b
        # closed from one side: the last point and one just across the zero from it
        x = x_r + 0.4 * width if f_r < 0 else x_r - 0.4 * width
        u = search.point(x)[0]
        pair = (x_r, u_r, x, u) if f_r < 0 else (x, u, x_r, u_r)
        if changes(*pair):
            return pair
        # on the zero itself, where rounding decides the key: a state on each side of it
        pair = (x_r - 0.4 * width, search.point(x_r - 0.4 * width)[0], x_r + 0.4 * width,
                search.point(x_r + 0.4 * width)[0])
        return pair if pair[1] is not None and pair[3] is not None else None

    tries = 0 if indicator is None else INDICATOR_TRIES
    for _ in range(max_bisections):
        if tight():
            break
        g = indicator(lo_u, hi_u) if tries else None
        if g is not None:
            tries -= 1
            found = root(g)
            if found is not None:  # the change is at the zero of g, or beyond it on either side
                x_a, u_a, x_b, u_b = found
                if key(u_a) != k_lo:
                    s_hi, hi_u = x_a, u_a
                elif key(u_b) == k_lo:
                    s_lo, lo_u = x_b, u_b
                else:
                    s_lo, lo_u, s_hi, hi_u = found
            continue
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
