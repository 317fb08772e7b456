"""Wrinkled intervals of a solution, located inside elements.

Element states come from :func:`classify` (the same table as the energy).  A boundary between two adjacent elements of different states is placed
by linear interpolation, between the two element midpoints, of the indicator that
changes sign across it:

=====================  ===================================
transition             indicator
=====================  ===================================
tense - hoop           ``s2 = lambda2 - lambda1^-1/2``
tense - meridional     ``s1 = lambda1 - lambda2^-1/2``
hoop - slack           ``lambda1 - 1``
meridional - slack     ``lambda2 - 1``
other                  (midway between the midpoints)
=====================  ===================================

Intervals are returned in ``Z/L`` as :class:`~wrinkle_casadi.results.records.WrinkledInterval`
records with their kind ``hoop``, ``meridional`` or ``slack``.
"""

from __future__ import annotations

import numpy as np

from .records import WrinkledInterval

TENSE, HOOP, MERIDIONAL, SLACK = 0, 1, 2, 3
STATE_NAMES = ("tense", "hoop", "meridional", "slack")


TIE = 1e-9  # relative tolerance of a tie on a state boundary (rounding of l2 = l1^-1/2)


def classify(l1: np.ndarray, l2: np.ndarray, tie: float = TIE) -> np.ndarray:
    """State code per element: tense, hoop-wrinkled, meridian-wrinkled or slack.

    The states are those of the relaxed energy (``docs/theory.md`` section 4): hoop
    wrinkled where ``l1 > 1`` and ``l2 < l1^-1/2``, meridian wrinkled where ``l2 > 1`` and
    ``l1 < l2^-1/2``, slack where neither stretch exceeds its natural value, tense
    otherwise.  Ties count as tense, and so do states within ``tie`` (relative) of the
    tense region: the uniform pre-stretched cylinder sits exactly on the tense/hoop
    boundary, where rounding alone would otherwise scatter spurious hoop-wrinkled elements.

    Parameters
    ----------
    l1, l2 : array_like
        Meridional and hoop stretches of the elements.
    tie : float
        Relative tolerance of the tense region.

    Returns
    -------
    numpy.ndarray of int
        :data:`TENSE`, :data:`HOOP`, :data:`MERIDIONAL` or :data:`SLACK` per element.

    Examples
    --------
    >>> classify([1.44, 1.44, 0.9, 1.2], [1.0, 0.8, 0.9, 1.3]).tolist()
    [0, 1, 3, 0]
    """
    l1 = np.asarray(l1, dtype=float)
    l2 = np.asarray(l2, dtype=float)
    state = np.full(l1.shape, SLACK, dtype=int)
    state[(l2 > 1) & (l1 * l1 * l2 < 1)] = MERIDIONAL
    state[(l1 > 1) & (l2 * l2 * l1 < 1)] = HOOP
    state[(l2 * l2 * l1 >= 1 - tie) & (l1 * l1 * l2 >= 1 - tie)] = TENSE
    return state


# each transition of the table: (the interpolation indicator, the classification margin);
# both are positive on the side of the first state named (tense, or the wrinkled one)
_TRANSITIONS = {
    frozenset({TENSE, HOOP}): (lambda l1, l2: l2 - l1**-0.5, lambda l1, l2, tie: l2 * l2 * l1 - (1 - tie)),
    frozenset({TENSE, MERIDIONAL}): (lambda l1, l2: l1 - l2**-0.5, lambda l1, l2, tie: l1 * l1 * l2 - (1 - tie)),
    frozenset({HOOP, SLACK}): (lambda l1, l2: l1 - 1, lambda l1, l2, tie: l1 - 1),
    frozenset({MERIDIONAL, SLACK}): (lambda l1, l2: l2 - 1, lambda l1, l2, tie: l2 - 1),
}


def state_margin(a: int, b: int, l1: np.ndarray, l2: np.ndarray, tie: float = TIE) -> np.ndarray | None:
    """The quantity whose sign decides between states ``a`` and ``b`` in :func:`classify`.

    ``l2^2 l1 - (1 - tie)`` between tense and hoop-wrinkled, ``l1^2 l2 - (1 - tie)`` between
    tense and meridian-wrinkled, ``l1 - 1`` between hoop-wrinkled and slack, ``l2 - 1``
    between meridian-wrinkled and slack; ``None`` for another pair.  It has the sign of
    :func:`switch_indicator` away from the tie, and vanishes exactly where the
    classification changes.
    """
    pair = _TRANSITIONS.get(frozenset({a, b}))
    return None if pair is None else pair[1](l1, l2, tie)


