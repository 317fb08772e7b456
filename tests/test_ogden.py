"""The Ogden material (docs/theory.md section 4): the neo-Hookean term, derivatives, Ogden's fit of
Treloar's data given in MPa, continuation in a term's modulus, and its validation."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wrinkle_casadi as w
from wrinkle_casadi.cli import main
from wrinkle_casadi.model.material import MooneyRivlin, Ogden, material_from_dict
from wrinkle_casadi.parametric import follow_parameter

STRETCH = st.floats(0.4, 3.0, allow_nan=False, allow_infinity=False)
TRELOAR_MPA = {"name": "ogden", "mu": [0.63, 0.0012, -0.01], "alpha": [1.3, 5.0, -2.0]}
NEO = Ogden(mu=(2.0,), alpha=(2.0,))


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH)
def test_one_term_with_alpha_2_is_neo_hookean(l1, l2):
    assert NEO.strain_energy(l1, l2, *NEO.parameter_values()) == pytest.approx(
        MooneyRivlin.strain_energy(l1, l2, 0.0), rel=1e-14, abs=1e-14)


def test_one_term_with_alpha_2_solves_as_neo_hookean():
    load = w.Load("volume-ratio", 1.5)
    ogden = w.Membrane(w.Case(nodes=41, material=NEO)).solve(load)
    neo = w.Membrane(w.Case(nodes=41, material=MooneyRivlin(0.0))).solve(load)
    assert abs(ogden.pressure - neo.pressure) < 1e-12
    assert np.max(np.abs(ogden.nodes["r"] - neo.nodes["r"])) < 1e-12


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH)
def test_derivatives_of_the_treloar_fit_match_finite_differences_and_closed_form(l1, l2):
    material = material_from_dict(TRELOAR_MPA)
    values = material.parameter_values()
    x = ca.SX.sym("x", 2)
    energy = material.strain_energy(x[0], x[1], *values)
    function = ca.Function("ogden", [x], [energy, ca.gradient(energy, x)])
    _, gradient = (np.array(v).ravel() for v in function([l1, l2]))
    h = 1e-6
    for k, step in enumerate(np.eye(2) * h):
        fd = (float(function(np.array([l1, l2]) + step)[0]) - float(function(np.array([l1, l2]) - step)[0])) / (2 * h)
        assert fd == pytest.approx(gradient[k], rel=1e-6, abs=1e-7)
    # dW/dl1 = sum mu_k (l1^(a_k - 1) - l1^(-a_k - 1) l2^-a_k)
    closed = sum(m * (l1 ** (a - 1) - l1 ** (-a - 1) * l2**-a) for m, a in zip(material.mu, material.alpha))
    assert gradient[0] == pytest.approx(closed, rel=1e-12, abs=1e-14)


def test_treloar_fit_in_mpa_through_dimensions():
    dims = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.2, material=TRELOAR_MPA)
    case = dims.case(delta=1.2, nodes=21)
    assert case.material.mu == pytest.approx((0.63 / 0.2, 0.0012 / 0.2, -0.01 / 0.2), rel=1e-15)
    assert case.material.alpha == (1.3, 5.0, -2.0)
    assert case.material.shear_modulus() * dims.c1_mpa == pytest.approx((0.63 * 1.3 + 0.006 + 0.02) / 2, rel=1e-14)
    assert dims.to_dict()["material"] == TRELOAR_MPA
    with pytest.raises(w.InputError, match="c2_mpa must be 0"):
        w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.2, c2_mpa=0.02, material=TRELOAR_MPA)
    with pytest.raises(w.InputError, match="shear modulus .* must be positive, got -0.4095"):
        w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.2,
                     material={"name": "ogden", "mu": [-0.63], "alpha": [1.3]})


def test_cli_dimensional_treloar(capsys):
    assert main(["solve", "--radius-mm", "10", "--length-mm", "80", "--thickness-mm", "0.1", "--c1-mpa", "0.2",
                 "--material", "ogden", "--ogden-mu", "0.63,0.0012,-0.01", "--ogden-alpha", "1.3,5.0,-2.0",
                 "--delta", "1.2", "--pressure", "0.5", "--nodes", "21", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    expected = material_from_dict(TRELOAR_MPA, c1=0.2)
    assert material_from_dict(out["case"]["material"]) == expected
    assert out["dimensions"]["material"] == TRELOAR_MPA
    result = w.solve(w.Case(aspect=8, delta=1.2, nodes=21, material=expected), w.Load("pressure", 0.5))
    assert out["volume"] == pytest.approx(result.volume, rel=1e-12)


def test_validation():
    with pytest.raises(w.InputError, match="same number of terms, got 1 and 2"):
        Ogden(mu=(1.0,), alpha=(1.0, 2.0))
    with pytest.raises(w.InputError, match="mu must be a list of one or more numbers"):
        Ogden(mu=(), alpha=())
    with pytest.raises(w.InputError, match="alpha_1 must be nonzero"):
        Ogden(mu=(1.0,), alpha=(0.0,))
    with pytest.raises(w.InputError, match="shear modulus .* must be positive, got -1"):
        Ogden(mu=(1.0,), alpha=(-2.0,))
    material = Ogden(mu=[0.63, -0.01], alpha=np.array([1.3, -2.0]))  # any sequence, stored as tuples
    assert material.mu == (0.63, -0.01) and material.alpha == (1.3, -2.0)
    assert material.parameter_names == ("mu_1", "mu_2", "alpha_1", "alpha_2")
    assert material.with_value("alpha_2", -3.0).alpha == (1.3, -3.0)
    with pytest.raises(w.InputError, match="'alpha' is not a parameter of the ogden material"):
        material.with_value("alpha", 1.0)


def test_parameter_path_in_a_modulus_matches_independent_solves():
    case = w.Case(nodes=21, delta=1.2, material=Ogden(mu=(2.0, 0.1), alpha=(2.0, -2.0)))
    load = w.Load("pressure", 0.5)
    branch = follow_parameter(w.Membrane(case), "mu_2", load, to=0.5)
    assert branch.termination == "reached target"
    for k in (len(branch) // 2, len(branch) - 1):
        material = case.material.with_value("mu_2", float(branch.loads[k]))
        result = w.Membrane(case.replace(material=material)).solve(load)
        assert np.max(np.abs(result.nodes["r"] - branch.r[k])) < 1e-9
    with pytest.raises(w.InputError, match="--to for alpha_1 is not allowed: the Ogden shear modulus"):
        follow_parameter(w.Membrane(case), "alpha_1", load, to=-0.5)
