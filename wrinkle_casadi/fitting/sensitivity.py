r"""Exact derivatives of a reported output with respect to case parameters (implicit function theorem).

At an equilibrium ``R(y, P(theta, q)) = 0`` with the pre-stretch ``G(q, theta) = 0``
(:mod:`~wrinkle_casadi.fitting.parameters`), ``dq/dtheta = -G_q^-1 G_theta`` and

    dy/dtheta = -J_y^-1 R_P (P_theta + P_q dq/dtheta)

one sparse solve for all parameters.  An output ``f(y, theta, q)`` then has
``df/dtheta = f_y dy/dtheta + f_theta + f_q dq/dtheta``.

Outputs (:data:`OUTPUTS`):

* ``pressure`` at a gas volume ``V/Vpre`` (volume control; the ratio is held);
* ``volume_ratio`` at a gas pressure (pressure control);
* ``fluid_level`` at a fluid volume ``Vf/Vpre``;
* ``band_start`` and ``band_end`` (``Z/L``) of a wrinkled band, at any load: the boundary
  of :func:`~wrinkle_casadi.results.wrinkles.boundary_position`, the zero of the
  interpolated switching indicator, differentiated through the two elements' stretches;
* ``limit_pressure`` and ``limit_volume_ratio``: the first pressure maximum of the gas
  path.  There ``dp/dV = 0`` along the volume-controlled path, so the state and the
  volume solve the extended system ``R(y, P(theta, V)) = 0``, ``(J_y^-1 R_V)_p = 0``
  (``(y, V)`` unknown), and one solve with its Jacobian gives their derivatives.

>>> import wrinkle_casadi as w
>>> rates = sensitivities(w.Case(nodes=21, aspect=4, delta=1.2), w.Load("volume-ratio", 2.0), "pressure",
...                       ["alpha", "delta"])
>>> sorted(rates.derivatives), rates.value > 0
(['alpha', 'delta'], True)
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..case import Case, Load
from ..errors import ConvergenceError, InputError
from ..membrane import Membrane
from ..model.controls import control_of
from ..path import follow
from ..results.wrinkles import classify, state_runs, switch_indicator
from ..solvers.continuation import solve_at
from ..solvers.interrupts import interruptible
from .parameters import ParameterMap, check_fit_case, free_parameters

OUTPUTS = {
    "pressure": "volume-ratio", "volume_ratio": "pressure", "fluid_level": "fluid-volume-ratio",
    "band_start": None, "band_end": None, "limit_pressure": None, "limit_volume_ratio": None,
}


@dataclass(frozen=True)
class Sensitivity:
    """An output's value and its derivatives with respect to the parameters."""

    output: str
    value: float
    derivatives: dict[str, float]
    load: dict | None = None


def _nodes(problem, y: ca.MX, parameters: ca.MX) -> ca.MX:
    """The node-interleaved positions ``[r_0, z_0, ..., r_N, z_N]`` from the unknowns and the parameters."""
    return problem.nodal_vector(y[: problem.size], parameters)


def _stretches(problem, nodes: ca.MX) -> tuple[ca.MX, ca.MX]:
    r, z = nodes[0::2], nodes[1::2]
    dr, dz = ca.diff(r), ca.diff(z)
    lengths = ca.DM(problem.element_lengths)
    return ca.sqrt(dr**2 + dz**2) / lengths, 0.5 * (r[1:] + r[:-1])


def _volume(nodes: ca.MX) -> ca.MX:
    r, z = nodes[0::2], nodes[1::2]
    r0, r1 = r[:-1], r[1:]
    return ca.sum1(np.pi * ca.diff(z) * (r0**2 + r0 * r1 + r1**2) / 3)