def switch_indicator(a: int, b: int, l1: np.ndarray, l2: np.ndarray) -> np.ndarray | None:
    """The indicator of the module's table that changes sign between states ``a`` and ``b``
    (``None`` for a pair without one), at stretches ``l1, l2``."""
    pair = _TRANSITIONS.get(frozenset({a, b}))
    return None if pair is None else pair[0](l1, l2)


def boundary_position(k: int, state: np.ndarray, midpoints: np.ndarray,
                      l1: np.ndarray, l2: np.ndarray) -> float:
    """Position of the state boundary between elements ``k`` and ``k + 1``.

    Parameters
    ----------
    k : int
        The first of the two elements.
    state : numpy.ndarray
        The state codes of :func:`classify`.
    midpoints : numpy.ndarray
        The elements' undeformed midpoints ``Z``.
    l1, l2 : numpy.ndarray
        The stretches of the elements.

    Returns
    -------
    float
        ``Z`` of the boundary: where the indicator of the module's table, interpolated
        linearly between the two midpoints, vanishes; midway if it does not change sign.
    """
    g = switch_indicator(int(state[k]), int(state[k + 1]), l1[k : k + 2], l2[k : k + 2])
    za, zb = midpoints[k], midpoints[k + 1]
    if g is not None and g[0] != g[1] and np.sign(g[0]) != np.sign(g[1]):
        return float(za + (zb - za) * g[0] / (g[0] - g[1]))
    return float(0.5 * (za + zb))


def wrinkled_intervals(l1: np.ndarray, l2: np.ndarray, grid: np.ndarray) -> list[WrinkledInterval]:
    """The non-tense intervals of the membrane, in ``Z/L``.

    Parameters
    ----------
    l1, l2 : array_like
        Meridional and hoop stretches of the ``N`` elements.
    grid : array_like
        The ``N + 1`` undeformed node positions ``Z``.

    Returns
    -------
    list of WrinkledInterval
        One interval a run of elements in the same non-tense state, bottom to top.

    Examples
    --------
    The hoop band starts where ``l2 - l1^-1/2`` (``1/6`` at the second midpoint, ``-1/30``
    at the third) vanishes, at ``Z = 7/3`` of 4:

    >>> grid = np.linspace(0.0, 4.0, 5)
    >>> [band] = wrinkled_intervals([1.44] * 4, [1.0, 1.0, 0.8, 0.8], grid)
    >>> round(band.start * 4, 12), band.end, band.kind
    (2.333333333333, 1.0, 'hoop')
    """
    l1 = np.asarray(l1, dtype=float)
    l2 = np.asarray(l2, dtype=float)
    grid = np.asarray(grid, dtype=float)
    length = grid[-1] - grid[0]
    midpoints = 0.5 * (grid[1:] + grid[:-1])
    state = classify(l1, l2)
    intervals: list[WrinkledInterval] = []
    n = state.size
    for first, last in state_runs(state):
        start = grid[0] if first == 0 else boundary_position(first - 1, state, midpoints, l1, l2)
        end = grid[-1] if last == n - 1 else boundary_position(last, state, midpoints, l1, l2)
        intervals.append(WrinkledInterval(float((start - grid[0]) / length), float((end - grid[0]) / length),
                                          STATE_NAMES[int(state[first])]))
    return intervals


def state_runs(state: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` element of each run of elements in the same non-tense state, bottom to top.

    >>> state_runs(np.array([0, 1, 1, 0, 3, 1]))
    [(1, 2), (4, 4), (5, 5)]
    """
    runs: list[tuple[int, int]] = []
    k, n = 0, len(state)
    while k < n:
        if state[k] == TENSE:
            k += 1
            continue
        first = k
        while k + 1 < n and state[k + 1] == state[first]:
            k += 1
        runs.append((first, k))
        k += 1
    return runs
