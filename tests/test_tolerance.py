"""The accepted residual: the tolerance, raised above the rounding floor of stiff or fine meshes."""

from __future__ import annotations

import re

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.path import follow
from wrinkle_casadi.solvers import newton
from wrinkle_casadi.solvers.newton import accepted_residual, newton_rootfinder

# alpha = 30 multiplies the stiffness by about 30, so N = 400 has the rounding floor of a
# neo-Hookean tube at N = 12000 (the floor grows like the stiffness times N)
STIFF = w.Case(nodes=401, aspect=8, delta=1.5, thickness=w.LinearThickness(0.5), fluid_density=0.2,
               material=w.MooneyRivlin(30.0))


@pytest.fixture(scope="module")
def stiff():
    return w.Membrane(STIFF)


def observed_floor(problem, control: str, y: np.ndarray, params: np.ndarray) -> float:
    """Smallest residual norm over five further full Newton steps from a converged ``y``."""
    step = newton_rootfinder("one_step", problem.residual_function(control), problem.jacobian_function(control),
                             tolerance=0.0, max_iter=1, line_search=False)
    norms = []
    for _ in range(5):
        y = np.asarray(step(y, params)).ravel()
        norms.append(float(np.max(np.abs(np.asarray(problem.residual_function(control)(y, params))))))
    return min(norms)


def test_unchanged_where_rounding_is_far_below_the_tolerance():
    problem = w.Membrane(w.Case(nodes=101, aspect=8, delta=1.5)).problem
    assert 0 < problem.residual_floor < 1e-11
    assert accepted_residual(1e-10, problem) == 1e-10
    assert accepted_residual(1e-10) == 1e-10 and accepted_residual(1e-10, object()) == 1e-10


def test_raised_by_powers_of_two_above_the_floor(stiff):
    floor = stiff.problem.residual_floor
    accepted = accepted_residual(1e-10, stiff.problem)
    assert newton.FLOOR_FACTOR * floor <= accepted < 2 * newton.FLOOR_FACTOR * floor
    assert np.log2(accepted / 1e-10) == int(np.log2(accepted / 1e-10)) >= 1


@pytest.mark.parametrize("case", [STIFF, w.Case(nodes=201, aspect=8, delta=1.5, fluid_density=0.2)],
                         ids=["stiff N=400", "neo-Hookean N=200"])
def test_the_estimate_bounds_the_observed_floor(case, measured):
    membrane = w.Membrane(case)
    problem = membrane.problem
    control, y, params, _ = membrane.equilibrium(w.Load("fluid-level", 4.0))
    assert control == "fluid-level"
    seen = observed_floor(problem, "fluid-level", y, params)
    measured("tolerance.floor_ratio", seen / problem.residual_floor)
    assert 0.02 * problem.residual_floor < seen <= problem.residual_floor


def test_stiff_mesh_solves_and_paths_that_failed_at_the_bare_tolerance(stiff, monkeypatch, measured):
    """At the bare 1e-10 the solve stalls and the path cannot start."""
    result = stiff.solve(w.Load("fluid-level", 4.0))
    reference = stiff.solve(w.Load("fluid-level", 4.0), solver="ipopt")
    assert result.converged and reference.converged
    assert np.max(np.abs(result.nodes["r"] - reference.nodes["r"])) < 1e-8
    branch = follow(stiff, "fluid-level", max_steps=3)
    assert branch.termination == "max steps" and len(branch.loads) == 4
    monkeypatch.setattr(newton, "FLOOR_FACTOR", 0.0)  # the bare tolerance: the check can fail
    fresh = w.Membrane(STIFF)
    with pytest.raises(w.ConvergenceError, match="tolerance 1.0e-10") as stalled:
        fresh.solve(w.Load("fluid-level", 4.0))
    reached = re.search(r"residual (\S+) > tolerance", str(stalled.value))  # the message names the residual
    assert reached, str(stalled.value)
    measured("tolerance.stalled_residual", float(reached.group(1)))


def test_a_tolerance_the_user_gives_is_kept_exactly(stiff):
    with pytest.raises(w.ConvergenceError, match="tolerance 1.0e-10"):
        stiff.solve(w.Load("fluid-level", 4.0), options={"tolerance": 1e-10})
    assert stiff.solve(w.Load("fluid-level", 4.0), options={"tolerance": 1e-8}).residual_norm <= 1e-8


def test_parameter_continuation_gets_the_raised_tolerance(stiff):
    """Its ResidualSystem carries the membrane's floor (it ended at once before)."""
    from wrinkle_casadi.parametric import follow_parameter

    branch = follow_parameter(stiff, "M", w.Load("fluid-level", 4.0), to=0.6, max_steps=3)
    assert len(branch.loads) == 4 and branch.termination == "max steps"


def test_chord_searches_keep_the_path_tolerance():
    from wrinkle_casadi.path import load_direction
    from wrinkle_casadi.solvers.continuation import ChordSearch, PathPoint, arclength_weights

    membrane = w.Membrane(w.Case(nodes=21, aspect=4, delta=1.2))
    base, direction = load_direction(membrane, "pressure")
    y = membrane.start("pressure")
    a, b = PathPoint(np.append(y, 0.0), 0.0, 0, 0.1, 0.0), PathPoint(np.append(y, 0.1), 0.1, 0, 0.1, 0.0)
    weights = arclength_weights(y.size)
    given = ChordSearch(membrane.problem, "pressure", a, b, base, direction, weights, 1e-12)
    default = ChordSearch(membrane.problem, "pressure", a, b, base, direction, weights)
    assert given.corrector.tolerance == 1e-12 and default.corrector.tolerance == 1e-10
    u, _ = given.point(0.05)
    residual = np.asarray(membrane.problem.residual_function("pressure")(u[:-1], base + u[-1] * direction))
    assert np.max(np.abs(residual)) <= 1e-12