class _Setting:
    """A membrane, its parameter map for one control, and the IFT pieces at a state."""

    def __init__(self, case: Case, names: list[str], control: str, absolute: bool = False):
        check_fit_case(case)
        self.membrane = Membrane(case)
        specs = free_parameters(case, None, None, list(names))
        self.mapping = ParameterMap(self.membrane, None, None, specs, control=control, absolute=absolute)
        self.theta = self.mapping.initial
        self.q = self.mapping.prestretch(self.theta)
        problem = self.membrane.problem
        self.problem, self.control = problem, control
        m = self.mapping
        g = m.prestretch_residual(m.q, m.theta)
        self.dq = np.asarray(ca.Function("dq", [m.q, m.theta], [-ca.solve(ca.jacobian(g, m.q),
                                                                            ca.jacobian(g, m.theta))])(self.q, self.theta))
        self.size = problem.unknown_size(control)
        self.y = ca.MX.sym("y", self.size)
        self.v = ca.MX.sym("v")
        self.p = m.parameters(m.theta, m.q, self.v)
        symbol = ca.MX.sym("p", problem.parameter_size)
        residual = problem.residual_function(control)(self.y, symbol)
        self.derivatives = ca.Function("derivatives", [self.y, symbol],
                                       [ca.jacobian(residual, self.y), ca.jacobian(residual, symbol)])

    def state_rates(self, y: np.ndarray, v: float) -> np.ndarray:
        """``dy/dtheta`` (one column a parameter) at the solved state ``y`` of load value ``v``."""
        m = self.mapping
        dp = ca.Function("dp", [m.theta, m.q, self.v], [ca.jacobian(self.p, m.theta), ca.jacobian(self.p, m.q)])
        p_theta, p_q = (np.asarray(a) for a in dp(self.theta, self.q, v))
        parameters = np.asarray(m.parameters(self.theta, self.q, v)).ravel()
        j_y, r_p = self.derivatives(y, parameters)
        rhs = r_p @ ca.DM(p_theta + p_q @ self.dq)
        return -np.asarray(ca.solve(j_y, rhs, "csparse"))

    def output_rates(self, expression: ca.MX, y: np.ndarray, v: float) -> tuple[float, np.ndarray]:
        """``f`` and ``df/dtheta`` of an expression in ``y, theta, q, v`` at the state ``y``."""
        m = self.mapping
        f = ca.Function("output", [self.y, m.theta, m.q, self.v],
                        [expression, ca.jacobian(expression, self.y), ca.jacobian(expression, m.theta),
                         ca.jacobian(expression, m.q)])
        value, f_y, f_theta, f_q = (np.asarray(a) for a in f(y, self.theta, self.q, v))
        rates = f_y @ self.state_rates(y, v) + f_theta + f_q @ self.dq
        return float(value.item()), rates.ravel()

    def solved(self, load: Load) -> np.ndarray:
        _, y, parameters, _ = self.membrane.equilibrium(load)
        parameters = np.array(parameters, dtype=float)
        for name, value in control_of(self.control).held:  # entries the control holds (the map holds them too)
            parameters[self.problem.parameter_layout[name]] = value
        mapped = np.asarray(self.mapping.parameters(self.theta, self.q, load.value)).ravel()
        if not np.allclose(mapped, parameters, rtol=1e-12, atol=1e-12):
            raise AssertionError("the parameter map does not reproduce the membrane's parameters")
        return y


