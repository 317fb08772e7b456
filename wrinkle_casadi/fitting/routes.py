r"""The two routes of a fit: simultaneous (one Ipopt problem) and sequential (reduced least squares).

*Simultaneous.*  The unknowns are the free parameters ``theta``, the pre-stretch unknowns
``q`` and the equilibrium unknowns ``y_i`` of every data point (nodal positions and the
control's unknown: the pressure of the gas volume control, the level of the fluid volume
control).  The constraints are the pre-stretch equations ``G(q, theta) = 0`` and the
discrete equilibrium equations ``R(y_i, P_i(theta, q)) = 0`` at the measured volumes; the
objective is the weighted squared misfit of the control's unknowns to the measured values.
Ipopt solves it with the exact Hessian of the Lagrangian, from the states of a continuation
path at the first values.

*Sequential.*  For given ``theta`` every point is solved: Newton from the states of the
last ``theta``, moving the parameters there in steps where that fails, and a new
volume-controlled path at ``theta`` where that fails too; and the weighted misfits are minimised over ``theta`` alone by SciPy's
bounded trust-region least squares, with the exact Jacobian of the implicit function
theorem (:class:`Reduced`).

Both end in the same reduced quantities at the optimum: the misfits and their Jacobian
(:class:`Reduced`), from which :func:`~wrinkle_casadi.fitting.statistics.uncertainty` follows.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..errors import ConvergenceError, InputError
from ..membrane import Membrane
from ..model.controls import control_of
from ..path import follow
from ..solvers.continuation import solve_at
from ..solvers.interrupts import interruptible
from .parameters import ParameterMap


MU_INIT = 1e-3  # Ipopt's first barrier parameter: the first point is feasible (equilibria at the first values)
# Ipopt's problem scaling, in the order tried: its default, then none (each converged from
# starts where the other did not, docs/fit.md); the second attempt starts again from the first point
SCALINGS = ("gradient-based", "none")
OPTIMALITY = 1e-8  # first-order optimality (SciPy's gradient measure) that a step-size stop must also meet


@dataclass
class RouteOutcome:
    """What a route found: its last parameters and states, and how it went."""

    converged: bool
    theta: np.ndarray
    q: np.ndarray
    states: np.ndarray  # one column of unknowns per data point
    iterations: int
    message: str
    seconds: float
    stats: dict = field(default_factory=dict)


class Reduced:
    """The reduced problem: misfits of ``theta`` with their exact Jacobian.

    Parameters
    ----------
    mapping : ParameterMap
        The parameter vectors of the data points as functions of ``theta``.
    """

    def __init__(self, mapping: ParameterMap):
        self.mapping = mapping
        problem, control = mapping.problem, mapping.control
        self.residual = problem.residual_function(control)
        self.jacobian = problem.jacobian_function(control)
        size = problem.unknown_size(control)
        self.size = size
        k, nq = len(mapping.names), mapping.q.size1()
        theta, q = mapping.theta, mapping.q
        g = mapping.prestretch_residual(q, theta)
        self.prestretch_rates = ca.Function("prestretch_rates", [q, theta],
                                            [-ca.solve(ca.jacobian(g, q), ca.jacobian(g, theta))])
        y, v, dq = ca.MX.sym("y", size), ca.MX.sym("v"), ca.MX.sym("dq", nq, k)
        symbol = ca.MX.sym("p", problem.parameter_size)
        r = self.residual(y, symbol)
        derivatives = ca.Function("residual_derivatives", [y, symbol], [ca.jacobian(r, y), ca.jacobian(r, symbol)])
        p = mapping.parameters(theta, q, v)
        r_y, r_p = derivatives(y, p)
        dp = ca.jacobian(p, theta) + ca.mtimes(ca.jacobian(p, q), dq)
        dy = -ca.solve(r_y, ca.mtimes(r_p, dp), "csparse")
        xi = ca.MX.sym("xi")
        measured = mapping.measured(xi, theta)
        measured_rates = ca.Function("measured_rates", [xi, theta],
                                     [measured, ca.jacobian(measured, xi), ca.jacobian(measured, theta)])
        model, d_xi, d_theta = measured_rates(y[size - 1], theta)
        rate = d_xi * dy[size - 1, :] + d_theta
        self.point_rates = ca.Function("point_rates", [y, theta, q, dq, v], [model, rate, dy])
        self.data = mapping.data
        self.sqrt_weight = np.sqrt(self.data.weight)
        self.scale = float(np.max(np.abs(self.data.measured))) or 1.0

    def states_at(self, theta: np.ndarray, q: np.ndarray, guess: np.ndarray) -> np.ndarray | None:
        """The equilibrium unknowns of every point at ``theta`` (Newton from ``guess``), or ``None``."""
        parameters = self.mapping.point_parameters(theta, q)
        out = np.empty_like(guess)
        for i in range(self.data.points):
            y = solve_at(self.mapping.problem, self.mapping.control, guess[:, i], parameters[:, i])
            if y is None:
                return None
            out[:, i] = y
        return out

    def states_from(self, theta: np.ndarray, start: np.ndarray, states: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray] | None:
        """``(q, states)`` at ``theta``, reached from the solved ``states`` at ``start``.

        Newton from those states; where that fails, the parameters move from ``start`` to
        ``theta`` in steps (halved on failure, doubled on success, down to 1/64 of the way).
        ``None`` if the way cannot be followed.
        """
        done, step = 0.0, 1.0
        while done < 1.0:
            t = min(1.0, done + step)
            at = start + t * (theta - start)
            try:
                q = self.mapping.prestretch(at)
            except (ConvergenceError, InputError):  # no pre-stretch, or no valid material there
                q = None
            found = self.states_at(at, q, states) if q is not None else None
            if found is None:
                step *= 0.5
                if step < 1.0 / 64:
                    return None
                continue
            done, states, step = t, found, min(2 * step, 1.0)
        return q, states

    def rates(self, theta: np.ndarray, q: np.ndarray, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The model values and ``d model_i / d theta`` (one row a point) at solved states."""
        dq = np.asarray(self.prestretch_rates(q, theta))
        values, rows = [], []
        for i in range(self.data.points):
            model, rate, _ = self.point_rates(states[:, i], theta, q, dq, self.data.load[i])
            values.append(float(model))
            rows.append(np.asarray(rate).ravel())
        return np.array(values), np.array(rows)

    def misfit(self, model: np.ndarray) -> np.ndarray:
        """The weighted, scaled misfits ``sqrt(w_i) (model_i - data_i) / scale``."""
        return self.sqrt_weight * (model - self.data.measured) / self.scale


