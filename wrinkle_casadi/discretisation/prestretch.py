r"""The pre-stretched state: stage 1 (``docs/theory.md`` section 8).

``relaxed`` (default): every section carries the same axial force per unit undeformed
circumference, ``h_e Wbar'(lambda1_e) = tau``, with ``tau`` chosen so that
``sum lambda1_e dZ_e = delta L``.  The membrane is a straight cylinder of radius
``Af = min_e lambda1_e^-1/2``; it is an exact equilibrium of the discrete relaxed model at
zero pressure (less stretched elements are hoop-wrinkled, the most stretched one sits on
the tense boundary where ``dW/dl2 = 0``).  Uniform thickness gives ``lambda1 = delta``,
``Af = delta^-1/2``.

``standard``: the standard energy is minimised with both end radii free, ``z_0 = 0`` and
``z_N = delta L``, by Newton steps in ``delta`` from the undeformed state; the disks take
the end radii found.

In both modes the inflation starts from the zero-load equilibrium of the case's own energy
with those end radii (for ``relaxed`` that is the state above; for ``standard`` with the
relaxed energy it is one more Newton solve).  ``force`` is the axial force on the top
disk in that state, the default dead load of the ``axial-force`` end condition.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import ConvergenceError
from ..model.material import uniaxial_energy
from .problem import Problem


@dataclass(frozen=True)
class PrestretchedState:
    """Stage-1 result: nodal positions and the quantities the inflation needs.

    Attributes
    ----------
    nodes : numpy.ndarray
        Node-interleaved ``[r_0, z_0, ..., r_N, z_N]``.
    force : float
        The axial force on the top disk.
    tension : float or None
        ``tau``, the force per unit undeformed circumference (relaxed mode).
    mode : {"relaxed", "standard"}
        How the state was found.
    """

    nodes: np.ndarray  # node-interleaved [r_0, z_0, ..., r_N, z_N]
    force: float  # axial force on the top disk
    tension: float | None  # tau of the uniform-tension construction (relaxed mode, not re-equilibrated by a support)
    mode: str

    @property
    def bottom_radius(self) -> float:
        """The radius ``r_0`` of the bottom disk."""
        return float(self.nodes[0])

    @property
    def top_radius(self) -> float:
        """The radius ``r_N`` of the top disk."""
        return float(self.nodes[-2])

    @property
    def top_position(self) -> float:
        """The height ``z_N`` of the top disk."""
        return float(self.nodes[-1])

    @property
    def volume(self) -> float:
        """Frustum volume of the state."""
        r, z = self.nodes[0::2], self.nodes[1::2]
        return float(np.sum(np.pi * np.diff(z) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2) / 3))


def _uniaxial_force(material, parameters) -> ca.Function:
    """``l -> (Wbar'(l), Wbar''(l))`` for one material (called on NumPy arrays)."""
    stretch = ca.SX.sym("l")
    wbar = uniaxial_energy(material, stretch, *parameters)
    force = ca.gradient(wbar, stretch)
    return ca.Function("uniaxial_force", [stretch], [force, ca.gradient(force, stretch)])


def natural_stretch_for_tension(force: ca.Function, thickness: np.ndarray, tau: float,
                                guess: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve ``h Wbar'(l) = tau`` element by element (vectorised Newton, ``l >= 1``).

    ``Wbar'`` increases from 0 at ``l = 1``, so each equation has one root ``l >= 1``.

    Parameters
    ----------
    force : casadi.Function
        ``l -> (Wbar'(l), Wbar''(l))`` of the material.
    thickness : numpy.ndarray
        ``h`` of each element.
    tau : float
        The tension.
    guess : numpy.ndarray
        First stretches.

    Returns
    -------
    stretches : numpy.ndarray
        ``l`` of each element.
    rates : numpy.ndarray
        ``dl/dtau = 1/(h Wbar''(l))``.

    Raises
    ------
    ConvergenceError
        If a residual stays above ``1e-12 max(tau, 1)``.
    """
    stretch = np.maximum(np.asarray(guess, dtype=float), 1.0)
    for _ in range(100):
        f, df = (np.asarray(v).ravel() for v in force(stretch[None, :]))
        step = (thickness * f - tau) / (thickness * df)
        stretch = np.maximum(stretch - step, 1.0 + 0.5 * (stretch - 1.0))
        if np.max(np.abs(step)) < 1e-15 * np.max(stretch):
            break
    f, df = (np.asarray(v).ravel() for v in force(stretch[None, :]))
    if np.max(np.abs(thickness * f - tau)) > 1e-12 * max(tau, 1.0):
        raise ConvergenceError(f"natural stretch of the pre-stretch did not converge (tau = {tau:g})")
    return stretch, 1.0 / (thickness * df)


def uniform_tension_stretches(problem: Problem) -> tuple[np.ndarray, float]:
    """Solve ``h_e Wbar'(l_e) = tau``, ``sum l_e dZ_e = delta L`` for ``(l_e, tau)``.

    A scalar Newton iteration on ``tau`` (``sum l_e(tau) dZ_e`` increases with ``tau``),
    safeguarded by bisection, with the element stretches solved for each ``tau``.

    Parameters
    ----------
    problem : Problem
        The problem (its case, thickness and element lengths).

    Returns
    -------
    stretches : numpy.ndarray
        ``l_e`` (ones for ``delta = 1``).
    tau : float
        The tension (0 for ``delta = 1``).

    Raises
    ------
    ConvergenceError
        If the iteration does not reach ``1e-13`` relative in 200 steps, or an element's
        stretch does not converge.
    """
    case = problem.case
    n = problem.elements
    target = case.delta * case.aspect
    if case.delta == 1.0:
        return np.ones(n), 0.0
    force = _uniaxial_force(case.material, case.material.parameter_values())
    h, dz = problem.thickness, problem.element_lengths
    tau = float(np.mean(h) * np.asarray(force(case.delta)[0]).item())
    low, high = 0.0, np.inf
    stretch = np.full(n, case.delta)
    for _ in range(200):
        stretch, rate = natural_stretch_for_tension(force, h, tau, stretch)
        excess = float(np.dot(stretch, dz)) - target
        if abs(excess) <= 1e-13 * target:
            return stretch, tau
        if excess > 0:
            high = min(high, tau)
        else:
            low = max(low, tau)
        step = tau - excess / float(np.dot(rate, dz))
        tau = step if low < step < high else (0.5 * (low + high) if np.isfinite(high) else 2 * tau)
    raise ConvergenceError(f"uniform-tension pre-stretch did not converge for delta = {case.delta:g}")


def natural_stretches(problem: Problem, thickness: np.ndarray, tau: float, guess: np.ndarray) -> np.ndarray:
    """Solve ``h Wbar'(l) = tau`` for ``l`` at each given thickness.

    Parameters
    ----------
    problem : Problem
        The problem (its material).
    thickness : numpy.ndarray
        The thicknesses.
    tau : float
        The tension.
    guess : numpy.ndarray
        First stretches.

    Returns
    -------
    numpy.ndarray
        The stretches.

    Raises
    ------
    ConvergenceError
        If a stretch does not converge.
    """
    material = problem.case.material
    force = _uniaxial_force(material, material.parameter_values())
    return natural_stretch_for_tension(force, np.asarray(thickness, dtype=float), tau, guess)[0]


def relaxed_prestretch(problem: Problem) -> PrestretchedState:
    """The uniform-tension straight cylinder of radius ``Af = min_Z lambda1(Z)^-1/2``.

    ``Af`` is the natural width of the most stretched section of the continuous
    membrane: the minimum over the element midpoints and the nodes (for the linear law the
    thinnest section is the end ``Z = 0``, which is a node), so that ``Af`` converges at
    second order with the mesh.  Every element is then hoop-wrinkled or on the tense
    boundary, and the cylinder is an exact discrete equilibrium at zero load.

    Parameters
    ----------
    problem : Problem
        The problem of the case.

    Returns
    -------
    PrestretchedState
        The cylinder, its top force ``2 pi tau`` and ``tau``.

    Raises
    ------
    ConvergenceError
        If the uniform-tension stretches do not converge.
    """
    stretches, tau = uniform_tension_stretches(problem)
    radius = float(np.max(stretches) ** -0.5)
    if problem.case.delta > 1:
        case = problem.case
        nodal_thickness = np.asarray(case.thickness(problem.grid / case.aspect), dtype=float)
        guess = np.interp(problem.grid, problem.midpoints, stretches)
        radius = min(radius, float(np.max(natural_stretches(problem, nodal_thickness, tau, guess)) ** -0.5))
    z = np.concatenate([[0.0], np.cumsum(stretches * problem.element_lengths)])
    z[-1] = problem.case.delta * problem.case.aspect  # exact top position
    nodes = np.empty(2 * z.size)
    nodes[0::2] = radius
    nodes[1::2] = z
    return PrestretchedState(nodes, 2 * np.pi * tau, tau, "relaxed")
