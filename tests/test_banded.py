"""The generated banded Newton step of the path corrector against dense linear algebra."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import wrinkle_casadi as w
import wrinkle_casadi.solvers.continuation.corrector as corrector_module
from wrinkle_casadi.errors import InputError
from wrinkle_casadi.path import follow, load_direction
from wrinkle_casadi.solvers.continuation import arclength_weights
from wrinkle_casadi.solvers.continuation.banded import HALF, band_solve, bordered_step
from wrinkle_casadi.solvers.continuation.corrector import banded_steps, build_corrector


def band_of(matrix: np.ndarray, half: int = HALF) -> np.ndarray:
    n = matrix.shape[0]
    band = np.zeros((2 * half + 1, n))
    for j in range(n):
        for d in range(-half, half + 1):
            if 0 <= j + d < n:
                band[half + d, j] = matrix[j + d, j]
    return band


@pytest.mark.parametrize("n", [1, 2, 3, 4, 7, 30])
@pytest.mark.parametrize("m", [1, 3])
def test_band_solve_solves_unsymmetric_banded_systems(n, m):
    rng = np.random.default_rng(n + 10 * m)
    matrix = np.zeros((n, n))
    for i in range(n):
        for j in range(max(0, i - HALF), min(n, i + HALF + 1)):
            matrix[i, j] = rng.normal()
    matrix += np.diag(np.full(n, 6.0))
    rhs = rng.normal(size=(n, m))
    band, right = ca.MX.sym("band", 2 * HALF + 1, n), ca.MX.sym("rhs", n, m)
    x = np.asarray(ca.Function("solve", [band, right], [band_solve(band, right)])(band_of(matrix), rhs))
    assert np.allclose(x, np.linalg.solve(matrix, rhs), rtol=1e-12, atol=1e-12)


def test_a_zero_pivot_gives_a_non_finite_solution_not_a_wrong_one():
    matrix = np.array([[0.0, 1.0], [1.0, 0.0]])  # nonsingular, but the first pivot is zero
    band, right = ca.MX.sym("band", 2 * HALF + 1, 2), ca.MX.sym("rhs", 2, 1)
    x = np.asarray(ca.Function("solve", [band, right], [band_solve(band, right)])(band_of(matrix), [1.0, 2.0]))
    assert not np.all(np.isfinite(x))


def step_data(membrane: w.Membrane, control: str, u: np.ndarray, tangent: np.ndarray, ds: float) -> np.ndarray:
    base, direction = load_direction(membrane, control)
    corrector = build_corrector(membrane.problem, control)
    return corrector.data(base, direction, u, tangent, arclength_weights(u.size - 1, 1.0), ds)


@pytest.mark.parametrize("control, case, to", [
    ("pressure", w.Case(aspect=8, delta=1.2, nodes=31, thickness=w.LinearThickness(0.5)), 1.0),
    ("volume", w.Case(aspect=8, delta=1.2, nodes=31, thickness=w.LinearThickness(0.5)), None),
    ("fluid-volume", w.Case(aspect=8, delta=1.5, nodes=31, fluid_density=0.2), None),
])
def test_the_banded_step_is_the_newton_step_of_the_bordered_system(control, case, to):
    """One step equals ``u - J_b^-1 G`` by a dense solve, for controls with and without their own unknown."""
    membrane = w.Membrane(case)
    branch = follow(membrane, control, to=to, max_steps=6)
    u_all = np.column_stack([branch.arrays["unknowns"], branch.arrays["load"]])
    u0, u1 = u_all[-2], u_all[-1]
    weights = arclength_weights(u0.size - 1, 1.0)
    tangent = (u1 - u0) / np.sqrt(np.sum(weights * (u1 - u0) ** 2))
    data = step_data(membrane, control, u0, tangent, 0.7 * np.sqrt(np.sum(weights * (u1 - u0) ** 2)))
    guess = u0 + 0.6 * (u1 - u0) + 1e-3 * np.sin(np.arange(u0.size))  # off the path and off the hyperplane
    corrector = build_corrector(membrane.problem, control)
    jacobian, g = (np.asarray(a) for a in corrector.jacobian(guess, data))
    expected = guess - np.linalg.solve(jacobian, g.ravel())
    step = bordered_step(membrane.problem, control, "step_under_test")
    new, g_new = (np.asarray(a).ravel() for a in step(guess, data))
    assert np.allclose(new, expected, rtol=1e-10, atol=1e-12)
    assert np.allclose(g_new, np.asarray(corrector.residual(new, data)).ravel(), atol=1e-12)


def test_a_compiled_path_takes_the_same_points_with_and_without_the_banded_step(monkeypatch):
    membrane = w.Membrane(w.Case(aspect=8, delta=1.2, nodes=41, thickness=w.LinearThickness(0.5)), compiled=True)
    outcomes = []

    def counted(*args):
        result = banded_steps(*args)
        outcomes.append(result is not None)
        return result

    monkeypatch.setattr(corrector_module, "banded_steps", counted)
    fast = follow(membrane, "pressure", to=1.5, max_radius=4)
    assert sum(outcomes) >= len(fast.arrays["load"]) - 2  # the fast path took (nearly) every step
    plain = follow(membrane, "pressure", to=1.5, max_radius=4, options={"banded": False})
    assert fast.termination == plain.termination
    assert fast.arrays["load"].shape == plain.arrays["load"].shape
    assert np.allclose(fast.arrays["load"], plain.arrays["load"], rtol=0, atol=1e-9)
    assert np.allclose(fast.arrays["unknowns"], plain.arrays["unknowns"], rtol=0, atol=1e-8)
    assert fast.timing["newton_iterations"] == plain.timing["newton_iterations"]
    assert [p["kind"] for p in fast.limit_points] == [p["kind"] for p in plain.limit_points]


def test_a_step_the_fast_path_cannot_take_falls_back_to_the_sparse_lu():
    membrane = w.Membrane(w.Case(aspect=8, delta=1.2, nodes=21), compiled=True)
    corrector = build_corrector(membrane.problem, "pressure")
    assert corrector.step_call is not None
    y0 = membrane.start("pressure")
    u0 = np.append(y0, 0.0)
    tangent = np.zeros_like(u0)
    tangent[-1] = 1.0
    data = step_data(membrane, "pressure", u0, tangent, 0.1)
    far = u0.copy()
    far[-1] = 50.0  # far off the path: Newton diverges or leaves the membrane
    assert banded_steps(corrector, far, data) is None
    near = u0.copy()
    near[-1] = 0.1
    result = banded_steps(corrector, near, data)
    assert result is not None and np.max(np.abs(result[2])) <= corrector.tolerance


def test_the_banded_option_must_be_a_flag():
    with pytest.raises(InputError, match="continuation option banded must be true or false, got 'yes'"):
        w.ContinuationOptions(banded="yes")
