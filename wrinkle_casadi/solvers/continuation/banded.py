"""The bordered Newton step by banded elimination, generated as one compiled call.

The bordered Jacobian of a path step is

.. math::

    J_b = \\begin{pmatrix} K & c & d_x \\\\ c^T & k & d_\\xi \\\\ w_x^T & w_\\xi & w_\\lambda \\end{pmatrix},

with ``K`` the banded block of the nodal unknowns (half-width 3), ``c``, ``k`` the border
column and corner of a control's own unknown ``xi`` (volume controls; absent otherwise),
``d = dR/dload`` and ``w`` the weighted tangent of the arclength row.  The step solves
``J_b delta = G`` by block elimination (the bordering algorithm): ``K X = [R_x, c, d_x]``
by an ``L U`` factorisation of the band without pivoting, then the 1 x 1 or 2 x 2 Schur
complement for ``(delta_xi, delta_load)``.  The elimination is a CasADi ``fold`` of one
SX column step, so the whole step (the Hessian kernel, the factorisation, the update and
the residual at the new iterate) is one call of generated C.

Without pivoting, a pivot of ``K`` can be tiny where a leading block of ``K`` is nearly
singular, and ``K`` itself is singular at limit and bifurcation points.  The step is
therefore only a fast path: the caller judges every iterate by its residual in NumPy
and falls back to the sparse LU of the whole bordered matrix where the fast path fails.

>>> import numpy as np
>>> band = np.zeros((7, 5)); band[3] = 4.0; band[2, 1:] = 1.0; band[4, :-1] = 1.0
>>> dense = np.diag(np.full(5, 4.0)) + np.diag(np.ones(4), 1) + np.diag(np.ones(4), -1)
>>> k, r = ca.MX.sym("band", 7, 5), ca.MX.sym("rhs", 5)
>>> x = np.asarray(ca.Function("solve", [k, r], [band_solve(k, r)])(band, np.arange(5.0)))
>>> bool(np.allclose(dense @ x.ravel(), np.arange(5.0)))
True
"""

from __future__ import annotations

import casadi as ca

from ...discretisation.problem import HALF_BAND as HALF  # the band of K: node-by-node unknowns


def elimination_step(rhs: int, half: int = HALF) -> ca.Function:
    """One column of the banded ``L U`` of ``K`` without pivoting, with ``rhs`` right-hand sides.

    The state is the trailing ``half x half`` window of rows and columns ``j .. j+half-1``
    (after eliminating the unknowns before ``j``, column-major) and those rows of the
    right-hand sides.  The input is the untouched column ``j + half`` (rows ``j .. j+half``),
    row ``j + half`` left of the diagonal (columns ``j .. j+half-1``) and that row of the
    right-hand sides.  Unknown ``j`` is eliminated with the pivot ``d_j``; the outputs are
    the next state and ``d_j``, the row ``U[j, j+1 .. j+half]`` and the eliminated
    right-hand sides of row ``j``.
    """
    b = half
    window = ca.SX.sym("window", b * b)
    lower = ca.SX.sym("rows", b * rhs)
    column = ca.SX.sym("column", b + 1)
    row = ca.SX.sym("row", b)
    new_rhs = ca.SX.sym("rhs", rhs)

    def w(p: int, q: int) -> ca.SX:  # the (b+1) x (b+1) window of rows and columns j .. j+b
        if p < b and q < b:
            return window[p + b * q]
        if q == b:
            return column[p]
        return row[q]

    def z(p: int, k: int) -> ca.SX:
        return lower[p + b * k] if p < b else new_rhs[k]

    pivot = w(0, 0)
    multipliers = [w(p, 0) / pivot for p in range(1, b + 1)]
    updated = [w(p, q) - multipliers[p - 1] * w(0, q) for q in range(1, b + 1) for p in range(1, b + 1)]
    eliminated = [z(p, k) - multipliers[p - 1] * z(0, k) for k in range(rhs) for p in range(1, b + 1)]
    return ca.Function(f"band_elimination_{rhs}", [ca.vertcat(window, lower), ca.vertcat(column, row, new_rhs)],
                       [ca.vertcat(*updated, *eliminated), ca.vertcat(pivot, *(w(0, q) for q in range(1, b + 1)),
                                                                     *(z(0, k) for k in range(rhs)))])


def substitution_step(rhs: int, half: int = HALF) -> ca.Function:
    """One row of the back substitution: ``x_j = (z_j - U[j, j+1..j+half] x_{j+1..j+half}) / d_j``.

    The state holds ``x_{j+1} .. x_{j+half}`` (each with ``rhs`` entries); the input is
    what :func:`elimination_step` put out for row ``j``; the outputs are the next state
    and ``x_j``.
    """
    b = half
    state = ca.SX.sym("x", b * rhs)
    factor = ca.SX.sym("factor", 1 + b + rhs)
    pivot, u, z = factor[0], factor[1 : 1 + b], factor[1 + b :]
    x = [(z[k] - sum(u[q] * state[q + b * k] for q in range(b))) / pivot for k in range(rhs)]
    shifted = [x[k] if q == 0 else state[q - 1 + b * k] for k in range(rhs) for q in range(b)]
    return ca.Function(f"band_substitution_{rhs}", [state, factor], [ca.vertcat(*shifted), ca.vertcat(*x)])


