"""The continuation machinery on residuals with known answers, and on the membrane."""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

import wrinkle_casadi as w
from wrinkle_casadi.path import follow, ipopt_volume_sequence
from wrinkle_casadi.solvers.continuation import (
    ChordSearch,
    PathPoint,
    ResidualSystem,
    arclength_weights,
    bracketed_root,
    extrapolate,
    locate_change,
    locate_limit,
    negative_count,
    pivot_switch,
    trace,
)


def system(expression):
    y, p = ca.MX.sym("y", 2), ca.MX.sym("p", 1)
    return ResidualSystem(ca.Function("toy", [y, p], [expression(y, p[0])]))


BASE, DIRECTION = np.zeros(1), np.ones(1)


def test_cubic_extrapolation_is_exact_for_cubics():
    s = [0.0, 0.3, 0.7, 1.2]
    points = [np.array([x**3 - 2 * x, 1 + x]) for x in s]
    assert np.allclose(extrapolate(s, points, 1.5), [1.5**3 - 3.0, 2.5], atol=1e-12)
    assert np.allclose(extrapolate(s[:2], points[:2], 0.5), points[0] + (points[1] - points[0]) * 0.5 / 0.3)


def test_fold_is_passed_and_located(measured):
    """y0^2 + load - 1 = 0: a fold (maximum of the load) at load = 1, y0 = 0."""
    toy = system(lambda y, p: ca.vertcat(y[0] ** 2 + p - 1, y[1] - y[0]))
    raw = trace(toy, "toy", np.array([-1.0, -1.0]), 0.0, BASE, DIRECTION, ds=0.1, max_steps=60,
                monitor=lambda point: "bound" if point.u[0] > 1.0 else None)
    assert raw.termination == "bound"
    loads = np.array([p.load for p in raw.points])
    k = int(np.argmax(loads))
    assert 0 < k < len(loads) - 1
    search = ChordSearch(toy, "toy", raw.points[k - 1], raw.points[k + 1], BASE, DIRECTION, arclength_weights(2))
    u = locate_limit(search)
    assert abs(u[-1] - 1.0) < 1e-10 and abs(u[0]) < 1e-5
    measured("continuation.fold.load", abs(u[-1] - 1.0))
    measured("continuation.fold.y0", abs(u[0]))


def test_pitchfork_is_detected_by_the_determinant_and_located(measured):
    """y0 (y0^2 - (load - 1)) = 0: the trivial branch loses stability at load = 1 (no turn)."""
    toy = system(lambda y, p: ca.vertcat(y[0] ** 3 - (p - 1) * y[0], y[1] - p))
    raw = trace(toy, "toy", np.array([0.0, 0.0]), 0.0, BASE, DIRECTION, ds=0.1, max_steps=40,
                monitor=lambda point: "bound" if point.load > 2 else None)
    negatives = [negative_count(toy, "toy", p.u, BASE, DIRECTION) for p in raw.points]
    loads = [p.load for p in raw.points]
    assert np.all(np.diff(loads) > 0)  # the load never turns
    k = next(i for i in range(1, len(negatives)) if negatives[i] != negatives[i - 1])
    search = ChordSearch(toy, "toy", raw.points[k - 1], raw.points[k], BASE, DIRECTION, arclength_weights(2))
    before, after = locate_change(search, lambda u: negative_count(toy, "toy", u, BASE, DIRECTION) % 2)
    assert before[-1] <= 1.0 <= after[-1] and after[-1] - before[-1] <= 2e-8  # 1e-8 (1 + |load|)
    measured("continuation.pitchfork.bracket", [before[-1], after[-1]])
    measured("continuation.pitchfork.width", after[-1] - before[-1])


def _counted(f):
    calls = []

    def g(x):
        calls.append(x)
        return f(x), x
    return g, calls


@pytest.mark.parametrize("left, right", [(1.0, 1.0), (1.0, 7.0), (5.0, 0.3)])
def test_bracketed_root_is_superlinear_at_a_kink(left, right):
    """f = left (x - r) below r, right (x - r) above (a limit point where an element changes state)."""
    r = 0.3141592653589793
    f, calls = _counted(lambda x: left * (x - r) if x < r else right * (x - r))
    lo, hi, last = bracketed_root(f, (0.0, -left * r, 0.0), (1.0, right * (1 - r), 1.0), 1e-12)
    assert abs(last[0] - r) < 1e-12 and lo[0] <= r <= hi[0]
    assert len(calls) <= 8  # Illinois alone takes 40 and 42 (to a bracket of 1e-12) at left != right


