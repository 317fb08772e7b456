"""The potential as a sum of terms, the control registry, and the assembler on any layout."""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.discretisation.problem import Layout, Problem
from wrinkle_casadi.model import supports
from wrinkle_casadi.model.controls import CONTROLS, control_of, default_control

CASE = dict(nodes=13, aspect=4, delta=1.3, thickness=w.LinearThickness(0.6), fluid_density=0.2)


def state(problem: Problem, control: str, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = problem.unknown_size(control)
    nodes = np.empty(2 * problem.grid.size)
    nodes[0::2], nodes[1::2] = 0.95, problem.case.delta * problem.grid
    y = np.concatenate([nodes[problem.free], [0.3] * (n - problem.size)]) + 0.02 * rng.standard_normal(n)
    lay = problem.parameter_layout
    values = dict(pressure=0.3, level=3.0, volume=12.0, fluid_volume=4.0)
    values.update({name: 1.5 for name in problem.support.parameters})
    return y, problem.parameters(**{k: v for k, v in values.items() if k in lay})


def assert_assembly_matches_reference(problem: Problem, control: str) -> None:
    y, params = state(problem, control)
    jac, res = problem.jacobian_function(control)(y, params)
    ref_jac, ref_res = problem.reference_functions(control)[1](y, params)
    scale = float(np.max(np.abs(np.array(ca.densify(ref_jac)))))
    assert np.max(np.abs(np.array(res) - np.array(ref_res))) < 1e-12 * scale
    assert np.max(np.abs(np.array(ca.densify(jac - ref_jac)))) < 1e-12 * scale
    assert np.max(np.abs(np.array(ref_res))) > 1e-3  # not an equilibrium: the check means something


def test_potential_is_the_sum_of_the_documented_terms():
    problem = Problem(w.Case(**CASE, end="axial-force"))
    y, params = state(problem, "pressure")
    out = dict(zip(problem.energy.name_out(), problem.energy(y, params)))
    p, rho, force = (problem.parameter(params, k) for k in ("pressure", "density", "force"))
    z_top = float(np.asarray(out["nodes"]).ravel()[-1])
    expected = float(out["internal"] - p * out["volume"] - rho * out["fluid_work"]) - force * z_top
    assert float(out["potential"]) == pytest.approx(expected, rel=1e-14)
    assert problem.quantity_names == ("internal", "volume", "fluid_work", "fluid_volume")


@pytest.mark.parametrize("control", list(CONTROLS))
def test_prestretch_layout_is_assembled_by_the_same_kernels(control):
    """Both end radii free, both end heights fixed: end columns gathered entry by entry."""
    problem = Problem(w.Case(**CASE), Layout("prestretch", False), energy="standard")
    assert problem.free[0] == 0 and problem.free[-1] == 2 * problem.elements
    assert_assembly_matches_reference(problem, control)


@dataclasses.dataclass(frozen=True)
class QuarticEnd:
    """A test support with a nonlinear node term, to exercise the generic gathering."""

    name: str = "quartic"
    parameters: tuple[str, ...] = ("quartic_stiffness",)
    loads: tuple[str, ...] = ("quartic_stiffness",)
    top_free: bool = True

    def energy(self, z, scalars):
        return scalars["quartic_stiffness"] * (z - 5.0) ** 4 / 4

    def defaults(self, case, prestretch_force, top_position):
        return {"quartic_stiffness": 1.0}

    def applied_force(self, z, values):
        return -values["quartic_stiffness"] * (z - 5.0) ** 3

    def start_conflict(self, values, prestretch_force):
        return None


@pytest.mark.parametrize("control", list(CONTROLS))
def test_a_new_support_is_one_object(monkeypatch, control):
    """Registering a support is enough: layout, node term and load derivative follow."""
    monkeypatch.setitem(supports.SUPPORTS, "quartic", QuarticEnd())
    case = w.Case(**CASE)
    object.__setattr__(case, "end", "quartic")  # Case validates its ends against its own list
    problem = Problem(case)
    assert "quartic_stiffness" in problem.parameter_layout and problem.free[-1] == 2 * problem.elements + 1
    assert_assembly_matches_reference(problem, control)
    y, params = state(problem, control)
    residual = problem.residual_function(control)
    ys, ps, ds = ca.MX.sym("y", y.size), ca.MX.sym("p", params.size), ca.MX.sym("d", params.size)
    forward = ca.Function("forward", [ys, ps, ds], [ca.jtimes(residual(ys, ps), ps, ds)])
    direction = np.zeros(params.size)
    direction[problem.parameter_layout["quartic_stiffness"]] = 1.0
    ours = np.asarray(problem.load_derivative_function(control)(y, params, direction)).ravel()
    np.testing.assert_allclose(ours, np.asarray(forward(y, params, direction)).ravel(), rtol=0, atol=1e-12)
    z_top = y[problem.size - 1]
    assert ours[problem.size - 1] == pytest.approx((z_top - 5.0) ** 3, rel=1e-12)


def test_registry_names_and_load_kinds():
    assert [c.name for c in CONTROLS.values()] == ["pressure", "volume", "fluid-level", "fluid-volume"]
    assert control_of("volume-ratio") is CONTROLS["volume"] and control_of("fluid-volume") is CONTROLS["fluid-volume"]
    assert default_control(True).name == "fluid-level" and default_control(False).name == "pressure"
    with pytest.raises(w.InputError, match="control must be one of pressure, volume, fluid-level, fluid-volume, "
                                           "got 'volum'"):
        control_of("volum")
    # the load goes from its value at the pre-stretched state: V/Vpre from 1, Vf/Vpre from 0
    assert CONTROLS["volume"].load_value(3.0, 0.5, 10.0) == pytest.approx(20.0)
    assert CONTROLS["fluid-volume"].load_value(3.0, 0.5, 10.0) == pytest.approx(15.0)
    assert CONTROLS["pressure"].load_value(3.0, 0.5, 10.0) == pytest.approx(1.5)
    level = CONTROLS["fluid-volume"].first_unknown(math.pi * 2.0, 1.0, 10.0)
    assert level == pytest.approx(2.0) and CONTROLS["fluid-volume"].first_unknown(1e3, 1.0, 10.0, 0.5) == 5.0


@pytest.mark.parametrize("kind, value, message", [
    ("volume-ratio", 0, "volume-ratio must be positive (relative to the pre-stretched volume), got 0"),
    ("fluid-volume-ratio", -1.0, "fluid-volume-ratio must be positive"),
    ("fluid-level", -0.5, "fluid-level must be >= 0 (height above the bottom end), got -0.5"),
])
def test_load_limits_come_from_the_registry(kind, value, message):
    with pytest.raises(w.InputError) as error:
        w.Load(kind, value)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_assembled_problem_is_immutable():
    problem = Problem(w.Case(**CASE))
    with pytest.raises(AttributeError, match="immutable"):
        problem.terms = ()
    with pytest.raises(ValueError):
        problem.thickness[0] = 2.0
    problem.residual_function("pressure")  # derived functions are still built on first use
    assert problem.residual_function("pressure") is problem.residual_function("pressure")
