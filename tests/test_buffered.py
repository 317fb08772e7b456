"""Buffered calls give the ordinary call's values, and refuse wrong arguments."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.discretisation.buffered import BufferedCall


@pytest.fixture(scope="module")
def problem():
    return w.Membrane(w.Case(nodes=31, aspect=6, delta=1.3, thickness=w.LinearThickness(0.4),
                             fluid_density=0.2)).problem


@pytest.mark.parametrize("control", ["pressure", "fluid-level", "volume"])
def test_buffered_residual_and_sparse_jacobian_match_the_ordinary_call(problem, control):
    rng = np.random.default_rng(1)
    n = problem.residual_function(control).size1_in(0)
    call_r = BufferedCall(problem.residual_function(control))
    call_j = BufferedCall(problem.jacobian_function(control))
    for _ in range(3):
        y = 1.0 + 0.1 * rng.standard_normal(n)
        params = problem.parameters(pressure=rng.uniform(0, 1), level=rng.uniform(0, 6), volume=30.0)
        r = np.asarray(problem.residual_function(control)(y, params)).ravel()
        j, r2 = problem.jacobian_function(control)(y, params)
        np.testing.assert_array_equal(call_r(y, params)[0], r)
        jb, rb = call_j(y, params)
        np.testing.assert_array_equal(jb, np.array(j.nonzeros()))  # nonzeros, column-major
        np.testing.assert_array_equal(rb, np.asarray(r2).ravel())


def test_outputs_are_overwritten_by_the_next_call():
    x = ca.MX.sym("x", 2)
    call = BufferedCall(ca.Function("f", [x], [3 * x]))
    first = call([1.0, 2.0])[0]
    kept = first.copy()
    call([5.0, 6.0])
    assert first.tolist() == [15.0, 18.0] and kept.tolist() == [3.0, 6.0]


def test_wrong_sizes_and_counts_are_refused():
    x, p = ca.MX.sym("x", 3), ca.MX.sym("p")
    call = BufferedCall(ca.Function("f", [x, p], [p * x]))
    with pytest.raises(ValueError, match="argument 0 of f must have 3 entries, got 2"):
        call([1.0, 2.0], 1.0)
    with pytest.raises(TypeError, match="f takes 2 arguments, got 1"):
        call([1.0, 2.0, 3.0])