def test_bracketed_root_closes_on_a_jump_and_gives_up_on_a_failure():
    """A jump at 0.6 (sign change without a zero): the bracket closes on it, the last point is at it."""
    f, calls = _counted(lambda x: -0.2 if x < 0.6 else 1.0)
    lo, hi, last = bracketed_root(f, (0.0, -0.2, 0.0), (1.0, 1.0, 1.0), 1e-9)
    assert lo[0] < 0.6 <= hi[0] and hi[0] - lo[0] <= 1e-9 and abs(last[0] - 0.6) <= 1e-9
    assert len(calls) <= 60
    assert bracketed_root(lambda x: None, (0.0, -1.0, 0), (1.0, 1.0, 1), 1e-9) is None
    assert bracketed_root(lambda x: (x, x), (0.0, 1.0, 0), (1.0, 2.0, 1), 1e-9) is None  # no sign change
    on_root = (0.0, 0.0, "lo")
    assert bracketed_root(lambda x: None, on_root, (1.0, 0.5, "hi"), 1e-9) == (on_root, on_root, on_root)


def test_bifurcation_located_by_the_pivot_agrees_with_bisection():
    """y0 (y0^2 - (load - 1 - 0.2 y1)) = 0, y1 = load: a pitchfork at load 1.25, in fewer solves than bisection."""
    toy = system(lambda y, p: ca.vertcat(y[0] ** 3 - (p - 1 - 0.2 * y[1]) * y[0], y[1] - p))
    raw = trace(toy, "toy", np.array([0.0, 0.0]), 0.0, BASE, DIRECTION, ds=0.3, max_steps=40,
                monitor=lambda point: "bound" if point.load > 2 else None)
    negatives = [negative_count(toy, "toy", p.u, BASE, DIRECTION) for p in raw.points]
    k = next(i for i in range(1, len(negatives)) if negatives[i] != negatives[i - 1])
    key = lambda u: negative_count(toy, "toy", u, BASE, DIRECTION) % 2  # noqa: E731
    located = {}
    for name, indicator in (("bisection", None), ("pivot", pivot_switch(toy, "toy", BASE, DIRECTION))):
        search = ChordSearch(toy, "toy", raw.points[k - 1], raw.points[k], BASE, DIRECTION, arclength_weights(2))
        solves = []
        point = search.point
        search.point = lambda sigma: (solves.append(sigma), point(sigma))[1]
        located[name] = (locate_change(search, key, indicator=indicator), len(solves))
    (b_before, b_after), b_solves = located["bisection"]
    (p_before, p_after), p_solves = located["pivot"]
    for before, after in ((b_before, b_after), (p_before, p_after)):
        assert key(before) == 0 and key(after) == 1 and after[-1] - before[-1] <= 1e-8 * (1 + abs(after[-1]))
    assert abs(p_after[-1] - b_after[-1]) <= 2e-8 and p_before[-1] - 1e-12 <= 1.25 <= p_after[-1] + 1e-12
    assert p_solves <= 12 < b_solves


def test_nan_in_the_residual_ends_the_path_with_a_reason(measured):
    """A residual that is NaN past load = 1.5 (1e-300 sqrt(1.5 - load)): all points before are kept."""
    toy = system(lambda y, p: ca.vertcat(y[0] - p + 1e-300 * ca.sqrt(1.5 - p), y[1] + p))
    raw = trace(toy, "toy", np.zeros(2), 0.0, BASE, DIRECTION, ds=0.2, max_steps=200)
    assert raw.termination == "non-finite residual"
    loads = np.array([p.load for p in raw.points])
    assert np.all(np.diff(loads) > 0) and 0.5 < loads[-1] < 1.5 and len(loads) > 2
    assert "NaN or infinity" in raw.message
    assert all(np.all(np.isfinite(p.u)) for p in raw.points)
    measured("continuation.nan.last_load", loads[-1])
    measured("continuation.nan.steps", len(loads) - 1)
    near = re.search(r"near load (\S+)$", raw.message)  # the message names the prediction's load
    assert near and float(near.group(1)) > 1.5, raw.message  # the prediction that stepped past the NaN
    measured("continuation.nan.prediction", float(near.group(1)))


def test_interrupt_keeps_the_points():
    toy = system(lambda y, p: ca.vertcat(y[0] - p, y[1] + p))
    count = []

    def monitor(point):
        count.append(point)
        if len(count) == 5:
            raise KeyboardInterrupt
        return None

    raw = trace(toy, "toy", np.zeros(2), 0.0, BASE, DIRECTION, ds=0.1, monitor=monitor)
    assert raw.termination == "interrupted" and len(raw.points) == 6


@pytest.fixture(scope="module")
def filled():
    return w.Membrane(w.Case(nodes=41, delta=1.5, thickness=w.LinearThickness(1.5), fluid_density=0.2))


