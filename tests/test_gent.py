"""The Gent material (docs/theory.md section 4): the neo-Hookean limit, the lock guard, solvers,
dimensional input, continuation and fold curves in jm, and its bad input."""

from __future__ import annotations

import json
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wrinkle_casadi as w
from wrinkle_casadi.model.terms import Element
from wrinkle_casadi.cli import main
from wrinkle_casadi.folds import follow_fold
from wrinkle_casadi.model.material import Gent, MooneyRivlin
from wrinkle_casadi.model.relaxation import membrane_energy, smooth_step
from wrinkle_casadi.parametric import follow_parameter
from wrinkle_casadi.path import follow
from wrinkle_casadi.solvers.newton import newton_solve

STRETCH = st.floats(0.5, 2.5, allow_nan=False, allow_infinity=False)
_l1, _l2, _jm = ca.SX.sym("l1"), ca.SX.sym("l2"), ca.SX.sym("jm")
_W = Gent.strain_energy(_l1, _l2, _jm)
GRADIENT = ca.Function("gent_gradient", [_l1, _l2, _jm], [ca.gradient(_W, _l1), ca.gradient(_W, _l2)])


def test_energy_by_hand_and_on_arrays():
    l1, l2, jm = 1.5, 0.8, 7.0
    excess = l1**2 + l2**2 + 1 / (l1 * l2) ** 2 - 3
    assert Gent.strain_energy(l1, l2, jm) == pytest.approx(-jm * math.log(1 - excess / jm), rel=1e-14)
    values = Gent.strain_energy(np.array([l1, 1.0, 3.0]), np.array([l2, 1.0, 1.0]), jm)
    assert values[0] == pytest.approx(-jm * math.log(1 - excess / jm), rel=1e-14)
    assert values[1] == 0.0 and values[2] == math.inf  # I1 - 3 = 7.1 > jm: locked


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH, jm=st.floats(15.0, 1e4))
def test_automatic_derivatives_equal_closed_form(l1, l2, jm):
    excess = l1**2 + l2**2 + (l1 * l2) ** -2 - 3
    slope = 1 / (1 - excess / jm)
    w1, w2 = 2 * (l1 - l1**-3 * l2**-2) * slope, 2 * (l2 - l2**-3 * l1**-2) * slope
    ad1, ad2 = (float(v) for v in GRADIENT(l1, l2, jm))
    assert ad1 == pytest.approx(w1, rel=1e-12, abs=1e-13) and ad2 == pytest.approx(w2, rel=1e-12, abs=1e-13)


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH)
def test_large_jm_is_neo_hookean(l1, l2):
    gent = Gent.strain_energy(l1, l2, 1e12)
    neo = MooneyRivlin.strain_energy(l1, l2, 0.0)
    assert gent == pytest.approx(neo, rel=1e-11, abs=1e-14)


def test_large_jm_solves_as_neo_hookean():
    load = w.Load("volume-ratio", 1.5)
    gent = w.Membrane(w.Case(nodes=41, material=Gent(1e6))).solve(load)
    neo = w.Membrane(w.Case(nodes=41, material=MooneyRivlin(0.0))).solve(load)
    # W = x + x^2/(2 jm) + ...: the pressures differ by O(1/jm) relative
    assert abs(gent.pressure - neo.pressure) < 1e-6
    assert gent.pressure != neo.pressure


def test_newton_and_ipopt_agree():
    membrane = w.Membrane(w.Case(nodes=41, delta=1.2, thickness=w.LinearThickness(0.75), material=Gent(20.0)))
    load = w.Load("volume-ratio", 1.5)
    newton, ipopt = membrane.solve(load), membrane.solve(load, solver="ipopt")
    for key in ("r", "z"):
        assert np.max(np.abs(newton.nodes[key] - ipopt.nodes[key])) < 1e-8


