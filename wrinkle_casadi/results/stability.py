"""Inertia (number of negative eigenvalues) of a sparse symmetric Jacobian.

The Jacobians of this package are banded (node-by-node unknowns) with at most a few dense
border rows and columns at the end (volume controls).  Their inertia is counted from the
pivots of an ``LDL^T`` factorisation without pivoting, which keeps the band and is
``O(n b^2)`` (Sylvester's law of inertia; the border block is a Schur complement,
Haynsworth's additivity).  If a pivot is tiny relative to the matrix (near a critical
point), or for small matrices, the dense symmetric eigenvalues are used instead.

Stability here is axisymmetric stability only: a relaxed-energy equilibrium whose
wrinkled part carries pressure may still be unstable to non-axisymmetric perturbations
(Patil, Nordmark and Eriksson, J. Mech. Phys. Solids 2016).
"""

from __future__ import annotations

import numpy as np

AXISYMMETRIC_NOTE = ("axisymmetric stability only: relaxed-energy equilibria whose wrinkled part carries "
                     "pressure can be unstable to non-axisymmetric modes (Patil et al., JMPS 2016)")

DENSE_LIMIT = 300


def _dense(n: int, rows: np.ndarray, cols: np.ndarray, values: np.ndarray) -> np.ndarray:
    a = np.zeros((n, n))
    np.add.at(a, (rows, cols), values)
    return a


def negative_eigenvalues_dense(matrix: np.ndarray) -> int:
    """Count the negative eigenvalues of a dense symmetric matrix.

    Eigenvalues below ``-1e-13`` times the largest magnitude count; the matrix is
    symmetrised first.

    Parameters
    ----------
    matrix : numpy.ndarray
        A square matrix.

    Returns
    -------
    int
        The count.

    Examples
    --------
    >>> negative_eigenvalues_dense(np.diag([2.0, -1.0, 0.0]))
    1
    """
    matrix = 0.5 * (matrix + matrix.T)
    eig = np.linalg.eigvalsh(matrix)
    scale = max(float(np.max(np.abs(eig))), 1e-300)
    return int(np.sum(eig < -1e-13 * scale))


def count_negative_eigenvalues(n: int, rows: np.ndarray, cols: np.ndarray, values: np.ndarray) -> int:
    """Count the negative eigenvalues of the symmetric ``n x n`` matrix given by triplets.

    Matrices up to :data:`DENSE_LIMIT` rows, matrices whose band (outside up to four
    trailing border rows) is wider than 8, and factorisations that meet a tiny pivot use
    the dense eigenvalues; otherwise the banded ``LDL^T`` of the module docstring.

    Parameters
    ----------
    n : int
        The order of the matrix.
    rows, cols, values : array_like
        The triplets; repeated positions are summed.

    Returns
    -------
    int
        The count.

    Examples
    --------
    >>> rows = cols = np.arange(3)
    >>> count_negative_eigenvalues(3, rows, cols, np.array([1.0, -2.0, 3.0]))
    1
    """
    rows = np.asarray(rows, dtype=int)
    cols = np.asarray(cols, dtype=int)
    values = np.asarray(values, dtype=float)
    if n <= DENSE_LIMIT:
        return negative_eigenvalues_dense(_dense(n, rows, cols, values))
    # border: trailing unknowns whose rows reach far outside the band
    offsets = np.abs(rows - cols)
    reach = np.zeros(n, dtype=int)
    np.maximum.at(reach, rows, offsets)
    band_limit = 8
    border = 0
    while border < min(n, 4) and reach[n - 1 - border] > band_limit:
        border += 1
    nb = n - border
    inside = (rows < nb) & (cols < nb)
    half = int(np.max(offsets[inside])) if np.any(inside) else 0
    if half > band_limit:
        return negative_eigenvalues_dense(_dense(n, rows, cols, values))
    band = np.zeros((nb + half + 1, half + 1))  # band[i, k] = A[i, i + k]
    upper = inside & (cols >= rows)
    np.add.at(band, (rows[upper], cols[upper] - rows[upper]), values[upper])
    side = np.zeros((nb + half + 1, border))
    edge = (rows < nb) & (cols >= nb)
    np.add.at(side, (rows[edge], cols[edge] - nb), values[edge])
    corner = np.zeros((border, border))
    last = (rows >= nb) & (cols >= nb)
    np.add.at(corner, (rows[last] - nb, cols[last] - nb), values[last])
    scale = float(np.max(np.abs(values))) if values.size else 1.0
    negatives = 0
    for i in range(nb):
        d = band[i, 0]
        if abs(d) <= 1e-12 * scale:
            return negative_eigenvalues_dense(_dense(n, rows, cols, values))
        if d < 0:
            negatives += 1
        row = band[i, 1:].copy()
        l = row / d
        for k in range(1, half + 1):
            if l[k - 1] != 0.0:
                band[i + k, : half + 1 - k] -= l[k - 1] * row[k - 1 :]
        if border:
            srow = side[i].copy()
            side[i + 1 : i + half + 1] -= np.outer(l, srow)
            corner -= np.outer(srow, srow) / d
    if border:
        negatives += negative_eigenvalues_dense(corner)
    return negatives