def test_band_events_fire_where_the_band_changes(filled, measured):
    branch = follow(filled, "fluid-level", max_volume_ratio=3.0)
    kinds = [e["event"] for e in branch.events]
    # the whole-length band splits at the fluid surface; later its upper part vanishes
    assert kinds[:2] == ["splits", "vanishes"] and all(e["located"] for e in branch.events)
    measured("continuation.band_events.split", branch.events[0]["load"])
    measured("continuation.band_events.vanishes", branch.events[1]["load"])
    split = branch.events[0]
    # just below the located level the band is whole, just above it is split
    below = filled.solve(w.Load("fluid-level", split["load"] - 1e-4))
    above = filled.solve(w.Load("fluid-level", split["load"] + 1e-4))
    assert len(below.wrinkled) == 1 and len(above.wrinkled) == 2


def test_band_events_by_the_indicator_agree_with_bisection(filled):
    """Each event of the filled tube: the same change bracketed as bisection brackets it, in fewer solves."""
    from wrinkle_casadi.path import _signature, element_stretches, load_direction, load_scale, point_quantities, state_switch

    branch = follow(filled, "fluid-level", max_volume_ratio=3.0)
    base, direction = load_direction(filled, "fluid-level")
    states = [np.append(y, load) for y, load in zip(branch.unknowns, branch.arrays["load"])]
    weights = arclength_weights(states[0].size - 1, load_scale(filled, "fluid-level"))
    key = lambda u: _signature(point_quantities(filled, "fluid-level", u, base, direction)["wrinkled"])  # noqa: E731
    switch = state_switch(lambda u: element_stretches(filled, "fluid-level", u, base, direction))
    assert len(branch.events) >= 2
    for event in branch.events:
        k0, k1 = event["between"]
        located = {}
        for name, indicator in (("bisection", None), ("indicator", switch)):
            search = ChordSearch(filled.problem, "fluid-level", PathPoint(states[k0], 0, 0, 0, 0),
                                 PathPoint(states[k1], 0, 0, 0, 0), base, direction, weights)
            solves, point = [], search.point
            search.point = lambda sigma, point=point, solves=solves: (solves.append(sigma), point(sigma))[1]
            before, after = locate_change(search, key, indicator=indicator)
            assert key(before) == key(states[k0]) and key(after) != key(states[k0])
            assert abs(after[-1] - before[-1]) <= 1e-8 * (1 + abs(after[-1]))
            located[name] = after[-1], len(solves)
        assert abs(located["indicator"][0] - located["bisection"][0]) <= 2e-8 * (1 + abs(located["bisection"][0]))
        assert located["indicator"][1] < located["bisection"][1]


def test_restart_reproduces_the_original_path(filled, measured):
    original = follow(filled, "fluid-level", max_steps=12)
    restarted = follow(filled, "fluid-level", max_steps=6, restart=(original, 6))
    assert len(restarted) == 4 + 6  # three points of history, the restart point, six steps
    np.testing.assert_allclose(restarted.arrays["load"][4:], original.arrays["load"][7:], rtol=0, atol=1e-10)
    np.testing.assert_allclose(restarted.unknowns[4:], original.unknowns[7:], rtol=0, atol=1e-9)
    measured("continuation.restart.load", np.max(np.abs(restarted.arrays["load"][4:] - original.arrays["load"][7:])))
    measured("continuation.restart.unknowns", np.max(np.abs(restarted.unknowns[4:] - original.unknowns[7:])))


def test_restart_from_a_saved_file(filled, tmp_path):
    from wrinkle_casadi.results.branch import Branch

    original = follow(filled, "fluid-level", max_steps=8)
    path = original.save(str(tmp_path / "b.npz"))
    restarted = follow(filled, "fluid-level", max_steps=4, restart=(Branch.load(path), 4))
    np.testing.assert_allclose(restarted.arrays["load"][4:], original.arrays["load"][5:], atol=1e-10)
    with pytest.raises(w.InputError, match="restart point"):
        follow(filled, "fluid-level", restart=(original, 99))
    with pytest.raises(w.InputError, match="same case and control"):
        follow(filled, "fluid-volume", restart=(original, 2))


def test_ipopt_sequence_matches_the_newton_path(measured):
    """The paper's two routes through a path: same pressure at the same volume to 1e-7."""
    membrane = w.Membrane(w.Case(nodes=41, aspect=20, delta=1.2, thickness=w.LinearThickness(0.75)))
    branch = follow(membrane, "volume", to=4.5 * membrane.prestretch_volume)
    ratios = branch.volume_ratio[1:]
    pressures = ipopt_volume_sequence(membrane, ratios)
    assert np.max(np.abs(pressures - branch.pressure[1:])) < 1e-7
    assert branch.pressure.max() > branch.pressure[-1]  # the sequence passes the pressure maximum
    measured("continuation.ipopt.difference", np.max(np.abs(pressures - branch.pressure[1:])))
    measured("continuation.ipopt.volumes", len(ratios))
    measured("continuation.ipopt.p_max", branch.pressure.max())
    measured("continuation.ipopt.p_end", branch.pressure[-1])


