"""The discrete gas-pressure residual written by hand in NumPy (Mooney-Rivlin, exact switching).

An implementation independent of CasADi, used as the baseline of the benchmarks
(``scripts/benchmark.py``, with SciPy's solvers) and, in the tests, as a check of the
symbolic residual.  Derivatives are derived by hand in ``docs/theory.md`` sections 3, 4, 5 and 10::

    dU_e/dq = 2 pi h_e dZ (W_R,1 dlambda1/dq + W_R,2 dlambda2/dq)
    dlambda1/dq = (-dr, -dz, dr, dz) / (lambda1 dZ^2),   dlambda2/dq = (1/2, 0, 1/2, 0)
    dV_e/dq = pi/3 (dz (2 r0 + r1), -(r0^2 + r0 r1 + r1^2), dz (r0 + 2 r1), r0^2 + r0 r1 + r1^2)
"""

from __future__ import annotations

import numpy as np

from .model.names import TIE


def relaxed_derivatives(l1: np.ndarray, l2: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """``(dW_R/dl1, dW_R/dl2)`` of the Mooney-Rivlin relaxed energy (the table of ``docs/theory.md`` section 5)."""
    tense = (l2 * l2 * l1 >= 1 - TIE) & (l1 * l1 * l2 >= 1 - TIE)
    hoop = ~tense & (l1 > 1) & (l2 * l2 * l1 < 1)
    meridional = ~tense & ~hoop & (l2 > 1) & (l1 * l1 * l2 < 1)
    w1 = np.zeros_like(l1)
    w2 = np.zeros_like(l1)
    a, b = l1[tense], l2[tense]
    w1[tense] = 2 * (a - a**-3 * b**-2) * (1 + alpha * b**2)
    w2[tense] = 2 * (b - b**-3 * a**-2) * (1 + alpha * a**2)
    a = l1[hoop]
    w1[hoop] = 2 * (a - a**-2) * (1 + alpha / a)
    b = l2[meridional]
    w2[meridional] = 2 * (b - b**-2) * (1 + alpha / b)
    return w1, w2


def gas_residual(x: np.ndarray, pressure: float, *, grid: np.ndarray, thickness: np.ndarray, alpha: float,
                 bottom_radius: float, top_radius: float, top_position: float) -> np.ndarray:
    """Residual of the clamped membrane under gas pressure; ``x`` the interior ``r_i, z_i``."""
    n = grid.size - 1
    q = np.empty(2 * (n + 1))
    q[0], q[1], q[2 : 2 * n], q[2 * n], q[2 * n + 1] = bottom_radius, 0.0, x, top_radius, top_position
    r, z = q[0::2], q[1::2]
    dZ = np.diff(grid)
    dr, dz = np.diff(r), np.diff(z)
    l1 = np.hypot(dr, dz) / dZ
    l2 = 0.5 * (r[:-1] + r[1:])
    w1, w2 = relaxed_derivatives(l1, l2, alpha)
    scale = 2 * np.pi * thickness * dZ
    a1 = scale * w1 / (l1 * dZ**2)
    g = np.empty((4, n))
    g[0] = -a1 * dr + scale * w2 * 0.5
    g[1] = -a1 * dz
    g[2] = a1 * dr + scale * w2 * 0.5
    g[3] = a1 * dz
    s = r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2
    g[0] -= pressure * np.pi * dz * (2 * r[:-1] + r[1:]) / 3
    g[1] -= pressure * -np.pi * s / 3
    g[2] -= pressure * np.pi * dz * (r[:-1] + 2 * r[1:]) / 3
    g[3] -= pressure * np.pi * s / 3
    nodal = np.zeros((2, n + 1))
    nodal[:, :-1] += g[0:2]
    nodal[:, 1:] += g[2:4]
    return nodal[:, 1:n].T.ravel()


def gas_volume(x: np.ndarray, *, grid: np.ndarray, bottom_radius: float, top_radius: float,
               top_position: float) -> float:
    """Frustum volume of the state ``x``."""
    n = grid.size - 1
    q = np.empty(2 * (n + 1))
    q[0], q[1], q[2 : 2 * n], q[2 * n], q[2 * n + 1] = bottom_radius, 0.0, x, top_radius, top_position
    r, z = q[0::2], q[1::2]
    return float(np.sum(np.pi * np.diff(z) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2) / 3))