# ---------------------------------------------------------------------- the lock
LOCKED = [(3.0, 1.0), (1.0, 3.0), (3.0, 0.2), (0.2, 3.0), (3.0, 3.0), (3.0, 3.0**-0.5 + 0.004),
          (3.0**-0.5 + 0.004, 3.0), (1e3, 1e-3), (1e6, 1e-3)]


@pytest.mark.parametrize("switching", ["exact", "smooth"])
@pytest.mark.parametrize("energy", ["relaxed", "standard"])
@pytest.mark.parametrize("state", LOCKED)
def test_energy_is_infinite_with_finite_derivatives_at_the_lock(state, energy, switching):
    """I1 - 3 >= jm = 5 at every state: W_R = +inf, its gradient and Hessian finite, for the element too."""
    term = w.Membrane(w.Case(nodes=11, material=Gent(5.0), energy=energy, switching=switching)).problem.membrane
    scalars = {"width": 1e-2, "jm": 5.0}
    l1s, l2s = ca.SX.sym("l1"), ca.SX.sym("l2")
    density = term.density(l1s, l2s, scalars)
    hessian, gradient = ca.hessian(density, ca.vertcat(l1s, l2s))
    law = ca.Function("law", [l1s, l2s], [density, gradient, hessian])
    value, g, h = law(*state)
    assert float(value) == math.inf
    assert np.all(np.isfinite(np.array(g))) and np.all(np.isfinite(np.array(h)))
    # the element kernel's derivatives: nodes (r0, z0) = (l2, 0), (r1, z1) = (l2, l1 dZ) have stretches (l1, l2)
    l1, l2 = state
    q = ca.SX.sym("q", 4)
    energy_e, _, gradient_e, hessian_e = term.derivatives(Element(q[0], q[1], q[2], q[3], 1.0, 1.0), scalars, True)
    value, g, h = ca.Function("element", [q], [energy_e, gradient_e, hessian_e])([l2, 0.0, l2, l1])
    assert float(value) == math.inf
    assert np.all(np.isfinite(np.array(g))) and np.all(np.isfinite(np.array(h)))


def test_the_guard_of_the_smooth_blend_is_needed():
    """A plain product of a smooth weight and the locked energy has a NaN derivative."""
    x = ca.SX.sym("x", 2)
    weight = smooth_step(x[1] - x[0] ** -0.5, 1e-2)
    naive = weight * Gent.strain_energy(x[0], x[1], 5.0)
    guarded = membrane_energy(Gent(5.0), x[0], x[1], (5.0,), "relaxed", "smooth", 1e-2)
    for expr, finite in ((naive, False), (guarded, True)):
        gradient = np.array(ca.Function("f", [x], [ca.gradient(expr, x)])([3.0, 1.0]))
        assert bool(np.all(np.isfinite(gradient))) is finite


def test_newton_fails_from_a_state_beyond_the_lock():
    membrane = w.Membrane(w.Case(nodes=21, material=Gent(2.0)))
    problem = membrane.problem
    params = membrane.load_parameters(w.Load("pressure", 1.0))
    y, _, _ = newton_solve(problem, "pressure", membrane.start("pressure"), params)
    locked = y.copy()
    locked[0::2] *= 1.8  # radii beyond the lock of jm = 2
    residual = np.asarray(problem.residual_function("pressure")(locked, params)).ravel()
    jacobian = np.asarray(ca.densify(problem.jacobian_function("pressure")(locked, params)[0]))
    assert float(problem.energy(locked, params)[1]) == math.inf
    assert np.all(np.isfinite(residual)) and np.all(np.isfinite(jacobian))
    assert np.max(np.abs(residual)) > 1e9  # the lock's stiffness: no load balances it
    with pytest.raises(w.ConvergenceError):
        newton_solve(problem, "pressure", locked, params)


def test_a_volume_beyond_the_lock_has_no_equilibrium():
    membrane = w.Membrane(w.Case(nodes=21, material=Gent(2.0)))
    assert membrane.solve(w.Load("volume-ratio", 3.0)).converged
    with pytest.raises(w.ConvergenceError):
        membrane.solve(w.Load("volume-ratio", 4.0))  # a radius of 2 everywhere: I1 - 3 > 2


