"""Exact sensitivities of reported outputs against central finite differences of re-solved cases."""

from __future__ import annotations

import pytest

import wrinkle_casadi as w
from wrinkle_casadi.fitting.parameters import with_values
from wrinkle_casadi.fitting.sensitivity import sensitivities

CASE = w.Case(nodes=31, aspect=8, delta=1.2, thickness=w.LinearThickness(0.7), material=w.MooneyRivlin(0.1))
VALUES = {"alpha": 0.1, "M": 0.7, "delta": 1.2}


def solved(case, load, output):
    result = w.Membrane(case).solve(load, modes=0)
    return {"pressure": result.pressure, "volume_ratio": result.volume_ratio,
            "band_start": result.wrinkled[0]["start"] if result.wrinkled else None,
            "band_end": result.wrinkled[0]["end"] if result.wrinkled else None}[output]


def central(name, h, value_of):
    plus, _ = with_values(CASE, None, {name: VALUES[name] + h})
    minus, _ = with_values(CASE, None, {name: VALUES[name] - h})
    return (value_of(plus) - value_of(minus)) / (2 * h)


@pytest.mark.parametrize("output, load", [
    ("pressure", w.Load("volume-ratio", 3.0)),
    ("volume_ratio", w.Load("pressure", 1.0)),
    ("band_start", w.Load("volume-ratio", 10.0)),  # the hoop band below the thin top, past the maximum
    ("band_start", w.Load("volume-ratio", 1.1)),
])
def test_output_derivatives_match_finite_differences(output, load):
    exact = sensitivities(CASE, load, output, list(VALUES))
    assert exact.value == pytest.approx(solved(CASE, load, output), rel=1e-12)
    for name in VALUES:
        fd = central(name, 1e-6, lambda case: solved(case, load, output))
        assert exact.derivatives[name] == pytest.approx(fd, rel=2e-6, abs=1e-8), name


@pytest.mark.parametrize("output", ["limit_pressure", "limit_volume_ratio"])
def test_limit_point_derivatives_match_finite_differences(output):
    exact = sensitivities(CASE, None, output, ["alpha", "M"])
    for name in ("alpha", "M"):
        fd = central(name, 1e-5, lambda case: sensitivities(case, None, output, ["alpha"]).value)
        assert exact.derivatives[name] == pytest.approx(fd, rel=1e-6), name
    # the pressure maximum is the path's located limit point
    from wrinkle_casadi.path import follow

    first = next(lp for lp in follow(w.Membrane(CASE), "pressure", max_volume_ratio=20).limit_points
                 if lp["kind"] == "maximum")
    key = "pressure" if output == "limit_pressure" else "volume_ratio"
    assert exact.value == pytest.approx(first[key], rel=1e-7)


@pytest.mark.parametrize("args, message", [
    (("energy", None), "output must be one of"),
    (("pressure", w.Load("pressure", 1.0)), "pressure is taken at a volume-ratio load, got a pressure load"),
    (("limit_pressure", w.Load("pressure", 1.0)), "give no load"),
    (("band_end", w.Load("volume-ratio", 3.0)), "band 0 is not there: the state has 0 wrinkled band"),
])
def test_bad_requests_are_refused(args, message):
    output, load = args
    with pytest.raises(w.InputError, match=message):
        sensitivities(CASE, load, output, ["alpha"])


def test_a_case_with_a_fluid_weight_under_gas_volume_control():
    """The volume control holds the fluid weight at 0: the map and the membrane agree, and it is not a parameter."""
    case = w.Case(nodes=21, aspect=8, delta=1.2, fluid_density=0.5)
    exact = sensitivities(case, w.Load("volume-ratio", 2.0), "pressure", ["alpha"])
    assert exact.value == pytest.approx(w.Membrane(case).solve(w.Load("volume-ratio", 2.0), modes=0).pressure, rel=1e-12)
    with pytest.raises(w.InputError, match="fluid_density does not enter a volume-ratio load"):
        sensitivities(case, w.Load("volume-ratio", 2.0), "pressure", ["fluid_density"])