def band_solve(band: ca.MX, rhs: ca.MX, half: int = HALF) -> ca.MX:
    """``K^-1 rhs`` for ``K`` in band storage ``band[half + d, j] = K[j + d, j]``, without pivoting.

    Parameters
    ----------
    band : casadi.MX
        ``(2 half + 1) x n``, entries outside the matrix zero.
    rhs : casadi.MX
        ``n x m``.
    half : int
        The half-width of the band.

    Returns
    -------
    casadi.MX
        ``n x m``; not finite where a pivot is zero.
    """
    b, n, m = half, band.size2(), rhs.size2()
    # b dummy unknowns (identity) before and after the matrix: every step sees a full window
    dummy = ca.MX(ca.DM([[1.0 if d == b else 0.0 for _ in range(b)] for d in range(2 * b + 1)]))
    padded = ca.horzcat(dummy, band, dummy)
    steps = n + b
    upper = padded[: b + 1, b : b + steps]  # column j + b, rows j .. j + b
    left = ca.vertcat(*(padded[2 * b - q, q : q + steps] for q in range(b)))  # row j + b, columns j .. j + b - 1
    right = ca.horzcat(rhs.T, ca.MX.zeros(m, b))  # the right-hand sides of rows j + b
    start = ca.vertcat(ca.MX(ca.DM.eye(b).reshape((b * b, 1))), ca.MX.zeros(b * m))
    factors = elimination_step(m, b).mapaccum("band_eliminate", steps)(start, ca.vertcat(upper, left, right))[1]
    order = list(range(steps - 1, -1, -1))
    x = substitution_step(m, b).mapaccum("band_substitute", steps)(ca.MX.zeros(b * m), factors[:, order])[1]
    return x[:, order][:, b:].T


def bordered_step(problem, control, name: str) -> ca.Function | None:
    """``step(u, data) -> (u_next, G(u_next))``: one Newton step of the bordered system, or ``None``.

    ``u = (y, load)`` and ``data`` as for the corrector
    (:meth:`~wrinkle_casadi.solvers.continuation.corrector.Corrector.data`); ``G`` is the
    bordered residual ``(R, arc)``.  ``None`` for a system without the band storage of a
    :class:`~wrinkle_casadi.discretisation.problem.Problem`.
    """
    band_tangent = getattr(problem, "band_tangent_function", None)
    symbolic = getattr(problem, "symbolic_functions", None)
    if band_tangent is None or symbolic is None:
        return None
    tangent_system, residual = band_tangent(control), symbolic(control)[0]
    n, m = residual.size1_in(0), problem.parameter_size
    u = ca.MX.sym("u", n + 1)
    data = ca.MX.sym("data", 2 * m + 3 * (n + 1) + 1)
    base, direction = data[:m], data[m : 2 * m]
    anchor = data[2 * m : 2 * m + n + 1]
    weighted = data[2 * m + n + 1 : 2 * m + 2 * (n + 1)] * data[2 * m + 2 * (n + 1) : 2 * m + 3 * (n + 1)]
    ds = data[-1]
    band, border, corner, r, d = tangent_system(u[:n], base + u[n] * direction, direction)
    arc = ca.dot(weighted, u - anchor) - ds
    nx = band.size2()
    own = n - nx  # 1 with a control's own unknown (the border), else 0
    columns = [r[:nx], d[:nx]] + ([border] if own else [])
    x = band_solve(band, ca.horzcat(*columns))
    x_r, x_d = x[:, 0], x[:, 1]
    w_x = weighted[:nx]
    if own:  # the 2 x 2 Schur complement of (xi, load), by Cramer's rule
        x_c = x[:, 2]
        s11, s12 = corner - ca.dot(border, x_c), d[nx] - ca.dot(border, x_d)
        s21, s22 = weighted[nx] - ca.dot(w_x, x_c), weighted[n] - ca.dot(w_x, x_d)
        t1, t2 = r[nx] - ca.dot(border, x_r), arc - ca.dot(w_x, x_r)
        det = s11 * s22 - s12 * s21
        d_xi, d_load = (t1 * s22 - s12 * t2) / det, (s11 * t2 - s21 * t1) / det
        delta = ca.vertcat(x_r - x_c * d_xi - x_d * d_load, d_xi, d_load)
    else:
        d_load = (arc - ca.dot(w_x, x_r)) / (weighted[n] - ca.dot(w_x, x_d))
        delta = ca.vertcat(x_r - x_d * d_load, d_load)
    new = u - delta
    g_new = ca.vertcat(residual(new[:n], base + new[n] * direction), ca.dot(weighted, new - anchor) - ds)
    return ca.Function(name, [u, data], [new, g_new], ["u", "data"], ["next", "residual"])
