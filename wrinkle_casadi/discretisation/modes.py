r"""Non-axisymmetric stability: the second variation ``K_n`` per circumferential wave number.

About an axisymmetric equilibrium, the perturbation
``(a cos nT, b sin nT, c cos nT)(Z)`` with ``a, b, c`` piecewise linear on the nodes and
zero at both end rings (the rigid disks) has the energy ``1/2 q^T K_n q``, with ``q`` the
nodal ``(a, b, c)`` of the interior nodes, node by node.  Each term of the potential
gives its second variation at its element rule (:mod:`wrinkle_casadi.model.variations`:
the membrane at the element midpoint, the gas and fluid at two Gauss points), integrated
over the angle exactly, so that

    K_n = K_A + n K_B + n^2 K_C          (n >= 1)

with the three matrices from one SX element kernel in which ``n`` is a symbol.  The
kernel is mapped over the elements and the element matrices (6 x 6, symmetric) are
added into LAPACK upper band storage (half-bandwidth 5).  A state is stable against
wave number ``n`` when ``K_n`` is positive definite: a banded Cholesky factorisation of
``M^-1/2 K_n M^-1/2 + tau I`` (``M`` the lumped reference-area mass, ``tau`` a rounding
tolerance, so that the zero stiffness of slack elements counts as neutral, not
unstable).  The lowest eigenvalue of the pencil ``(K_n, M)`` and its mode come from
LAPACK's banded eigensolver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError
from ..model.names import MAX_MODES
from ..model.variations import Fields
from .buffered import BufferedCall
from .problem import Problem

HALF_BAND = 5  # three unknowns a node: an element couples unknowns at most 5 apart
GAUSS = (0.5 - 0.5 / math.sqrt(3.0), 0.5 + 0.5 / math.sqrt(3.0))
TOLERANCE = 1e-10  # the shift tau, relative to the largest diagonal entry of M^-1/2 K M^-1/2
PAIRS = tuple((k, l) for l in range(6) for k in range(l + 1))  # upper triangle of an element matrix


def check_modes(value: Any) -> int:
    """``value`` as a number of wave numbers to check: an integer in ``0 .. MAX_MODES``.

    Raises :class:`~wrinkle_casadi.errors.InputError` naming the value otherwise.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value <= MAX_MODES:
        raise InputError(f"modes must be an integer from 0 (axisymmetric only) to {MAX_MODES}, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class ModeCheck:
    """The stability of one state against the wave numbers ``1 .. n_max``.

    Attributes
    ----------
    modes_checked : int
        ``n_max``.
    unstable_wave_numbers : tuple of int
        Every ``n`` whose ``K_n`` is not positive definite.
    lowest_eigenvalues : tuple of (int, float)
        ``(n, lowest eigenvalue of (K_n, M))`` for each checked ``n`` (empty when they
        were not asked for).
    mode : dict or None
        The critical mode: ``{"n", "a", "b", "c"}`` at the nodes (zero at the ends),
        normalised to a largest component of 1.
    reason : str or None
        Why no ``K_n`` could be assembled (a second variation that is not finite at a
        singular state); the state is then not reported stable.
    """

    modes_checked: int
    unstable_wave_numbers: tuple[int, ...]
    lowest_eigenvalues: tuple[tuple[int, float], ...] = ()
    mode: dict | None = field(default=None, compare=False)
    reason: str | None = None

    @property
    def critical_wave_number(self) -> int | None:
        """The smallest unstable ``n``, or ``None`` when every checked mode is stable."""
        return self.unstable_wave_numbers[0] if self.unstable_wave_numbers else None

    @property
    def stable(self) -> bool:
        return not self.unstable_wave_numbers and self.reason is None

    def to_dict(self) -> dict[str, Any]:
        return {"modes_checked": self.modes_checked, "critical_wave_number": self.critical_wave_number,
                "unstable_wave_numbers": list(self.unstable_wave_numbers),
                "lowest_eigenvalues": [{"n": n, "eigenvalue": value} for n, value in self.lowest_eigenvalues],
                "reason": self.reason}


def lowest_vector(band: np.ndarray, value: float, iterations: int = 4) -> np.ndarray:
    """The eigenvector of the symmetric banded matrix (upper storage) for its lowest ``value``.

    Inverse iteration with the shift just below ``value`` (banded LU solves).
    """
    from scipy.linalg import solve_banded  # SciPy loads only when modes are checked

    u = HALF_BAND
    size = band.shape[1]
    full = np.zeros((2 * u + 1, size))
    full[: u + 1] = band  # upper part, as solve_banded stores it
    for row in range(1, u + 1):  # the lower part: entry (j + row, j) = entry (j, j + row)
        full[u + row, : size - row] = band[u - row, row:]
    shift = value - 1e-8 * max(abs(value), float(np.max(np.abs(band[u]))))
    full[u] -= shift
    v = np.ones(size) + 0.5 * (-1.0) ** np.arange(size)
    for _ in range(iterations):
        v = solve_banded((u, u), full, v)
        v /= np.linalg.norm(v)
    return v


class ModeAnalysis:
    """``K_A, K_B, K_C`` of a problem's states, and the stability of each wave number.

    Parameters
    ----------
    problem : Problem
        The discrete problem; its terms give the second variations.
    """

    def __init__(self, problem: Problem):
        self.problem = problem
        n_el = problem.elements
        self.size = 3 * (n_el - 1)
        lengths = problem.element_lengths
        # lumped reference area of each interior node, 2 pi (dZ_left + dZ_right) / 2, for a, b, c
        self.mass = np.repeat(math.pi * (lengths[:-1] + lengths[1:]), 3)
        self._scale = 1.0 / np.sqrt(self.mass)
        kernel = self.kernel()
        nodes = ca.MX.sym("nodes", 2 * (n_el + 1))
        params = ca.MX.sym("parameters", problem.parameter_size)
        scalars, _ = problem._scalars(params)
        r, z = nodes[0::2].T, nodes[1::2].T
        dz, uniform = problem._lengths()
        out = kernel.map("elements", "serial", n_el, [5, 6] if uniform else [6], [])(
            r[:, :n_el], z[:, :n_el], r[:, 1:], z[:, 1:], params[problem.parameter_layout["thickness"]].T, dz, scalars)
        self.function = ca.Function("mode_coefficients", [nodes, params], [ca.densify(ca.vertcat(*out))],
                                    ["nodes", "parameters"], ["coefficients"])
        evaluated = self.function
        if problem.compiled:  # with the problem's kernels: compiled C, cached on disk
            from .compiled import compiled

            evaluated = compiled([self.function])[self.function.name()]
        self._call = BufferedCall(evaluated)

    def kernel(self, zero: bool = False) -> ca.Function:
        """The element kernel: the upper triangles (21 entries each) of ``K_A, K_B, K_C``.

        With ``zero``, the single matrix ``K_0`` of the axisymmetric perturbation
        (``T``-integrals ``2 pi`` for cos parts and 0 for sin parts).
        """
        problem = self.problem
        symbols = problem._element_symbols()
        r0, z0, r1, z1, h, dz, vector = symbols
        scalars = {name: vector[k] for k, name in enumerate(problem.scalar_names)}
        n = ca.SX.sym("n")
        q = ca.SX.sym("q", 6)  # a0, b0, c0, a1, b1, c1
        total = 0
        for term in problem.terms:
            points = (0.5,) if term.variation_rule == "midpoint" else GAUSS
            weight = dz / len(points)
            for s in points:
                def at(v0, v1):
                    return (1 - s) * v0 + s * v1

                r, z, rz, zz = at(r0, r1), at(z0, z1), (r1 - r0) / dz, (z1 - z0) / dz
                a, b, c = at(q[0], q[3]), at(q[1], q[4]), at(q[2], q[5])
                az, bz, cz = (q[3] - q[0]) / dz, (q[4] - q[1]) / dz, (q[5] - q[2]) / dz
                base = Fields((r, 0, z), (rz, 0, zz), (0, r, 0), h)
                cos_part = Fields((a, 0, c), (az, 0, cz), (0, a + n * b, 0))
                sin_part = Fields((0, b, 0), (0, bz, 0), (-(n * a + b), 0, -n * c))
                if zero:
                    total = total + weight * 2 * math.pi * term.second_variation(base, cos_part, scalars)
                else:
                    total = total + weight * math.pi * (term.second_variation(base, cos_part, scalars)
                                                        + term.second_variation(base, sin_part, scalars))
        # the energy is 1/2 q' K q, and the second variation q' K q: K is half its Hessian
        matrix = 0.5 * ca.hessian(total, q)[0]
        at = [ca.substitute(matrix, n, ca.SX(value)) for value in (0, 1, 2)]
        if zero:
            return ca.Function("mode_kernel_zero", symbols, [at[0][k, l] for k, l in PAIRS])
        # K(n) is quadratic in n: its coefficients from n = 0, 1, 2
        coefficient_a = at[0]
        coefficient_c = (at[2] - 2 * at[1] + at[0]) / 2
        coefficient_b = at[1] - at[0] - coefficient_c
        outputs = [m[k, l] for m in (coefficient_a, coefficient_b, coefficient_c) for k, l in PAIRS]
        return ca.Function("mode_kernel", symbols, outputs)

    # ------------------------------------------------------------------ assembly
    def band(self, values: np.ndarray) -> np.ndarray:
        """Upper band storage over the interior unknowns from element upper triangles ``(21, N)``."""
        n_el = self.problem.elements
        full = np.zeros((HALF_BAND + 1, 3 * (n_el + 1)))
        for index, (k, l) in enumerate(PAIRS):
            # element e couples global unknowns 3 e + k and 3 e + l (k <= l)
            full[HALF_BAND + k - l, l : 3 * n_el + l : 3] += values[index]
        return full[:, 3 : 3 * n_el]  # the end rings stay on their disks

    def coefficients(self, nodes: np.ndarray, parameters: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(K_A, K_B, K_C)`` in upper band storage at the state ``nodes`` (node-interleaved r, z)."""
        values = self._call(np.asarray(nodes, dtype=float), np.asarray(parameters, dtype=float))[0]
        values = values.reshape(self.problem.elements, 3 * len(PAIRS)).T  # column-major (63, N)
        return tuple(self.band(values[k * len(PAIRS) : (k + 1) * len(PAIRS)]) for k in range(3))  # type: ignore

    def scaled(self, band: np.ndarray) -> np.ndarray:
        """``M^-1/2 K M^-1/2`` in band storage."""
        out = band.copy()
        d = self._scale
        for row in range(HALF_BAND + 1):
            offset = HALF_BAND - row  # entry (j - offset, j)
            out[row, offset:] *= d[: d.size - offset] * d[offset:]
        return out

    def check(self, nodes: np.ndarray, parameters: np.ndarray, n_max: int, eigenvalues: bool = False,
              mode: bool = False) -> ModeCheck:
        """Stability against ``n = 1 .. n_max`` at the state ``nodes`` under ``parameters``.

        A state where the second variation is not finite (a singular branch of the energy)
        gets the named ``reason`` for every ``n`` and is not stable; no eigenvalue is
        reported for it.
        """
        coefficients = self.coefficients(nodes, parameters)
        bad = np.flatnonzero(~np.all(np.isfinite(np.concatenate(coefficients)), axis=0))
        if bad.size:
            columns = bad // 3 + 1  # interior nodes
            return ModeCheck(n_max, (), reason=f"K_n is not finite at nodes {int(columns.min())}..{int(columns.max())} "
                             "(a singular state of the energy): not assembled for any n")
        from scipy.linalg import eig_banded  # SciPy loads only when modes are checked
        from scipy.linalg.lapack import dpbtrf

        a, b, c = (np.asfortranarray(self.scaled(m)) for m in coefficients)
        unstable, lowest = [], []
        critical_vector = None
        work = np.empty_like(a, order="F")  # K_n, overwritten by its factor
        for n in range(1, n_max + 1):
            np.multiply(c, float(n * n), out=work)
            work += a
            work += n * b
            diagonal = work[HALF_BAND]
            diagonal += TOLERANCE * max(float(np.max(np.abs(diagonal))), 1e-300)
            _, info = dpbtrf(work, lower=0, overwrite_ab=1)
            if info != 0:
                unstable.append(n)
            want_mode = mode and info != 0 and critical_vector is None
            if eigenvalues or want_mode:
                k = a + n * b + n * n * c
                value = float(eig_banded(k, lower=False, eigvals_only=True, select="i", select_range=(0, 0))[0])
                if eigenvalues:
                    lowest.append((n, value))
                if want_mode:
                    critical_vector = (n, lowest_vector(k, value) * self._scale)
        shape = None
        if critical_vector is not None:
            n, v = critical_vector
            v = v / v[np.argmax(np.abs(v))]
            zero = np.zeros(1)
            shape = {"n": n, "a": np.concatenate([zero, v[0::3], zero]), "b": np.concatenate([zero, v[1::3], zero]),
                     "c": np.concatenate([zero, v[2::3], zero])}
        return ModeCheck(n_max, tuple(unstable), tuple(lowest), shape)
