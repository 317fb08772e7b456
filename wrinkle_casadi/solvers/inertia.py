"""Inertia of a sparse symmetric Jacobian from CasADi's sparse ``LDL^T`` (``ldl`` linsol).

The count of negative eigenvalues is the count of negative pivots of ``L D L^T``
(Sylvester's law of inertia), whatever the ordering.  CasADi's ``ldl`` factorises
without numerical pivoting, so each factorisation is checked: if a pivot is zero (rank
below the size), or the factorisation does not solve a test system to a small backward
error (growth from a tiny pivot near a critical point), the count comes from
:func:`wrinkle_casadi.results.stability.count_negative_eigenvalues` instead (banded
``LDL^T`` with a tiny-pivot test, then dense eigenvalues).  The factorisation costs
about 0.03 ms at ``N = 400``, against about 4 ms for the NumPy banded one.

>>> import casadi as ca
>>> negative_eigenvalues(ca.DM([[2.0, 1.0], [1.0, -3.0]]))
1
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..results.stability import count_negative_eigenvalues

BACKWARD_ERROR = 1e-10
_FACTORISATIONS: dict = {}  # (shape, sparsity hash) -> Linsol, symbolically factorised


def _linsol(matrix: ca.DM) -> ca.Linsol:
    sparsity = matrix.sparsity()
    key = (matrix.size1(), matrix.nnz(), sparsity.hash())
    solver = _FACTORISATIONS.get(key)
    if solver is None or solver.sparsity() != sparsity:
        if len(_FACTORISATIONS) > 32:
            _FACTORISATIONS.clear()
        solver = ca.Linsol("inertia", "ldl", sparsity)
        solver.sfact(matrix)
        _FACTORISATIONS[key] = solver
    return solver


def negative_eigenvalues(matrix: ca.DM) -> int:
    """Number of negative eigenvalues of the symmetric sparse ``matrix`` (a ``DM``)."""
    n = matrix.size1()
    values = np.array(matrix.nonzeros())
    if n == 0:
        return 0
    if n < 8 or not np.all(np.isfinite(values)):
        return _fallback(matrix)
    solver = _linsol(matrix)
    try:
        solver.nfact(matrix)
        if solver.rank(matrix) < n:
            return _fallback(matrix)
        rhs = ca.DM(np.cos(np.arange(n)) + 2.0)  # a fixed test vector with no zero entries
        x = solver.solve(matrix, rhs)
    except RuntimeError:
        return _fallback(matrix)
    # in NumPy: CasADi's norm_inf skips NaN entries
    solution, residual = np.array(x).ravel(), np.array(ca.mtimes(matrix, x) - rhs).ravel()
    if not (np.all(np.isfinite(solution)) and np.all(np.isfinite(residual))):
        return _fallback(matrix)
    # the matrix's entries are finite (checked above); its infinity norm, the largest
    # absolute row sum, in NumPy from the nonzeros (a CasADi norm of a DM costs ~1 ms at N = 400)
    rows = _rows(matrix.sparsity())
    norm = float(np.max(np.bincount(rows, np.abs(values), minlength=n)))
    scale = norm * float(np.max(np.abs(solution))) + float(np.max(np.abs(np.array(rhs))))
    if float(np.max(np.abs(residual))) > BACKWARD_ERROR * scale:
        return _fallback(matrix)
    return int(solver.neig(matrix))


_ROWS: dict = {}  # sparsity hash -> row index of each nonzero


def _rows(sparsity: ca.Sparsity) -> np.ndarray:
    key = (sparsity.size1(), sparsity.nnz(), sparsity.hash())
    rows = _ROWS.get(key)
    if rows is None:
        if len(_ROWS) > 32:
            _ROWS.clear()
        rows = _ROWS[key] = np.asarray(sparsity.row(), dtype=np.intp)
    return rows


def _fallback(matrix: ca.DM) -> int:
    rows, cols = matrix.sparsity().get_triplet()
    return count_negative_eigenvalues(matrix.size1(), np.array(rows), np.array(cols), np.array(matrix.nonzeros()))
