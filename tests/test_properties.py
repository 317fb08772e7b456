"""Property tests over random valid cases: finite energies and residuals, small loads converge,
and no solve ever reports convergence above its tolerance."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import wrinkle_casadi as w

cases = st.builds(
    lambda aspect, m, delta, alpha, nodes, end, switching: w.Case(
        aspect=aspect, thickness=w.LinearThickness(m), delta=delta, material=w.MooneyRivlin(alpha), nodes=nodes,
        end=end, switching=switching, smooth_width=0.01, fluid_density=0.2),
    aspect=st.floats(2.0, 20.0), m=st.floats(0.3, 1.7), delta=st.floats(1.0, 2.5), alpha=st.floats(0.0, 0.5),
    nodes=st.integers(11, 41), end=st.sampled_from(["fixed", "axial-force"]),
    switching=st.sampled_from(["exact", "smooth"]),
)
SETTINGS = settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(case=cases, scale=st.floats(0.5, 1.5), seed=st.integers(0, 2**16))
def test_energy_and_residual_are_finite_near_the_prestretched_state(case, scale, seed):
    membrane = w.Membrane(case)
    problem = membrane.problem
    rng = np.random.default_rng(seed)
    x = membrane.start("pressure") * (1 + 0.05 * rng.standard_normal(problem.size)) * np.where(
        np.arange(problem.size) % 2 == 0, scale, 1.0)
    params = membrane.parameters(pressure=0.2, level=0.5 * membrane.prestretch.top_position)
    for control in ("pressure", "fluid-level"):
        residual = np.asarray(problem.residual_function(control)(x, params))
        jacobian = np.asarray(problem.jacobian_function(control)(x, params)[0].nonzeros())
        assert np.all(np.isfinite(residual)) and np.all(np.isfinite(jacobian))
    energy = [float(v) for v in problem.energy(x, params)[:5]]
    assert np.all(np.isfinite(energy)) and energy[1] >= 0  # strain energy is non-negative


@SETTINGS
@given(case=cases, pressure=st.floats(0.0, 0.15))
def test_newton_from_the_prestretched_state_converges_for_small_loads(case, pressure):
    # exact switching (the default): the smooth blend is not convex inside its band
    # (docs/theory.md, 5.3), and on coarse meshes Newton can stall there
    case = case.replace(switching="exact")
    result = w.Membrane(case).solve(w.Load("pressure", pressure))
    assert result.converged and result.residual_norm <= 1e-10


@SETTINGS
@given(case=cases, ratio=st.floats(0.5, 4.0), kind=st.sampled_from(["volume-ratio", "fluid-level", "pressure"]),
       tolerance=st.sampled_from([1e-6, 1e-9, 1e-11]))
def test_a_solve_never_reports_convergence_above_its_tolerance(case, ratio, kind, tolerance):
    membrane = w.Membrane(case)
    value = {"volume-ratio": ratio, "fluid-level": ratio * 2, "pressure": ratio}[kind]
    try:
        result = membrane.solve(w.Load(kind, value), options={"tolerance": tolerance})
    except w.ConvergenceError as exc:
        assert str(exc) and "\n" not in str(exc).split(": ")[0]
        return
    assert result.converged and result.residual_norm <= tolerance
    independent = np.asarray(membrane.problem.residual_function(
        {"volume-ratio": "volume", "fluid-level": "fluid-level", "pressure": "pressure"}[kind])(
        *_unknowns(membrane, result, kind))).ravel()
    assert np.max(np.abs(independent)) <= tolerance


def _unknowns(membrane, result, kind):
    """The unknowns and parameters of a result, rebuilt from its nodes (an independent check)."""
    full = np.empty(2 * result.nodes["r"].size)
    full[0::2], full[1::2] = result.nodes["r"], result.nodes["z"]
    x = full[membrane.problem.free]
    if kind == "volume-ratio":
        return np.append(x, result.pressure), membrane.load_parameters(w.Load(kind, result.loading["value"]))
    return x, membrane.load_parameters(w.Load(kind, result.loading["value"]))