def initial_states(mapping: ParameterMap, theta: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The unknowns of every data point at ``theta``: a volume-controlled path, then Newton at each volume.

    The path is traced on a membrane of the case at ``theta`` (the mapping's own at its
    first values).

    Raises
    ------
    ConvergenceError
        If the path does not reach the largest volume, or a point does not converge.
    """
    control = mapping.control
    same = np.array_equal(theta, mapping.initial)
    membrane = mapping.membrane if same else Membrane(mapping.case_at(theta)[0])
    parameters = mapping.point_parameters(theta, q)
    entry = mapping.problem.parameter_layout[control_of(control).parameter].start
    targets = parameters[entry, :]
    branch = follow(membrane, control, to=float(targets[-1]), max_steps=2000)
    loads, unknowns = branch.arrays["load"], branch.unknowns
    if branch.termination != "reached target":
        raise ConvergenceError(f"the path at the first values ended ({branch.termination}) at "
                               f"{control} {loads[-1]:.6g} before the largest data point {targets[-1]:.6g}")
    states = np.empty((unknowns.shape[1], targets.size))
    for i, target in enumerate(targets):
        k = int(np.clip(np.searchsorted(loads, target), 1, loads.size - 1))
        t = (target - loads[k - 1]) / (loads[k] - loads[k - 1])
        guess = unknowns[k - 1] + t * (unknowns[k] - unknowns[k - 1])
        y = solve_at(mapping.problem, control, guess, parameters[:, i])
        if y is None:
            raise ConvergenceError(f"the state of data point {i + 1} ({control} {target:.6g}) did not converge")
        states[:, i] = y
    return states


def equation_residual(mapping: ParameterMap, reduced: Reduced, theta: np.ndarray, q: np.ndarray,
                      states: np.ndarray) -> float:
    """The largest residual of the pre-stretch equations and of every point's equilibrium equations."""
    parameters = mapping.point_parameters(theta, q)
    values = [np.asarray(mapping.prestretch_residual(q, theta)).ravel()]
    values += [np.asarray(reduced.residual(states[:, i], parameters[:, i])).ravel() for i in range(states.shape[1])]
    every = np.concatenate(values)
    return float(np.max(np.abs(every))) if np.all(np.isfinite(every)) else float("inf")


class _Iterations(ca.Callback):
    """Ipopt's iteration callback: ``report(iteration, objective)`` at the first point and after each iteration."""

    def __init__(self, unknowns: int, constraints: int, report):
        ca.Callback.__init__(self)
        self.unknowns, self.constraints, self.report, self.count = unknowns, constraints, report, 0
        self.construct("fit_iterations", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.unknowns)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.constraints)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        self.report(self.count, float(arg[1]))
        self.count += 1
        return [0]


