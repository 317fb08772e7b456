"""Fold curves: pressure limit points continued in a case parameter, and their cusp.

Checked against the located limit points of independent one-parameter paths
(``path.follow`` on a fresh membrane at each value) and, near the cusp, against
volume-controlled solves of the same case.
"""

from __future__ import annotations

import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.folds import FoldCurve, FoldSystem, fold_start, follow_fold
from wrinkle_casadi.path import follow

NODES = 41
SAMPLES = (1.2, 1.4, 1.5, 1.6, 1.61)


def tube(delta: float = 1.2, nodes: int = NODES, **kw) -> w.Membrane:
    """The prestretch study's uniform tube: L = 8, fixed ends, alpha = 0.1."""
    return w.Membrane(w.Case(aspect=8.0, delta=delta, nodes=nodes, **kw))


def path_limits(membrane: w.Membrane) -> list[dict]:
    return follow(membrane, "pressure", max_volume_ratio=25).limit_points


@pytest.fixture(scope="module")
def curve() -> FoldCurve:
    """The maximum at delta = 1.2, up through the cusp and back along the minimum to 1.15."""
    return follow_fold(tube(), "delta", bounds=(1.15, 2.0), samples=SAMPLES)


def test_the_fold_turns_back_in_delta_at_one_cusp(curve):
    assert curve.termination == "bound" and curve.value[-1] < 1.2
    [cusp] = curve.cusps
    assert cusp["located"] and cusp["turn"] == "maximum"
    assert 1.6 < cusp["delta"] < 1.65  # the study: the pair merges between 1.6 and 1.7
    assert cusp["delta"] == pytest.approx(1.61410, abs=1e-4)
    assert cusp["pressure"] == pytest.approx(1.59292, abs=1e-4)
    assert np.max(curve.value) <= cusp["delta"] + 1e-12
    # a maximum of the pressure before the cusp, a minimum after it
    k = cusp["between"][0]
    assert set(curve.kind[: k + 1]) == {"maximum"} and set(curve.kind[k + 2 :]) == {"minimum"}
    assert np.all(curve.pressure[k + 2 :] > cusp["pressure"])
    assert np.all(curve.residual_norm <= 1e-10)


def test_the_curvature_of_the_path_vanishes_at_the_cusp(curve):
    """p'' along the one-parameter path: negative at a maximum, positive at a minimum, 0 at the cusp."""
    cusp = curve.cusp
    assert abs(cusp["curvature"]) < 1e-8 * np.max(np.abs(curve.curvature))
    assert np.all((curve.curvature < 0) == (curve.kind == "maximum"))


def test_fold_pressures_equal_the_limit_points_of_one_parameter_paths(curve):
    assert curve.start["pressure"] == pytest.approx(curve.start["path_pressure"], abs=1e-12)
    assert [(s["delta"], s["kind"]) for s in curve.samples] == [
        (1.2, "maximum"), (1.4, "maximum"), (1.5, "maximum"), (1.6, "maximum"), (1.61, "maximum"),
        (1.61, "minimum"), (1.6, "minimum"), (1.5, "minimum"), (1.4, "minimum"), (1.2, "minimum")]
    for delta in (1.4, 1.5, 1.6):
        limits = path_limits(tube(delta))
        assert [lp["kind"] for lp in limits] == ["maximum", "minimum"]
        for lp in limits:
            [s] = [s for s in curve.samples if s["delta"] == delta and s["kind"] == lp["kind"]]
            assert s["converged"]
            assert s["pressure"] == pytest.approx(lp["pressure"], abs=1e-7)
            assert s["volume_ratio"] == pytest.approx(lp["volume_ratio"], abs=1e-5)


def test_beyond_the_cusp_a_path_has_no_limit_point(curve):
    delta = curve.cusp["delta"]
    assert path_limits(tube(delta + 0.01)) == []
    assert [lp["kind"] for lp in path_limits(tube(delta - 0.01))] == ["maximum", "minimum"]


def test_the_pair_closes_as_a_three_halves_power(curve):
    """p_max - p_min ~ (delta_c - delta)^(3/2) near a cusp."""
    gap = {}
    for delta in (1.6, 1.61):
        p = {s["kind"]: s["pressure"] for s in curve.samples if s["delta"] == delta}
        gap[delta] = p["maximum"] - p["minimum"]
    distance = {d: curve.cusp["delta"] - d for d in gap}
    exponent = np.log(gap[1.6] / gap[1.61]) / np.log(distance[1.6] / distance[1.61])
    assert exponent == pytest.approx(1.5, abs=0.05)


def test_the_pair_next_to_the_cusp_is_there_under_volume_control(curve):
    """2e-4 below the cusp the pair lies within one step of a pressure path; volume control sees it."""
    delta = round(curve.cusp["delta"] - 2e-4, 6)
    near = follow_fold(tube(), "delta", bounds=(1.15, 2.0), samples=(delta,))
    peak, dip = near.samples
    assert (peak["kind"], dip["kind"]) == ("maximum", "minimum") and 0 < peak["pressure"] - dip["pressure"] < 1e-5
    membrane = tube(delta)

    def pressure(ratio: float) -> float:
        return membrane.solve(w.Load("volume-ratio", ratio)).pressure

    assert pressure(peak["volume_ratio"]) == pytest.approx(peak["pressure"], abs=1e-9)
    assert pressure(dip["volume_ratio"]) == pytest.approx(dip["pressure"], abs=1e-9)
    h = 0.25 * (dip["volume_ratio"] - peak["volume_ratio"])
    assert pressure(peak["volume_ratio"] - h) < peak["pressure"] and pressure(peak["volume_ratio"] + h) < peak["pressure"]
    assert pressure(dip["volume_ratio"] + h) > dip["pressure"]