def test_delta_one_path_starts_from_the_undeformed_state():
    membrane = w.Membrane(w.Case(nodes=31, delta=1.0))
    branch = follow(membrane, "pressure", to=0.5)
    assert branch.termination == "reached target"
    assert np.allclose(branch.r[0], 1.0) and np.allclose(branch.z[0], membrane.problem.grid)
    assert branch.pressure[-1] == pytest.approx(0.5) and branch.volume_ratio[-1] > 1


def test_a_diverging_full_newton_iteration_is_stopped_at_once():
    """Newton on atan(y) = 1 diverges from y = 5: the step-length test stops it.

    Without the test it would run its six steps to |y| ~ 1e20 (at N = 6400 such a run
    took 3.7 s in the LU); here it stops after the first step that grows, reports a
    finite residual (a failed step, to be halved) and converges from a near guess.
    """
    from wrinkle_casadi.solvers.continuation import build_corrector, newton_steps, solve_on_hyperplane

    y, p = ca.MX.sym("y", 1), ca.MX.sym("p", 1)
    corrector = build_corrector(ResidualSystem(ca.Function("atan", [y, p], [ca.atan(y) - p])), "x")
    assert corrector.max_iter == 6  # the path corrector takes one CasADi Newton step a call
    # the hyperplane load = 1 (normal along the load), so y must solve atan(y) = 1
    data = corrector.data(np.zeros(1), np.ones(1), np.array([0.0, 0.0]), np.array([0.0, 1.0]), np.ones(2), 1.0)
    u, iterations, _ = newton_steps(corrector, np.array([5.0, 1.0]), data)
    assert iterations == -2 and abs(u[0]) > 3.0  # stopped on the first growing step
    u, iterations, norm = solve_on_hyperplane(corrector, np.array([5.0, 1.0]), data)
    assert u is None and np.isfinite(norm) and norm > 0.1
    u, iterations, norm = solve_on_hyperplane(corrector, np.array([1.2, 1.0]), data)
    assert u is not None and abs(u[0] - np.tan(1.0)) < 1e-10 and 2 <= iterations <= 6


def test_a_newton_step_into_nan_is_halved_back(monkeypatch):
    """log(y) = 1 from y = 12: the first full step lands at y = -5.8, where log is NaN.

    CasADi's rootfinder reports success there (its norm skips NaN entries); the corrector
    halves the step back to y = 3.1 and converges to e.  Without the halving the step
    is lost as a non-finite residual.
    """
    from wrinkle_casadi.solvers.continuation import build_corrector, corrector as corrector_module, solve_on_hyperplane

    y, p = ca.MX.sym("y", 1), ca.MX.sym("p", 1)
    corrector = build_corrector(ResidualSystem(ca.Function("log", [y, p], [ca.log(y) - p])), "x")
    data = corrector.data(np.zeros(1), np.ones(1), np.array([0.0, 0.0]), np.array([0.0, 1.0]), np.ones(2), 1.0)
    u, iterations, norm = solve_on_hyperplane(corrector, np.array([12.0, 1.0]), data)
    assert u is not None and abs(u[0] - np.e) < 1e-10 and norm <= 1e-10
    monkeypatch.setattr(corrector_module, "NAN_HALVINGS", 0)
    u, _, norm = solve_on_hyperplane(corrector, np.array([12.0, 1.0]), data)
    assert u is None and np.isnan(norm)


def test_a_singular_bordered_jacobian_is_a_failed_step_not_a_nan():
    """y^3 = load on the hyperplane load = 0.5: at y = 0 the bordered Jacobian is singular.

    Started at y = 0 with the load on the hyperplane at 0.5, Newton must solve with a
    singular matrix (CSparse refuses it): a failed step with a finite residual, which the
    path halves, not a 'non-finite residual' that ends it.
    """
    from wrinkle_casadi.solvers.continuation import build_corrector, newton_steps, solve_on_hyperplane

    y, p = ca.MX.sym("y", 1), ca.MX.sym("p", 1)
    corrector = build_corrector(ResidualSystem(ca.Function("cube", [y, p], [y**3 - p])), "x")
    data = corrector.data(np.zeros(1), np.ones(1), np.array([0.0, 0.0]), np.array([0.0, 1.0]), np.ones(2), 0.5)
    u, iterations, _ = newton_steps(corrector, np.array([0.0, 0.5]), data)  # J_y = 3 y^2 = 0 there
    assert iterations < 0 and u is not None and np.all(np.isfinite(u))
    u, _, norm = solve_on_hyperplane(corrector, np.array([0.0, 0.5]), data)
    assert u is None and norm == pytest.approx(0.5)
