"""Equilibria by energy minimisation with Ipopt (exact sparse Hessian of the Lagrangian).

Each control (:mod:`wrinkle_casadi.model.controls`) names its formulation:

==================  ===========  ================  ===============================  ============
control             formulation  variables         objective                        constraint
==================  ===========  ================  ===============================  ============
``pressure``        unconstr.    ``x``             ``Pi(x)``                        none
``fluid-level``     unconstr.    ``x``             ``Pi(x)``                        none
``volume``          multiplier   ``x``             ``Pi(x; p = 0) = U - F z_N``     ``V = V*``
``fluid-volume``    variable     ``x, zw``         ``Pi(x; zw) + rho zw Vf``        ``Vf = Vf*``
==================  ===========  ================  ===============================  ============

``rho (zw Vf - Fl)`` is the gravitational potential of the fluid below the surface
(exact for the discrete fluid terms when ``z`` increases along the meridian).  Under
volume control the pressure is minus the multiplier of ``V = V*``; under fluid-volume
control the level is a variable.  The answer is returned as the unknowns ``y`` of the
matching Newton control, so its residual is checked by the same function.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..discretisation.problem import Problem
from ..errors import ConvergenceError
from ..model.controls import Control, control_of
from .interrupts import interruptible
from .newton import check_physical, residual_norm, solve_tolerance, solver_cache
from .options import IpoptOptions

# Ipopt stops with a tiny search direction when the tolerance is below what the
# floating-point energy can resolve; the equilibrium residual checked below decides.
ACCEPTED = ("Solve_Succeeded", "Solved_To_Acceptable_Level", "Search_Direction_Becomes_Too_Small")


def formulation(problem: Problem, control: Control) -> tuple[ca.MX, ca.MX, ca.MX, ca.MX]:
    """``(variables, parameters, objective, constraint)`` of a control (the module's table).

    ``unconstrained``: minimise ``Pi``.  ``multiplier``: minimise ``Pi`` with the unknown
    at 0 subject to ``quantity = target``.  ``variable``: minimise ``Pi - xi dPi/dxi`` over
    ``(x, xi)`` subject to ``quantity = target``.
    """
    x = ca.MX.sym("x", problem.size)
    params = ca.MX.sym("parameters", problem.parameter_size)
    lay = problem.parameter_layout
    names = problem.energy.name_out()
    if not control.constrained:
        return x, params, problem.energy(x, params)[0], ca.MX(0, 1)
    xi = ca.MX.sym(control.unknown_symbol) if control.ipopt == "variable" else ca.MX(0.0)
    out = problem.energy(x, problem.substituted(params, control, xi))
    potential, quantity = out[0], out[names.index(control.quantity)]
    constraint = quantity - params[lay[control.parameter]]
    if control.ipopt == "multiplier":
        return x, params, potential, constraint
    # Pi - xi dPi/dxi, with dPi/dxi = -w quantity
    weight = params[lay[control.weight]] if control.weight else 1
    return ca.vertcat(x, xi), params, potential + xi * weight * quantity, constraint


def nlp_solver(problem: Problem, control: str | Control, options: IpoptOptions | dict | None = None) -> ca.Function:
    """The cached Ipopt solver of a control."""
    control = control_of(control)
    opts = IpoptOptions.of(options)
    key = ("ipopt", control.name, opts.ipopt)
    cache = solver_cache(problem)
    if key in cache:
        return cache[key]
    variables, params, objective, constraint = formulation(problem, control)
    solver = ca.nlpsol(
        f"ipopt_{control.name.replace('-', '_')}", "ipopt",
        {"x": variables, "p": params, "f": objective, "g": constraint},
        {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", **opts.casadi()},
    )
    cache[key] = solver
    return solver


def ipopt_solve(problem: Problem, control: str | Control, start: np.ndarray, parameters: np.ndarray,
                options: IpoptOptions | dict | None = None) -> tuple[np.ndarray, dict]:
    """Minimise from ``start`` (the unknowns ``y`` of ``control``); returns ``(y, stats)``.

    Raises :class:`ConvergenceError` if Ipopt fails or the equilibrium residual of the
    answer is above the options' tolerance.
    """
    control = control_of(control)
    opts = IpoptOptions.of(options)
    solver = nlp_solver(problem, control, opts)
    n = problem.size
    start = np.asarray(start, dtype=float)
    x0 = start[: n + 1] if control.ipopt == "variable" else start[:n]
    bounds = {"lbg": 0.0, "ubg": 0.0} if control.constrained else {}
    lower = np.full(x0.size, -np.inf)
    lower[problem.radius_indices] = 0.0  # the meridian stays off the axis
    bounds["lbx"] = lower
    began = time.perf_counter()
    try:
        with interruptible():
            sol = solver(x0=x0, p=parameters, **bounds)
    except RuntimeError as exc:
        raise ConvergenceError(f"Ipopt failed in CasADi: {str(exc).splitlines()[-1]}") from exc
    seconds = time.perf_counter() - began
    st = solver.stats()
    variables = np.asarray(sol["x"]).ravel()
    if control.ipopt == "multiplier":
        y = np.concatenate([variables, [-float(sol["lam_g"])]])
    else:
        y = variables
    stats = {"solver": "ipopt", "iterations": int(st.get("iter_count", -1)),
             "return_status": st.get("return_status"), "seconds": seconds}
    if not st.get("success", False) and st.get("return_status") not in ACCEPTED:
        raise ConvergenceError(f"Ipopt did not converge: {st.get('return_status')} after {stats['iterations']} iterations")
    check_physical(problem, y)
    norm = residual_norm(problem, control, y, parameters)
    tolerance = solve_tolerance(opts, problem)
    if not np.isfinite(norm) or norm > tolerance:
        raise ConvergenceError(f"Ipopt's answer has equilibrium residual {norm:.2e} > tolerance {tolerance:.1e}")
    stats["residual_norm"] = norm
    return y, stats
