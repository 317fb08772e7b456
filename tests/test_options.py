"""Typed solver options: defaults, the user's values win, unknown names and bad values refused."""

from __future__ import annotations

import pytest

import wrinkle_casadi as w
from wrinkle_casadi.solvers.options import ContinuationOptions, IpoptOptions, NewtonOptions


def test_user_values_override_defaults_one_by_one():
    opts = NewtonOptions.of({"max_iter": 5})
    assert (opts.tolerance, opts.max_iter, opts.linear_solver) == (None, 5, "csparse")
    assert NewtonOptions.of(opts) is opts and NewtonOptions.of(None) == NewtonOptions()
    ipopt = IpoptOptions.of({"ipopt.max_iter": 7, "tolerance": 1e-8})
    assert dict(ipopt.ipopt) == {"max_iter": 7, "tol": 1e-13} and ipopt.tolerance == 1e-8
    assert ipopt.casadi() == {"ipopt.max_iter": 7, "ipopt.tol": 1e-13}
    path = ContinuationOptions.of({"tolerance": 1e-9, "target_iterations": 3})
    assert path.newton() == NewtonOptions(tolerance=1e-9)


@pytest.mark.parametrize("kind, value, message", [
    (NewtonOptions, {"max_iters": 3}, "unknown Newton option 'max_iters'; allowed: tolerance, max_iter, linear_solver, line_search"),
    (ContinuationOptions, {"target": 3}, "unknown continuation option 'target'; allowed: tolerance, max_iter"),
    (IpoptOptions, {"tol": 1e-8}, "unknown Ipopt option 'tol'; allowed: tolerance, ipopt.<name of an Ipopt option>"),
    (NewtonOptions, {"tolerance": -1.0}, "Newton option tolerance must be a positive number or None"),
    (NewtonOptions, {"max_iter": 0}, "Newton option max_iter must be a positive integer, got 0"),
    (ContinuationOptions, {"line_search": "yes"}, "continuation option line_search must be true or false"),
    (NewtonOptions, [("tolerance", 1e-8)], "Newton options must be a mapping or NewtonOptions"),
    (NewtonOptions, ContinuationOptions(), "Newton options expected, got ContinuationOptions"),
])
def test_bad_options_are_one_line_errors(kind, value, message):
    with pytest.raises(w.InputError) as error:
        kind.of(value)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_a_misspelt_option_is_not_ignored_by_a_solve():
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2))
    with pytest.raises(w.InputError, match="unknown Newton option 'tolerence'"):
        membrane.solve(w.Load("pressure", 0.2), options={"tolerence": 1e-3})
    with pytest.raises(w.InputError, match="unknown Ipopt option 'max_iter'"):
        membrane.solve(w.Load("pressure", 0.2), solver="ipopt", options={"max_iter": 3})
    typed = membrane.solve(w.Load("pressure", 0.2), options=NewtonOptions(tolerance=1e-6))
    assert typed.residual_norm <= 1e-6


def test_one_newton_wrapper_returns_the_outcome_with_a_named_reason():
    import casadi as ca
    import numpy as np

    from wrinkle_casadi.solvers.continuation import ResidualSystem
    from wrinkle_casadi.solvers.newton import newton, newton_solve

    y, p = ca.MX.sym("y", 1), ca.MX.sym("p", 1)
    system = ResidualSystem(ca.Function("r", [y, p], [y**2 - p]))
    good = newton(system, "x", np.array([3.0]), np.array([4.0]))
    assert good.converged and abs(good.y[0] - 2.0) < 1e-12 and good.residual_norm <= good.tolerance
    none = newton(system, "x", np.array([3.0]), np.array([-1.0]), {"max_iter": 5})
    assert not none.converged and none.reason.startswith("Newton stopped with residual")
    assert none.residual_norm > none.tolerance and none.y is not None
    with pytest.raises(w.ConvergenceError, match="Newton stopped with residual"):
        newton_solve(system, "x", np.array([3.0]), np.array([-1.0]), {"max_iter": 5})
    logarithm = ResidualSystem(ca.Function("log", [y, p], [ca.log(y) - p]))
    nan = newton(logarithm, "x", np.array([-1.0]), np.array([0.0]))
    assert not nan.converged and "non-finite" in nan.reason
