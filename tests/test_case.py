"""Case validation: every bad value raises InputError naming the value and what is allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.model.material import MooneyRivlin


@pytest.mark.parametrize(
    "fields, words",
    [
        ({"aspect": 0.0}, ["aspect", "positive", "0.0"]),
        ({"aspect": -3}, ["aspect", "-3"]),
        ({"aspect": math.nan}, ["aspect", "finite"]),
        ({"delta": 0.99}, ["delta", ">= 1", "0.99"]),
        ({"delta": math.inf}, ["delta", "finite"]),
        ({"nodes": 4}, ["nodes", "from 5 to 100001", "4"]),
        ({"nodes": 10.5}, ["nodes", "integer", "10.5"]),
        ({"nodes": True}, ["nodes", "integer"]),
        ({"smooth_width": -0.1}, ["smooth_width", "positive", "-0.1"]),
        ({"energy": "soft"}, ["energy", "relaxed", "standard", "soft"]),
        ({"switching": "fast"}, ["switching", "exact", "smooth", "fast"]),
        ({"prestretch": "none"}, ["prestretch", "none"]),
        ({"end": "free"}, ["end", "axial-force", "free"]),
        ({"fluid_density": 0.0}, ["fluid_density", "positive"]),
        ({"fluid_density": -1.0}, ["fluid_density", "-1.0"]),
        ({"axial_force": math.nan}, ["axial_force", "finite"]),
    ],
)
def test_bad_case_fields(fields, words):
    with pytest.raises(w.InputError) as info:
        w.Case(**fields)
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message


@pytest.mark.parametrize("m", [0.0, 2.0, -0.5, 2.5, math.nan])
def test_thickness_parameter_outside_range(m):
    with pytest.raises(w.InputError, match="M"):
        w.LinearThickness(m)


def test_material_alpha_negative():
    with pytest.raises(w.InputError, match="alpha must be >= 0.*-0.2"):
        MooneyRivlin(-0.2)


def test_tabulated_thickness_validation():
    with pytest.raises(w.InputError, match="positive.*Z/L = 0.5"):
        w.TabulatedThickness((0.0, 0.5, 1.0), (1.0, 0.0, 1.0))
    with pytest.raises(w.InputError, match="cover"):
        w.TabulatedThickness((0.0, 0.5), (1.0, 1.0))
    with pytest.raises(w.InputError, match="increasing"):
        w.TabulatedThickness((0.0, 0.7, 0.5, 1.0), (1.0, 1.0, 1.0, 1.0))
    with pytest.raises(w.InputError, match="finite"):
        w.TabulatedThickness((0.0, 1.0), (1.0, math.nan))


def test_tabulated_thickness_rescaled_to_mean_one():
    table = w.TabulatedThickness((0.0, 1.0), (1.0, 3.0))
    assert table.scale == pytest.approx(0.5)
    s = np.linspace(0, 1, 100001)
    assert np.trapezoid(table(s), s) == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("positions, values, inside", [
    ((0.0, 1.0, 2.0), (1.0, 1.0, 3.0), 1.0),  # rows beyond Z/L = 1 do not enter the mean
    ((-1.0, 0.5, 1.0), (5.0, 1.0, 1.0), None),  # nor rows before 0 (the interpolant inside does)
])
def test_a_table_reaching_beyond_the_membrane_is_rescaled_over_the_membrane(positions, values, inside):
    table = w.TabulatedThickness(positions, values)
    s = np.linspace(0, 1, 200001)
    assert np.trapezoid(table(s), s) == pytest.approx(1.0, rel=1e-9)
    if inside is not None:
        assert table.scale == 1.0 and float(table(0.5)) == pytest.approx(inside)


def test_callable_thickness_checked():
    with pytest.raises(w.InputError, match="positive"):
        w.CallableThickness(lambda s: 1 - 2 * s)
    profile = w.CallableThickness(lambda s: 1 + 0.5 * np.cos(np.pi * s), "cosine")
    assert profile(np.array([0.0]))[0] == pytest.approx(1.5)


def test_linear_law_has_mean_one_and_the_paper_orientation():
    law = w.LinearThickness(0.5)
    assert law(np.array([0.0, 1.0])).tolist() == [0.5, 1.5]  # M < 1: thicker at the top
    s = np.linspace(0, 1, 1001)
    assert np.trapezoid(law(s), s) == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kind, value, words",
    [
        ("volume-ratio", 0.0, ["volume-ratio", "positive"]),
        ("fluid-volume-ratio", -1.0, ["fluid-volume-ratio", "positive"]),
        ("fluid-level", -0.5, ["fluid-level", ">= 0"]),
        ("pressure", math.nan, ["pressure", "finite"]),
        ("temperature", 1.0, ["load kind", "temperature", "pressure"]),
    ],
)
def test_bad_loads(kind, value, words):
    with pytest.raises(w.InputError) as info:
        w.Load(kind, value)
    for word in words:
        assert word in str(info.value)


def test_fluid_load_needs_density():
    membrane = w.Membrane(w.Case(nodes=11))
    with pytest.raises(w.InputError, match="fluid_density"):
        membrane.solve(w.Load("fluid-level", 1.0))


def test_bad_solver_name():
    membrane = w.Membrane(w.Case(nodes=11))
    with pytest.raises(w.InputError, match="solver must be one of newton, ipopt, got 'scipy'"):
        membrane.solve(w.Load("pressure", 0.1), solver="scipy")


def test_case_round_trip_through_dict():
    case = w.Case(aspect=5, thickness=w.LinearThickness(1.25), delta=1.3, end="axial-force", axial_force=0.0,
                  material=MooneyRivlin(0.2), nodes=33, fluid_density=0.4)
    assert w.case_from_dict(case.to_dict()) == case


def test_dimensions_convert_to_dimensionless_case():
    d = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.05, c2_mpa=0.005, density_kg_m3=1000)
    case = d.case(thickness=w.LinearThickness(0.5), delta=1.5)
    assert case.aspect == 8.0
    assert case.material.alpha == pytest.approx(0.1)
    # rho g A0^2 / (C1 H0) = 1000 * 9.81 * 0.01^2 / (5e4 * 1e-4)
    assert case.fluid_density == pytest.approx(0.1962)
    assert d.pressure_scale_kpa == pytest.approx(0.5)  # C1 H0 / A0 = 5e4 Pa * 1e-4 m / 1e-2 m
    with pytest.raises(w.InputError, match="radius_mm must be positive"):
        w.Dimensions(radius_mm=0, length_mm=80, thickness_mm=0.1, c1_mpa=0.05)


def test_result_reported_in_dimensional_units(fluid_result):
    d = w.Dimensions(radius_mm=10, length_mm=80, thickness_mm=0.1, c1_mpa=0.05, c2_mpa=0.005, density_kg_m3=1000)
    out = fluid_result.dimensional(d)
    assert out["fluid_level_mm"] == pytest.approx(60.0)
    assert out["top_position_mm"] == pytest.approx(120.0)
    band = fluid_result.wrinkled[0]
    assert out["wrinkled_mm"][0]["start"] == pytest.approx(band["start"] * 80.0)


def test_user_solver_options_win():
    membrane = w.Membrane(w.Case(nodes=21, delta=1.2))
    loose = membrane.solve(w.Load("pressure", 0.2), options={"tolerance": 1e-3, "max_iter": 1})
    assert loose.residual_norm <= 1e-3
    with pytest.raises(w.ConvergenceError, match="tolerance"):
        membrane.solve(w.Load("pressure", 0.2), options={"tolerance": 1e-30, "max_iter": 3})