def simultaneous(mapping: ParameterMap, states: np.ndarray, q: np.ndarray, max_iter: int = 200,
                 print_level: int = 0, reduced: Reduced | None = None, progress=None) -> RouteOutcome:
    """One Ipopt problem in ``(theta, q, y_1..y_m)`` with the exact Hessian (see the module docstring).

    ``reduced``: the mapping's :class:`Reduced`, when the caller has it already.
    ``progress(route, iteration, rms)``: called with ``"simultaneous"`` at the first point
    (iteration 0) and after each Ipopt iteration of each attempt, with the RMS misfit of
    the iterate (whose states need not be equilibria yet).
    """
    began = time.perf_counter()
    reduced = reduced or Reduced(mapping)
    data = mapping.data
    k, nq, size, m = len(mapping.names), q.size, reduced.size, data.points
    x = ca.MX.sym("x", k + nq + size * m)
    theta, qs = x[:k], x[k:k + nq]
    y = ca.reshape(x[k + nq:], size, m)
    # one data point's equations as an SX function, mapped: its derivatives are mapped SX functions too
    y_i, v_i = ca.MX.sym("y", size), ca.MX.sym("v")
    point = ca.Function("point_residual", [y_i, mapping.theta, mapping.q, v_i],
                        [reduced.residual(y_i, mapping.parameters(mapping.theta, mapping.q, v_i))]).expand()
    residuals = point.map(m)(y, theta, qs, ca.DM(data.load).T)
    model = mapping.measured.map(m)(y[size - 1, :], theta)
    misfit = (model - ca.DM(data.measured).T) / reduced.scale
    objective = 0.5 * ca.sum2(ca.DM(data.weight).T * misfit**2)
    constraints = ca.vertcat(mapping.prestretch_residual(qs, theta), ca.vec(residuals))
    lbx = np.full(x.size1(), -np.inf)
    ubx = np.full(x.size1(), np.inf)
    lbx[:k], ubx[:k] = mapping.lower, mapping.upper
    x0 = np.concatenate([mapping.initial, q, states.ravel(order="F")])
    iterations, attempts = 0, []
    total_weight = float(np.sum(data.weight))
    for scaling in SCALINGS:
        options = {"print_time": False, "ipopt.print_level": print_level, "ipopt.max_iter": max_iter,
                   "ipopt.tol": 1e-10, "ipopt.mu_init": MU_INIT, "ipopt.nlp_scaling_method": scaling,
                   "ipopt.sb": "yes", "show_eval_warnings": False}
        if progress is not None:  # objective = 0.5 sum(w misfit^2), misfits in units of the scale
            options["iteration_callback"] = _Iterations(
                x.size1(), constraints.size1(), lambda count, f: progress(
                    "simultaneous", count, reduced.scale * float(np.sqrt(max(2.0 * f, 0.0) / total_weight))))
        solver = ca.nlpsol("fit", "ipopt", {"x": x, "f": objective, "g": constraints}, options)
        with interruptible():
            solution = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=0.0, ubg=0.0)
        stats = solver.stats()
        iterations += int(stats.get("iter_count", 0))
        xs = np.asarray(solution["x"]).ravel()
        theta_out, q_out = xs[:k], xs[k:k + nq]
        states_out = xs[k + nq:].reshape(size, m, order="F")
        # judged here: the equilibrium equations of every point and the pre-stretch, in NumPy
        worst = equation_residual(mapping, reduced, theta_out, q_out, states_out)
        tolerance = 1e-8 * max(1.0, float(np.max(np.abs(states_out))))
        converged = bool(stats.get("success")) and np.isfinite(worst) and worst <= tolerance
        message = stats.get("return_status", "")
        if not converged and bool(stats.get("success")):
            message = f"{message}, but the largest equation residual is {worst:.2e} > {tolerance:.1e}"
        attempts.append(f"scaling {scaling}: {message}")
        if converged:
            break
    if not converged:  # what each scaling ended with; the iterations are counted over all of them
        message = "; ".join(attempts)
    return RouteOutcome(converged, theta_out, q_out, states_out, iterations, message, time.perf_counter() - began,
                        {"constraint_residual": worst, "unknowns": int(x.size1()), "attempts": attempts})