def test_extended_jacobian_matches_finite_differences():
    membrane = tube(nodes=21)
    fold = FoldSystem(membrane)
    u, params = fold_start(fold, follow(membrane, "pressure", max_volume_ratio=25), path_limits(membrane)[0])
    residual = fold.system.residual_function()
    jacobian = np.asarray(fold.system.jacobian_function()(u, params)[0])
    assert jacobian.shape == (fold.size, fold.size)
    assert np.max(np.abs(np.asarray(residual(u, params)))) < 1e-6  # the located limit is nearly a fold already
    rng = np.random.default_rng(3)
    for _ in range(3):
        v = rng.standard_normal(u.size)
        h = 1e-6
        fd = (np.asarray(residual(u + h * v, params)) - np.asarray(residual(u - h * v, params))).ravel() / (2 * h)
        assert np.max(np.abs(fd - jacobian @ v)) < 1e-6 * (1 + np.max(np.abs(fd)))


def test_continuation_in_M_and_alpha_matches_independent_paths():
    start = tube(nodes=31)
    in_m = follow_fold(start, "M", to=0.8, samples=(0.9,))
    assert in_m.termination == "reached target" and in_m.value[-1] == 0.8
    for m, pressure in ((0.9, in_m.samples[0]["pressure"]), (0.8, in_m.pressure[-1])):
        [lp, _] = path_limits(tube(nodes=31, thickness=w.LinearThickness(m)))
        assert lp["kind"] == "maximum" and pressure == pytest.approx(lp["pressure"], abs=1e-7)
    # the maximum also ends in a cusp as the material stiffens (alpha up)
    in_alpha = follow_fold(start, "alpha", bounds=(0.05, 1.0))
    [cusp] = in_alpha.cusps
    assert 0.15 < cusp["alpha"] < 0.18
    assert path_limits(tube(nodes=31, material=w.MooneyRivlin(cusp["alpha"] + 0.01))) == []
    assert len(path_limits(tube(nodes=31, material=w.MooneyRivlin(cusp["alpha"] - 0.01)))) == 2


def test_target_at_the_end_of_the_range_and_the_minimum_as_start():
    down = follow_fold(tube(nodes=31), "delta", to=1.0)
    assert down.termination == "reached target" and down.value[-1] == 1.0
    [lp, _] = path_limits(tube(1.0, nodes=31))
    assert down.pressure[-1] == pytest.approx(lp["pressure"], abs=1e-7)
    up = follow_fold(tube(1.5, nodes=31), "delta", limit="minimum", to=1.55)
    assert up.termination == "reached target" and set(up.kind) == {"minimum"}
    [_, lp] = path_limits(tube(1.55, nodes=31))
    assert up.pressure[-1] == pytest.approx(lp["pressure"], abs=1e-7)


def test_save_and_load(curve, tmp_path):
    path = curve.save(str(tmp_path / "fold"))
    back = FoldCurve.load(path)
    assert back.cusps == curve.cusps and back.samples == curve.samples and back.parameter == "delta"
    assert np.array_equal(back.pressure, curve.pressure) and list(back.kind) == list(curve.kind)
    assert len(back) == len(curve)
    with pytest.raises(w.ResultFileError, match="does not exist"):
        FoldCurve.load(str(tmp_path / "missing.npz"))
    np.savez(tmp_path / "other.npz", metadata=np.array('{"format": "something else"}'))
    with pytest.raises(w.ResultFileError, match="format"):
        FoldCurve.load(str(tmp_path / "other.npz"))


def test_bad_input():
    membrane = tube(nodes=21)
    with pytest.raises(w.InputError, match="case parameter must be one of"):
        follow_fold(membrane, "aspect")
    with pytest.raises(w.InputError, match="limit must be one of"):
        follow_fold(membrane, limit="saddle")
    with pytest.raises(w.InputError, match="must differ"):
        follow_fold(membrane, to=1.2)
    with pytest.raises(w.InputError, match="must lie in"):
        follow_fold(membrane, "M", to=2.5)
    with pytest.raises(w.InputError, match="must contain the start value"):
        follow_fold(membrane, bounds=(1.3, 2.0))
    with pytest.raises(w.InputError, match="pressure path of the same case"):
        follow_fold(membrane, path=follow(membrane, "volume", to=1.5 * membrane.prestretch_volume))
    with pytest.raises(w.ConvergenceError, match="no located maximum"):
        follow_fold(tube(1.7, nodes=21))


def test_a_compiled_membrane_gives_the_interpreted_fold():
    """The fold system takes the symbolic kernels whatever the problem evaluates with."""
    case = tube(nodes=21).case
    interpreted = follow_fold(w.Membrane(case, compiled=False), "delta", to=1.3)
    compiled = follow_fold(w.Membrane(case, compiled=True), "delta", to=1.3)
    assert compiled.termination == interpreted.termination
    assert np.max(np.abs(compiled.pressure - interpreted.pressure)) < 1e-9