def sensitivities(case: Case, load: Load | None, output: str, parameters: list[str], band: int = 0,
                  max_volume_ratio: float = 20.0) -> Sensitivity:
    """The value of ``output`` and its exact derivatives with respect to ``parameters``.

    Parameters
    ----------
    case : Case
        The membrane (as for :func:`~wrinkle_casadi.fitting.fit`).
    load : Load or None
        Where the output is taken: a ``volume-ratio`` load for ``pressure``, a ``pressure``
        load for ``volume_ratio``, a ``fluid-volume-ratio`` load for ``fluid_level``, any
        load for ``band_start`` and ``band_end``; ``None`` for the limit point outputs.
    output : str
        One of :data:`OUTPUTS`.
    parameters : list of str
        Case parameters: flat material constants, ``M``, ``delta``, ``fluid_density``.
    band : int
        Which wrinkled band (0: the lowest) for ``band_start`` and ``band_end``.
    max_volume_ratio : float
        How far the gas path is followed for the limit point outputs.

    Raises
    ------
    InputError
        For an unknown output, a load of the wrong kind, a parameter the case does not
        have, a band that is not there, or a path without a pressure maximum.
    """
    if output not in OUTPUTS:
        raise InputError(f"output must be one of {', '.join(OUTPUTS)}, got {output!r}")
    needs = OUTPUTS[output]
    if output.startswith("limit"):
        if load is not None:
            raise InputError(f"{output} is taken at the pressure maximum of the gas path: give no load")
        return _limit(case, output, parameters, max_volume_ratio)
    if not isinstance(load, Load):
        raise InputError(f"{output} needs a load (a Load), got {type(load).__name__}")
    if needs is not None and load.kind != needs:
        raise InputError(f"{output} is taken at a {needs} load, got a {load.kind} load")
    control = control_of(load.kind).name
    if "fluid_density" in parameters and not control_of(control).fluid:
        raise InputError(f"fluid_density does not enter a {load.kind} load (no fluid): leave it out")
    setting = _Setting(case, parameters, control)
    y = setting.solved(load)
    m = setting.mapping
    nodes = _nodes(setting.problem, setting.y, setting.p)
    if output in ("pressure", "fluid_level"):
        expression = setting.y[setting.size - 1]
    elif output == "volume_ratio":
        expression = _volume(nodes) / m.vpre(m.q, m.theta)
    else:
        expression = _band_boundary(setting, y, load.value, nodes, band, output == "band_start")
    value, rates = setting.output_rates(expression, y, load.value)
    return Sensitivity(output, value, dict(zip(m.names, map(float, rates))), {"kind": load.kind, "value": load.value})


def _band_boundary(setting: _Setting, y: np.ndarray, v: float, nodes: ca.MX, band: int, start: bool) -> ca.MX:
    """``Z/L`` of a band's start or end as an expression (its elements fixed by the state ``y``)."""
    problem = setting.problem
    evaluate = ca.Function("stretches", [setting.y, setting.mapping.theta, setting.mapping.q, setting.v],
                           list(_stretches(problem, nodes)))
    l1, l2 = (np.asarray(a).ravel() for a in evaluate(y, setting.theta, setting.q, v))
    state = classify(l1, l2)
    runs, n = state_runs(state), state.size
    if band >= len(runs):
        raise InputError(f"band {band} is not there: the state has {len(runs)} wrinkled band(s)")
    first, last = runs[band]
    left = first - 1 if start else last  # the boundary lies between elements left and left + 1
    grid, length = problem.grid, problem.grid[-1] - problem.grid[0]
    if left < 0 or left + 1 >= n:  # the band reaches the end of the membrane: a fixed boundary
        return ca.MX((grid[0] if start else grid[-1]) / length)
    s1, s2 = _stretches(problem, nodes)
    midpoints = 0.5 * (grid[1:] + grid[:-1])
    g = switch_indicator(int(state[left]), int(state[left + 1]), s1[left:left + 2], s2[left:left + 2])
    za, zb = midpoints[left], midpoints[left + 1]
    if g is None:  # placed midway: no dependence on the parameters
        return ca.MX(0.5 * (za + zb) / length)
    return (za + (zb - za) * g[0] / (g[0] - g[1]) - grid[0]) / length


