r"""The pre-stretched state: stage 1 of MODEL section 6.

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
from .problem import Layout, Problem


@dataclass(frozen=True)
class PrestretchedState:
    """Stage-1 result: nodal positions and the quantities the inflation needs."""

    nodes: np.ndarray  # node-interleaved [r_0, z_0, ..., r_N, z_N]
    force: float  # axial force on the top disk
    tension: float | None  # tau, the force per unit undeformed circumference (relaxed mode)
    mode: str

    @property
    def bottom_radius(self) -> float:
        return float(self.nodes[0])

    @property
    def top_radius(self) -> float:
        return float(self.nodes[-2])

    @property
    def top_position(self) -> float:
        return float(self.nodes[-1])

    @property
    def volume(self) -> float:
        """Frustum volume of the state."""
        r, z = self.nodes[0::2], self.nodes[1::2]
        return float(np.sum(np.pi * np.diff(z) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2) / 3))


def uniform_tension_stretches(problem: Problem) -> tuple[np.ndarray, float]:
    """Solve ``h_e Wbar'(l_e) = tau``, ``sum l_e dZ_e = delta L`` for ``(l_e, tau)``."""
    case = problem.case
    n = problem.elements
    target = case.delta * case.aspect
    if case.delta == 1.0:
        return np.ones(n), 0.0
    material = case.material
    stretch = ca.SX.sym("l")
    params = ca.SX.sym("material", len(material.parameter_names))
    wbar = uniaxial_energy(material, stretch, *[params[i] for i in range(params.numel())])
    force = ca.Function("uniaxial_force", [stretch, params], [ca.gradient(wbar, stretch)])
    unknowns = ca.SX.sym("y", n + 1)
    stretches, tau = unknowns[:n], unknowns[n]
    h = ca.DM(problem.thickness)
    mat = ca.DM(material.parameter_values())
    equations = ca.vertcat(
        h * force.map(n)(stretches.T, mat).T - tau,
        (ca.dot(stretches, ca.DM(problem.element_lengths)) - target) / case.aspect,
    )
    g = ca.Function("uniform_tension", [unknowns], [equations])
    solver = ca.rootfinder("uniform_tension_solver", "newton", g,
                           {"abstol": 1e-13, "max_iter": 100, "error_on_fail": False})
    guess = np.concatenate([np.full(n, case.delta), [float(np.mean(problem.thickness * np.asarray(force(case.delta, mat)).item()))]])
    solution = np.asarray(solver(guess)).ravel()
    residual = float(np.max(np.abs(np.asarray(g(solution)))))
    if not solver.stats()["success"] or residual > 1e-10 or np.any(solution[:n] < 1):
        raise ConvergenceError(
            f"uniform-tension pre-stretch did not converge for delta = {case.delta:g} (residual {residual:.2e})"
        )
    return solution[:n], float(solution[n])


def natural_stretches(problem: Problem, thickness: np.ndarray, tau: float, guess: np.ndarray) -> np.ndarray:
    """Solve ``h Wbar'(l) = tau`` for ``l`` at each given thickness (one Newton solve)."""
    material = problem.case.material
    stretch = ca.SX.sym("l", thickness.size)
    params = ca.DM(material.parameter_values())
    wbar = uniaxial_energy(material, stretch, *[params[i] for i in range(params.numel())])
    equations = ca.DM(thickness) * ca.gradient(ca.sum1(wbar), stretch) - tau
    solver = ca.rootfinder("natural_stretch", "newton", ca.Function("natural", [stretch], [equations]),
                           {"abstol": 1e-13, "max_iter": 100, "error_on_fail": False})
    out = np.asarray(solver(guess)).ravel()
    if not solver.stats()["success"] or np.any(out < 1):
        raise ConvergenceError(f"natural stretch of the pre-stretch did not converge (tau = {tau:g})")
    return out


def relaxed_prestretch(problem: Problem) -> PrestretchedState:
    """The uniform-tension straight cylinder of radius ``Af = min_Z lambda1(Z)^-1/2``.

    ``Af`` is the natural width of the most stretched section of the continuous
    membrane: the minimum over the element midpoints and the nodes (for the linear law the
    thinnest section is the end ``Z = 0``, which is a node), so that ``Af`` converges at
    second order with the mesh.  Every element is then hoop-wrinkled or on the tense
    boundary, and the cylinder is an exact discrete equilibrium at zero load.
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