def test_prestretch_at_the_lock_is_refused():
    gent = Gent(2.0)
    lock = gent.lock_stretch()
    assert lock**2 + 2 / lock - 3 == pytest.approx(2.0, rel=1e-14)
    assert w.Case(delta=lock * (1 - 1e-6), material=gent).delta < lock
    with pytest.raises(w.InputError, match=r"must be below the lock stretch 2 of the gent material with jm = 2"):
        w.Case(delta=lock, material=gent)


# ---------------------------------------------------------------------- continuation in jm
def test_parameter_path_in_jm_matches_independent_solves():
    case = w.Case(nodes=21, delta=1.2, thickness=w.LinearThickness(0.75), material=Gent(20.0))
    load = w.Load("pressure", 1.0)
    branch = follow_parameter(w.Membrane(case), "jm", load, to=40.0)
    assert branch.termination == "reached target" and branch.loads[-1] == pytest.approx(40.0, abs=1e-12)
    for k in (len(branch) // 3, len(branch) - 1):
        result = w.Membrane(case.replace(material=Gent(float(branch.loads[k])))).solve(load)
        assert np.max(np.abs(result.nodes["r"] - branch.r[k])) < 1e-9


def test_parameter_path_in_delta_stops_before_the_lock():
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2, material=Gent(2.0)))
    with pytest.raises(w.InputError, match="--to for delta is not allowed: delta"):
        follow_parameter(membrane, "delta", w.Load("pressure", 0.2), to=3.0)


def test_fold_curve_in_jm_ends_at_a_cusp():
    """The pressure maximum and minimum of the tube merge as jm decreases (strain stiffening)."""
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2, material=Gent(50.0)))
    curve = follow_fold(membrane, "jm", to=20.0, samples=(40.0,))
    [cusp] = curve.cusps
    assert cusp["located"] and 20.0 < cusp["jm"] < 40.0
    limits = follow(w.Membrane(w.Case(nodes=21, delta=1.2, material=Gent(40.0))), "pressure",
                    max_volume_ratio=25).limit_points
    assert [lp["kind"] for lp in limits] == ["maximum", "minimum"]
    assert [s["pressure"] for s in curve.samples] == pytest.approx([lp["pressure"] for lp in limits], abs=1e-8)
    beyond = w.Membrane(w.Case(nodes=21, delta=1.2, material=Gent(cusp["jm"] - 2.0)))
    assert follow(beyond, "pressure", max_volume_ratio=25).limit_points == []


# ---------------------------------------------------------------------- command line
def test_cli_dimensional_gent(capsys):
    assert main(["solve", "--radius-mm", "10", "--length-mm", "80", "--thickness-mm", "0.1", "--c1-mpa", "0.2",
                 "--material", "gent", "--jm", "20", "--delta", "1.2", "--pressure", "0.5", "--nodes", "21",
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["case"]["material"] == {"name": "gent", "jm": 20.0}
    assert out["dimensions"]["material"] == {"name": "gent", "jm": 20.0}
    assert out["dimensional"]["pressure_kpa"] == pytest.approx(0.5 * 0.2e3 * 0.1 / 10)


def test_cli_parameter_path_in_jm(capsys, tmp_path):
    png = tmp_path / "jm.png"
    assert main(["path", "--nodes", "21", "--material", "gent", "--jm", "20", "--delta", "1.2", "--control", "jm",
                 "--pressure", "0.5", "--to", "30", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["termination"] == "reached target" and out["points"][-1]["load"] == pytest.approx(30.0)
    assert png.stat().st_size > 10_000
    assert main(["path", "--nodes", "21", "--control", "jm", "--pressure", "0.5"]) == 2
    assert "--control must be one of pressure, volume, fluid-level, fluid-volume, delta, M, alpha" in \
        capsys.readouterr().err