def _limit(case: Case, output: str, names: list[str], max_volume_ratio: float) -> Sensitivity:
    """The first pressure maximum: the extended system in ``(y, V)`` under volume control."""
    setting = _Setting(case, names, "volume", absolute=True)
    membrane, problem, m = setting.membrane, setting.problem, setting.mapping
    branch = follow(membrane, "pressure", max_volume_ratio=max_volume_ratio)
    maxima = [lp for lp in branch.limit_points if lp["kind"] == "maximum" and lp["located"]]
    if not maxima:
        raise InputError(f"the gas path to V/Vpre = {max_volume_ratio:g} has no located pressure maximum")
    first = maxima[0]
    # the state at the maximum under volume control: Newton at the maximum's volume
    vpre = membrane.prestretch_volume
    k = int(np.argmin(np.abs(branch.arrays["volume_ratio"] - first["volume_ratio"])))
    guess = np.append(branch.unknowns[k], first["pressure"])
    y0 = solve_at(problem, "volume", guess, membrane.parameters(volume=first["volume_ratio"] * vpre))
    if y0 is None:
        raise ConvergenceError("the state at the pressure maximum did not converge under volume control")
    # the extended system in z = (y, V, phi), phi = dy/dV along the volume path:
    # R(y, P(V)) = 0, J_y phi + R_V = 0, phi_p = 0 (dp/dV = 0); one point's residual, expanded to SX
    n = setting.size
    point = ca.Function("point", [setting.y, setting.v, m.theta, m.q],
                        [problem.residual_function("volume")(setting.y, setting.p)]).expand()
    y, volume, phi = ca.SX.sym("y", n), ca.SX.sym("V"), ca.SX.sym("phi", n)
    theta, q = ca.SX.sym("theta", m.theta.size1()), ca.SX.sym("q", m.q.size1())
    r = point(y, volume, theta, q)
    extended = ca.vertcat(r, ca.jtimes(r, y, phi) + ca.jacobian(r, volume), phi[n - 1])
    z = ca.vertcat(y, volume, phi)
    system = ca.Function("extended", [z, theta, q], [extended])
    solver = ca.rootfinder("limit", "newton", system, {"abstol": 1e-12, "max_iter": 30, "error_on_fail": False})
    v0 = first["volume_ratio"] * vpre
    j0, r_v0 = ca.Function("start", [y, volume, theta, q], [ca.jacobian(r, y), ca.jacobian(r, volume)])(
        y0, v0, setting.theta, setting.q)
    phi0 = -np.asarray(ca.solve(j0, r_v0, "csparse")).ravel()
    with interruptible():
        zs = np.asarray(solver(np.concatenate([y0, [v0], phi0]), setting.theta, setting.q)).ravel()
    residual_norm = float(np.max(np.abs(np.asarray(system(zs, setting.theta, setting.q)))))
    if not np.isfinite(residual_norm) or residual_norm > 1e-9:
        raise ConvergenceError(f"the extended system of the pressure maximum did not converge "
                               f"(residual {residual_norm:.2e})")
    jacobians = ca.Function("extended_jacobians", [z, theta, q],
                            [ca.jacobian(extended, z), ca.jacobian(extended, theta), ca.jacobian(extended, q)])
    e_z, e_theta, e_q = jacobians(zs, setting.theta, setting.q)
    dz = -np.asarray(ca.solve(e_z, ca.DM(np.asarray(e_theta) + np.asarray(e_q) @ setting.dq), "csparse"))
    zs, dz = zs[: n + 1], dz[: n + 1]  # the state and the volume
    if output == "limit_pressure":
        value, rates = zs[setting.size - 1], dz[setting.size - 1]
    else:
        vpre_fn = ca.Function("vpre_rates", [m.q, m.theta], [m.vpre(m.q, m.theta), ca.jacobian(m.vpre(m.q, m.theta), m.q),
                                                             ca.jacobian(m.vpre(m.q, m.theta), m.theta)])
        vp, vp_q, vp_theta = (np.asarray(a) for a in vpre_fn(setting.q, setting.theta))
        vp = float(vp.item())
        d_vpre = (vp_q @ setting.dq + vp_theta).ravel()
        value = zs[-1] / vp
        rates = dz[-1] / vp - zs[-1] * d_vpre / vp**2
    return Sensitivity(output, float(value), dict(zip(m.names, map(float, np.ravel(rates)))))


__all__ = ["OUTPUTS", "Sensitivity", "sensitivities"]