def sequential(mapping: ParameterMap, states: np.ndarray, q: np.ndarray, max_iter: int = 200,
               reduced: Reduced | None = None, progress=None) -> RouteOutcome:
    """SciPy's bounded least squares in ``theta`` alone, every point solved at each ``theta``.

    ``reduced``: the mapping's :class:`Reduced`, when the caller has it already.
    ``progress(route, evaluations, rms)``: called with ``"sequential"`` after each misfit
    evaluation, with the RMS misfit there (``nan`` where the points could not be solved).
    """
    from scipy.optimize import least_squares

    began = time.perf_counter()
    reduced = reduced or Reduced(mapping)
    last = {"theta": mapping.initial.copy(), "q": q, "states": states}
    cache: dict[bytes, tuple] = {}
    failures = []

    def solved(theta: np.ndarray) -> tuple | None:
        key = theta.tobytes()
        if key not in cache:
            reached = reduced.states_from(theta, last["theta"], last["states"])
            if reached is None:  # the states cannot be followed there: a new path at theta
                try:
                    qs = mapping.prestretch(theta)
                    reached = qs, initial_states(mapping, theta, qs)
                except (ConvergenceError, InputError):
                    failures.append(theta.copy())
                    return None
            qs, found = reached
            cache.clear()
            cache[key] = (qs, found, *reduced.rates(theta, qs, found))
            last.update(theta=theta.copy(), q=qs, states=found)
        return cache[key]

    evaluations = [0]
    total_weight = float(np.sum(mapping.data.weight))

    def residuals(theta: np.ndarray) -> np.ndarray:
        got = solved(theta)
        # a failed solve is a large misfit, so that the trust region shrinks back
        misfit = reduced.misfit(got[2]) if got is not None else np.full(mapping.data.points, 1e3)
        evaluations[0] += 1
        if progress is not None:
            rms = reduced.scale * float(np.sqrt(np.sum(misfit**2) / total_weight)) if got is not None else np.nan
            progress("sequential", evaluations[0], rms)
        return misfit

    def jacobian(theta: np.ndarray) -> np.ndarray:
        got = solved(theta)
        if got is None:
            return np.zeros((mapping.data.points, theta.size))
        return reduced.sqrt_weight[:, None] * got[3] / reduced.scale

    outcome = least_squares(residuals, mapping.initial, jac=jacobian, bounds=(mapping.lower, mapping.upper),
                            method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-10,
                            max_nfev=max_iter)
    final = solved(outcome.x)
    # converged: a tolerance on the gradient or the misfit was met, or the steps stopped at a
    # stationary point (xtol alone also stops a trust region that shrank around failed solves)
    stationary = outcome.status in (1, 2, 4) or (outcome.status == 3 and outcome.optimality <= OPTIMALITY)
    converged = bool(outcome.success) and stationary and final is not None
    qs, found = (final[0], final[1]) if final is not None else (last["q"], last["states"])
    message = outcome.message if final is not None else "the states at the last parameters did not converge"
    if final is not None and not stationary:
        message = f"{message}, but not at a stationary point (first-order optimality {outcome.optimality:.2e})"
    return RouteOutcome(converged, outcome.x, qs, found, int(outcome.nfev), message, time.perf_counter() - began,
                        {"jacobians": int(outcome.njev or 0), "failed_solves": len(failures)})
