"""Residuals and Jacobians of the discrete potential against finite differences (docs/theory.md sections 6 and 10)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wrinkle_casadi
from wrinkle_casadi.discretisation.problem import Problem
from wrinkle_casadi.model.supports import SUPPORTS
from wrinkle_casadi.results.wrinkles import classify

CONTROLS = ("pressure", "fluid-level", "volume", "fluid-volume")
FD_STEP = 1e-6


def end_options(end: str) -> dict[str, float]:
    """Every option of the support ``end`` at 2 (a dead force of 2, a spring of stiffness 2, ...), or at
    10 where the support refuses 2 for the 8-long tube of ``problem`` (a spring's rest below L)."""
    support = SUPPORTS[end]
    return {option.key: 2.0 if support.case_conflict({option.key: 2.0}, 8.0, 1.2) is None else 10.0
            for option in support.options}


@pytest.fixture(scope="module")
def problem() -> Problem:
    case = wrinkle_casadi.Case(nodes=21, delta=1.2, thickness=wrinkle_casadi.LinearThickness(0.5),
                               fluid_density=0.2)
    return Problem(case)


def nodal_state(problem: Problem, radius: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(r, z) at the nodes: a cylinder of ``radius`` at z = delta Z, slightly perturbed."""
    rng = np.random.default_rng(seed)
    n = problem.elements
    r = radius + rng.uniform(-0.02, 0.02, n + 1)
    z = problem.case.delta * problem.grid + np.concatenate([[0.0], rng.uniform(-0.02, 0.02, n - 1), [0.0]])
    return r, z


def unknowns_and_parameters(problem: Problem, control: str, radius: float, seed: int):
    r, z = nodal_state(problem, radius, seed)
    full = np.empty(2 * r.size)
    full[0::2], full[1::2] = r, z
    x = full[problem.free]
    support = problem.support.defaults(problem.case, 1.0, z[-1])  # the case's options, as a membrane sets them
    params = problem.parameters(pressure=0.3, level=5.0, bottom_radius=r[0], top_radius=r[-1],
                                top_position=z[-1], volume=1.01 * math.pi * radius**2 * z[-1],
                                fluid_volume=0.9 * math.pi * radius**2 * 5.0, **support)
    if control == "volume":
        y = np.concatenate([x, [0.3]])  # the pressure is the extra unknown
    elif control == "fluid-volume":
        y = np.concatenate([x, [5.0]])  # the level is the extra unknown
    else:
        y = x
    return y, params


def stationary_function(problem: Problem, control: str):
    """Numeric ``L(y, parameters)`` of a control (docs/theory.md section 6.2)."""
    if control in ("pressure", "fluid-level"):
        return lambda y, params: float(problem.energy(y, params)[0])
    y_sym, lagrangian = problem.unknowns(control)
    (params_sym,) = [s for s in ca.symvar(lagrangian) if s.name() == "parameters"]
    function = ca.Function("L", [y_sym, params_sym], [lagrangian])
    return lambda y, params: float(function(y, params))


def central_gradient(f, y: np.ndarray, step: float = FD_STEP) -> np.ndarray:
    out = np.empty(y.size)
    for k in range(y.size):
        e = np.zeros(y.size)
        e[k] = step
        out[k] = (f(y + e) - f(y - e)) / (2 * step)
    return out


def assert_states_away_from_boundaries(problem: Problem, y: np.ndarray, params: np.ndarray) -> None:
    """The finite differences must not straddle a state boundary (W_R is only C1)."""
    out = problem.energy(y[: problem.size], params)
    l1, l2 = np.asarray(out[6]).ravel(), np.asarray(out[7]).ravel()
    for g in (l2 - l1**-0.5, l1 - l2**-0.5, l1 - 1, l2 - 1):
        assert np.min(np.abs(g)) > 1e-3
    nodes = np.asarray(out[5]).ravel()
    assert np.min(np.abs(nodes[1::2] - 5.0)) > 1e-3  # no node at the fluid surface


STATES = [(0.8, 1), (0.8, 2), (1.05, 3)]  # r ~ 0.8: hoop-wrinkled; r ~ 1.05: tense


def test_states_cover_wrinkled_and_tense(problem):
    seen = set()
    for radius, seed in STATES:
        y, params = unknowns_and_parameters(problem, "pressure", radius, seed)
        assert_states_away_from_boundaries(problem, y, params)
        out = problem.energy(y, params)
        seen |= set(classify(np.asarray(out[6]).ravel(), np.asarray(out[7]).ravel()).tolist())
    assert seen == {0, 1}  # tense and hoop


@pytest.mark.parametrize("radius, seed", STATES)
@pytest.mark.parametrize("control", CONTROLS)
def test_residual_is_gradient_of_stationary_function(problem, control, radius, seed, measured):
    y, params = unknowns_and_parameters(problem, control, radius, seed)
    assert_states_away_from_boundaries(problem, y, params)
    residual = np.asarray(problem.residual_function(control)(y, params)).ravel()
    f = stationary_function(problem, control)
    fd = central_gradient(lambda v: f(v, params), y)
    assert residual.shape == y.shape
    measured("derivatives.residual_fd", np.max(np.abs(residual - fd)) / max(1.0, np.max(np.abs(residual))))
    assert np.max(np.abs(residual - fd)) <= 1e-6 * max(1.0, np.max(np.abs(residual)))
    # the residual is not trivially small here, so the comparison means something
    assert np.max(np.abs(residual)) > 1e-2


@pytest.mark.parametrize("radius, seed", STATES)
@pytest.mark.parametrize("control", CONTROLS)
def test_jacobian_is_derivative_of_residual_and_symmetric(problem, control, radius, seed, measured):
    y, params = unknowns_and_parameters(problem, control, radius, seed)
    jac, res = problem.jacobian_function(control)(y, params)
    jacobian = np.array(ca.densify(jac))
    np.testing.assert_allclose(np.asarray(res).ravel(),
                               np.asarray(problem.residual_function(control)(y, params)).ravel(), rtol=1e-14, atol=1e-14)
    residual = problem.residual_function(control)
    fd = np.empty_like(jacobian)
    for k in range(y.size):
        e = np.zeros(y.size)
        e[k] = FD_STEP
        fd[:, k] = (np.asarray(residual(y + e, params)).ravel()
                    - np.asarray(residual(y - e, params)).ravel()) / (2 * FD_STEP)
    scale = max(1.0, np.max(np.abs(jacobian)))
    measured("derivatives.jacobian_fd", np.max(np.abs(jacobian - fd)) / scale)
    measured("derivatives.jacobian_asymmetry", np.max(np.abs(jacobian - jacobian.T)) / scale)
    assert np.max(np.abs(jacobian - fd)) <= 1e-6 * scale
    assert np.max(np.abs(jacobian - jacobian.T)) <= 1e-12 * scale
    sparsity = jac.sparsity()
    assert sparsity.is_symmetric()


def _triplets(problem: Problem, control: str) -> tuple[np.ndarray, np.ndarray, int]:
    sparsity = problem.jacobian_function(control).sparsity_out(0)
    rows, cols = sparsity.get_triplet()
    return np.array(rows), np.array(cols), sparsity.size1()


@pytest.mark.parametrize("control", ["pressure", "fluid-level"])
def test_jacobian_sparsity_is_banded(problem, control):
    rows, cols, n = _triplets(problem, control)
    assert n == problem.size
    # the pattern is the full band of half-width 3 (LAPACK band storage)
    assert set(zip(rows.tolist(), cols.tolist())) == {(a, b) for a in range(n) for b in range(n) if abs(a - b) <= 3}
    # it holds the element coupling (two unknowns interact iff their nodes share an element),
    # and the band entries outside the coupling are exact zeros
    node = problem.free // 2
    coupled = {(a, b) for a in range(n) for b in range(n) if abs(node[a] - node[b]) <= 1}
    jac = problem.jacobian_function(control)(*unknowns_and_parameters(problem, control, 1.05, 3))[0]
    dense = np.array(ca.densify(jac))
    for a, b in zip(rows.tolist(), cols.tolist()):
        if (a, b) not in coupled:
            assert dense[a, b] == 0.0


@pytest.mark.parametrize("control", ["volume", "fluid-volume"])
def test_jacobian_sparsity_is_banded_with_dense_border(problem, control):
    rows, cols, n = _triplets(problem, control)
    assert n == problem.size + 1
    inner = (rows < n - 1) & (cols < n - 1)
    assert int(np.max(np.abs(rows[inner] - cols[inner]))) == 3
    border_cols = set(cols[rows == n - 1].tolist())
    border_rows = set(rows[cols == n - 1].tolist())
    assert set(range(n - 1)) <= border_cols
    assert border_cols == border_rows
    # nothing else far from the diagonal
    assert np.all((np.abs(rows - cols) <= 3) | (rows == n - 1) | (cols == n - 1))


# ---------------------------------------------------------------------- volumes
def cylinder(problem: Problem, radius: float, height: float, z: np.ndarray | None = None):
    n = problem.elements
    z = np.linspace(0.0, height, n + 1) if z is None else z
    full = np.empty(2 * (n + 1))
    full[0::2], full[1::2] = radius, z
    return full[problem.free], dict(bottom_radius=radius, top_radius=radius, top_position=height)


@settings(max_examples=30, deadline=None)
@given(radius=st.floats(0.3, 2.0), height=st.floats(1.0, 20.0),
       cuts=st.lists(st.floats(0.01, 0.99), min_size=19, max_size=19, unique=True))
def test_frustum_volume_of_cylinder_is_exact(problem, radius, height, cuts):
    z = np.concatenate([[0.0], np.sort(cuts) * height, [height]])  # any (non-uniform) nodes
    x, ends = cylinder(problem, radius, height, z)
    volume = float(problem.energy(x, problem.parameters(**ends))[2])
    assert volume == pytest.approx(math.pi * radius**2 * height, rel=1e-14)


@settings(max_examples=30, deadline=None)
@given(radius=st.floats(0.3, 2.0), fraction=st.floats(0.001, 0.999))
def test_fluid_volume_of_cylinder(problem, radius, fraction):
    height = problem.case.delta * problem.case.aspect
    x, ends = cylinder(problem, radius, height)
    level = fraction * height
    out = problem.energy(x, problem.parameters(level=level, **ends))
    assert float(out[4]) == pytest.approx(math.pi * radius**2 * level, rel=1e-13)
    # fluid work: Integral (zw - z)_+ dV = pi R^2 zw^2 / 2
    assert float(out[3]) == pytest.approx(math.pi * radius**2 * level**2 / 2, rel=1e-13)


@pytest.mark.parametrize("node", [1, 7, 10, 19])
def test_fluid_volume_of_cylinder_with_level_at_a_node(problem, node):
    radius, height = 0.9, problem.case.delta * problem.case.aspect
    x, ends = cylinder(problem, radius, height)
    level = float(np.linspace(0.0, height, problem.elements + 1)[node])
    out = problem.energy(x, problem.parameters(level=level, **ends))
    assert float(out[4]) == pytest.approx(math.pi * radius**2 * level, rel=1e-13)
    assert float(out[3]) == pytest.approx(math.pi * radius**2 * level**2 / 2, rel=1e-13)


def test_fluid_volume_of_cylinder_outside_the_membrane(problem):
    radius, height = 0.9, problem.case.delta * problem.case.aspect
    x, ends = cylinder(problem, radius, height)
    below = problem.energy(x, problem.parameters(level=-1.0, **ends))
    assert float(below[4]) == 0.0 and float(below[3]) == 0.0
    above = problem.energy(x, problem.parameters(level=height + 2.0, **ends))
    assert float(above[4]) == pytest.approx(math.pi * radius**2 * height, rel=1e-13)
    # a head of 2 over the full membrane: pi R^2 ((H + 2)^2 - 2^2) / 2
    assert float(above[3]) == pytest.approx(math.pi * radius**2 * ((height + 2) ** 2 - 4) / 2, rel=1e-13)


def test_fluid_level_residual_continuous_as_surface_crosses_a_node(problem):
    y, params = unknowns_and_parameters(problem, "fluid-level", 0.8, 1)
    out = problem.energy(y, params)
    z_node = float(np.asarray(out[5]).ravel()[2 * 11 + 1])
    residual = problem.residual_function("fluid-level")
    lay = problem.parameter_layout["level"]
    values = []
    for level in (z_node - 1e-9, z_node, z_node + 1e-9):
        p = params.copy()
        p[lay] = level
        values.append(np.asarray(residual(y, p)).ravel())
    assert np.max(np.abs(values[2] - values[0])) <= 1e-7
    assert np.max(np.abs(values[1] - values[0])) <= 1e-7


@pytest.mark.parametrize("end", list(SUPPORTS))
@pytest.mark.parametrize("control", CONTROLS)
def test_kernel_assembly_equals_casadi_hessian(control, end):
    """Residual and Jacobian assembled from element and node kernels against casadi.hessian of L."""
    case = wrinkle_casadi.Case(nodes=21, delta=1.5, thickness=wrinkle_casadi.LinearThickness(0.5),
                               fluid_density=0.2, end=end, **end_options(end))
    problem = Problem(case)
    for radius, seed in STATES:
        y, params = unknowns_and_parameters(problem, control, radius, seed)  # z_N is free for axial-force
        reference_residual, reference_jacobian = problem.reference_functions(control)
        jac, res = problem.jacobian_function(control)(y, params)
        ref_jac, ref_res = reference_jacobian(y, params)
        scale = float(np.max(np.abs(np.array(ca.densify(ref_jac)))))
        assert np.max(np.abs(np.array(res) - np.array(ref_res))) < 1e-12 * scale
        assert np.max(np.abs(np.array(ca.densify(jac - ref_jac)))) < 1e-12 * scale
        band, border, corner, res_band = problem.band_function(control)(y, params)
        band, dense = np.array(band), np.array(ca.densify(jac))
        n = problem.size
        for d in range(-3, 4):  # band storage: band[3 + d, j] = J[j + d, j]
            for j in range(max(0, -d), min(n, n - d)):
                assert band[3 + d, j] == dense[j + d, j]
        if control in ("volume", "fluid-volume"):
            np.testing.assert_array_equal(np.array(border).ravel(), dense[:n, n])
            assert float(corner) == dense[n, n]


@pytest.mark.parametrize("end", ["fixed", "axial-force"])
@pytest.mark.parametrize("control", CONTROLS)
def test_load_derivative_equals_forward_mode(control, end):
    """The closed-form dR/d(load) against CasADi forward mode, for every load entry."""
    case = wrinkle_casadi.Case(nodes=21, delta=1.5, thickness=wrinkle_casadi.LinearThickness(0.5),
                               fluid_density=0.2, end=end, **end_options(end))
    problem = Problem(case)
    y, params = unknowns_and_parameters(problem, control, 0.8, 1)
    residual = problem.residual_function(control)
    ys, ps, ds = ca.MX.sym("y", y.size), ca.MX.sym("p", params.size), ca.MX.sym("d", params.size)
    forward = ca.Function("forward", [ys, ps, ds], [ca.jtimes(residual(ys, ps), ps, ds)])
    expected = ("pressure", "level", "volume", "fluid_volume") + (("force",) if end == "axial-force" else ())
    assert set(problem.load_entries) == set(expected)
    for name in problem.load_entries:
        direction = np.zeros(params.size)
        direction[problem.parameter_layout[name]] = 1.0
        ours = np.array(problem.load_derivative_function(control)(y, params, direction)).ravel()
        reference = np.array(forward(y, params, direction)).ravel()
        np.testing.assert_allclose(ours, reference, rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(reference))))
    with pytest.raises(ValueError, match="moves"):
        direction = np.zeros(params.size)
        direction[problem.parameter_layout["width"]] = 1.0
        problem.check_direction(direction)


@pytest.mark.parametrize("radius, seed", STATES)
def test_hand_written_numpy_residual_equals_the_symbolic_one(radius, seed):
    """An independent NumPy implementation of the gas residual (clamped ends)."""
    from wrinkle_casadi.numpy_model import gas_residual

    case = wrinkle_casadi.Case(nodes=21, delta=1.5, thickness=wrinkle_casadi.LinearThickness(0.5))
    problem = Problem(case)
    y, params = unknowns_and_parameters(problem, "pressure", radius, seed)
    ours = np.asarray(problem.residual_function("pressure")(y, params)).ravel()
    hand = gas_residual(y, 0.3, grid=problem.grid, thickness=problem.thickness, alpha=0.1,
                        bottom_radius=problem.parameter(params, "bottom_radius"),
                        top_radius=problem.parameter(params, "top_radius"),
                        top_position=problem.parameter(params, "top_position"))
    np.testing.assert_allclose(hand, ours, rtol=0, atol=1e-12 * np.max(np.abs(ours)))


@pytest.mark.parametrize("layout", ["inflation", "prestretch"])
@pytest.mark.parametrize("control", ["pressure", "volume", "fluid-level", "fluid-volume"])
def test_tangent_system_is_the_jacobian_residual_and_load_derivative(layout, control):
    """One function for the bordered system's pieces, on both layouts and all controls."""
    from wrinkle_casadi.discretisation.problem import Layout

    case = wrinkle_casadi.Case(nodes=11, aspect=4, delta=1.3, fluid_density=0.2)
    problem = Problem(case, Layout(layout, False))
    y = 1.0 + 0.05 * np.random.default_rng(3).standard_normal(problem.jacobian_function(control).size1_in(0))
    params = problem.parameters(pressure=0.4, level=2.0, volume=20.0, fluid_volume=5.0)
    direction = np.zeros(problem.parameter_size)
    direction[problem.parameter_layout["pressure"]] = 1.0
    direction[problem.parameter_layout["level"]] = 0.5
    j, r, d = problem.tangent_system_function(control)(y, params, direction)
    j_ref, r_ref = problem.jacobian_function(control)(y, params)
    d_ref = problem.load_derivative_function(control)(y, params, direction)
    assert float(ca.norm_inf(j - j_ref)) == 0 and float(ca.norm_inf(r - r_ref)) == 0
    assert float(ca.norm_inf(d - d_ref)) <= 1e-14 * (1 + float(ca.norm_inf(d_ref)))
