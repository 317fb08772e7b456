"""Relaxed (tension-field) energy W_R (docs/theory.md section 5), exact and smooth switching."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from wrinkle_casadi.model.material import MooneyRivlin, uniaxial_energy
from wrinkle_casadi.model.relaxation import membrane_energy, relaxed_energy, smooth_step
from wrinkle_casadi.results.wrinkles import HOOP, MERIDIONAL, SLACK, TENSE, classify

MATERIAL = MooneyRivlin(0.1)
STRETCH = st.floats(0.3, 4.0, allow_nan=False, allow_infinity=False)
ALPHA = st.floats(0.0, 1.0, allow_nan=False, allow_infinity=False)
WIDTH = st.floats(1e-3, 5e-2, allow_nan=False, allow_infinity=False)
FRACTION = st.floats(0.0, 1.0, allow_nan=False, allow_infinity=False)

_x = ca.SX.sym("x", 2)
_l1, _l2 = _x[0], _x[1]
_alpha = ca.SX.sym("alpha")
_width = ca.SX.sym("width")


def _function(name: str, expr: ca.SX) -> ca.Function:
    """``f(x, alpha, width) -> (value, gradient, Hessian)``."""
    hessian, gradient = ca.hessian(expr, _x)
    return ca.Function(name, [_x, _alpha, _width], [expr, gradient, hessian])


EXACT = _function("exact", relaxed_energy(MATERIAL, _l1, _l2, (_alpha,), "exact"))
SMOOTH = _function("smooth", relaxed_energy(MATERIAL, _l1, _l2, (_alpha,), "smooth", _width))
PLAIN = _function("plain", MATERIAL.strain_energy(_l1, _l2, _alpha))
_s = ca.SX.sym("s")
WBAR = ca.Function("wbar", [_s, _alpha], [uniaxial_energy(MATERIAL, _s, _alpha), ca.gradient(uniaxial_energy(MATERIAL, _s, _alpha), _s)])

# the unguarded smooth blend: the package's weights, every branch at the raw stretches
_s2 = _l2 - _l1**-0.5
_s1 = _l1 - _l2**-0.5
_wt = smooth_step(_s2, _width) * smooth_step(_s1, _width)
_wh = smooth_step(_l1 - 1, _width) * smooth_step(-_s2, _width)
_wm = smooth_step(_l2 - 1, _width) * smooth_step(-_s1, _width)
NAIVE_SMOOTH = _function("naive_smooth", _wt * MATERIAL.strain_energy(_l1, _l2, _alpha) + (1 - _wt) * (
    _wh * uniaxial_energy(MATERIAL, _l1, _alpha) + (1 - _wh) * _wm * uniaxial_energy(MATERIAL, _l2, _alpha)))


def evaluate(function: ca.Function, l1: float, l2: float, alpha: float, width: float = 1e-2):
    value, gradient, hessian = function([l1, l2], alpha, width)
    return float(value), np.array(gradient).ravel(), np.array(hessian)


def wbar(stretch: float, alpha: float) -> tuple[float, float]:
    value, slope = WBAR(stretch, alpha)
    return float(value), float(slope)


def close(a, b, rel: float = 1e-12) -> bool:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return bool(np.all(np.abs(a - b) <= rel * (1.0 + np.abs(a) + np.abs(b))))


# ---------------------------------------------------------------------- the table
@settings(max_examples=80, deadline=None)
@given(l1=STRETCH, l2=STRETCH, alpha=ALPHA, width=WIDTH)
def test_relaxed_energy_never_exceeds_plain_energy(l1, l2, alpha, width):
    w_plain, _, _ = evaluate(PLAIN, l1, l2, alpha)
    w_exact, _, _ = evaluate(EXACT, l1, l2, alpha)
    w_smooth, _, _ = evaluate(SMOOTH, l1, l2, alpha, width)
    tol = 1e-12 * (1 + abs(w_plain))
    assert w_exact <= w_plain + tol
    assert w_smooth <= w_plain + tol
    assert w_exact >= -tol and w_smooth >= -tol


@settings(max_examples=60, deadline=None)
@given(l1=st.floats(0.3, 1.0), l2=st.floats(0.3, 1.0), alpha=ALPHA)
def test_slack_energy_and_stress_vanish(l1, l2, alpha):
    assume(classify(l1, l2) == SLACK)
    value, gradient, hessian = evaluate(EXACT, l1, l2, alpha)
    assert value == 0.0
    assert np.all(gradient == 0.0)
    assert np.all(hessian == 0.0)


@settings(max_examples=60, deadline=None)
@given(l1=STRETCH, l2=STRETCH, alpha=ALPHA)
def test_tense_energy_is_plain_energy(l1, l2, alpha):
    assume(classify(l1, l2) == TENSE)
    value, gradient, hessian = evaluate(EXACT, l1, l2, alpha)
    plain_value, plain_gradient, plain_hessian = evaluate(PLAIN, l1, l2, alpha)
    assert value == pytest.approx(plain_value, rel=1e-14, abs=1e-14)
    assert close(gradient, plain_gradient)
    assert close(hessian, plain_hessian)


@settings(max_examples=60, deadline=None)
@given(l1=st.floats(1.0, 4.0, exclude_min=True), fraction=FRACTION, alpha=ALPHA)
def test_hoop_wrinkled_energy_is_uniaxial_and_hoop_stress_vanishes(l1, fraction, alpha):
    l2 = 0.3 + fraction * (l1**-0.5 - 0.3)
    assume(classify(l1, l2) == HOOP)
    value, gradient, _ = evaluate(EXACT, l1, l2, alpha)
    expected, slope = wbar(l1, alpha)
    assert value == pytest.approx(expected, rel=1e-14, abs=1e-14)
    assert gradient[1] == 0.0  # no hoop stress in the wrinkled region
    assert gradient[0] == pytest.approx(slope, rel=1e-12, abs=1e-14)
    assert gradient[0] == pytest.approx(MooneyRivlin.uniaxial_force(l1, alpha), rel=1e-12, abs=1e-14)


@settings(max_examples=60, deadline=None)
@given(l2=st.floats(1.0, 4.0, exclude_min=True), fraction=FRACTION, alpha=ALPHA)
def test_meridionally_wrinkled_energy_is_uniaxial_in_hoop(l2, fraction, alpha):
    l1 = 0.3 + fraction * (l2**-0.5 - 0.3)
    assume(classify(l1, l2) == MERIDIONAL)
    value, gradient, _ = evaluate(EXACT, l1, l2, alpha)
    expected, slope = wbar(l2, alpha)
    assert value == pytest.approx(expected, rel=1e-14, abs=1e-14)
    assert gradient[0] == 0.0  # no meridional stress
    assert gradient[1] == pytest.approx(slope, rel=1e-12, abs=1e-14)


def test_undeformed_state_counts_as_tense():
    assert classify(1.0, 1.0) == TENSE
    for alpha in (0.0, 0.1, 1.0):
        value, gradient, hessian = evaluate(EXACT, 1.0, 1.0, alpha)
        _, _, plain_hessian = evaluate(PLAIN, 1.0, 1.0, alpha)
        assert value == 0.0 and np.all(gradient == 0.0)
        np.testing.assert_allclose(hessian, plain_hessian, rtol=1e-14, atol=0)
        # the stiffness of W, not zero (which the slack branch would give)
        assert np.all(np.linalg.eigvalsh(hessian) > 1.0)


def test_standard_energy_is_plain_energy_everywhere():
    expr = membrane_energy(MATERIAL, _l1, _l2, (_alpha,), energy="standard")
    standard = _function("standard", expr)
    for l1, l2 in [(0.5, 0.5), (2.0, 0.5), (0.5, 2.0), (1.3, 1.2)]:
        assert evaluate(standard, l1, l2, 0.2)[0] == pytest.approx(evaluate(PLAIN, l1, l2, 0.2)[0], rel=1e-15)
    with pytest.raises(ValueError, match="'elastic'"):
        membrane_energy(MATERIAL, _l1, _l2, (_alpha,), energy="elastic")
    with pytest.raises(ValueError, match="'heaviside'"):
        relaxed_energy(MATERIAL, _l1, _l2, (_alpha,), switching="heaviside")
    with pytest.raises(ValueError, match="width"):
        relaxed_energy(MATERIAL, _l1, _l2, (_alpha,), switching="smooth")


# ---------------------------------------------------------------------- C1 continuity
OFFSET = 1e-7


def _check_c1_across(lo: tuple[float, float], hi: tuple[float, float], alpha: float,
                     hessian_jump: float | None = None) -> None:
    """W_R and its gradient differ by O(offset) between two points 2*OFFSET apart."""
    v_lo, g_lo, h_lo = evaluate(EXACT, *lo, alpha)
    v_hi, g_hi, h_hi = evaluate(EXACT, *hi, alpha)
    slope = max(np.max(np.abs(g_lo)), np.max(np.abs(g_hi)))
    curvature = max(np.max(np.abs(h_lo)), np.max(np.abs(h_hi)))
    assert abs(v_hi - v_lo) <= 3 * OFFSET * (1 + slope) + 1e-13 * (1 + abs(v_lo))
    assert np.max(np.abs(g_hi - g_lo)) <= 3 * OFFSET * (1 + curvature) + 1e-12 * (1 + slope)
    if hessian_jump is not None:
        # the points do straddle the boundary: second derivatives jump by O(1) there
        assert np.max(np.abs(h_hi - h_lo)) >= hessian_jump


@settings(max_examples=50, deadline=None)
@given(l1=st.floats(1.001, 4.0), alpha=ALPHA)
def test_c1_across_tense_hoop_boundary(l1, alpha):
    edge = l1**-0.5
    lo, hi = (l1, edge - OFFSET), (l1, edge + OFFSET)
    assert classify(*lo) == HOOP and classify(*hi) == TENSE
    # W22 on the tense side is 8 (1 + alpha l1^2), 0 on the wrinkled side
    _check_c1_across(lo, hi, alpha, hessian_jump=7.0)


@settings(max_examples=50, deadline=None)
@given(l2=st.floats(1.001, 4.0), alpha=ALPHA)
def test_c1_across_tense_meridional_boundary(l2, alpha):
    edge = l2**-0.5
    lo, hi = (edge - OFFSET, l2), (edge + OFFSET, l2)
    assert classify(*lo) == MERIDIONAL and classify(*hi) == TENSE
    _check_c1_across(lo, hi, alpha, hessian_jump=7.0)


@settings(max_examples=50, deadline=None)
@given(l2=st.floats(0.3, 0.99), alpha=ALPHA)
def test_c1_across_hoop_slack_boundary(l2, alpha):
    lo, hi = (1 - OFFSET, l2), (1 + OFFSET, l2)
    assert classify(*lo) == SLACK and classify(*hi) == HOOP
    # Wbar''(1) = 6 (1 + alpha)
    _check_c1_across(lo, hi, alpha, hessian_jump=5.0)


@settings(max_examples=50, deadline=None)
@given(l1=st.floats(0.3, 0.99), alpha=ALPHA)
def test_c1_across_meridional_slack_boundary(l1, alpha):
    lo, hi = (l1, 1 - OFFSET), (l1, 1 + OFFSET)
    assert classify(*lo) == SLACK and classify(*hi) == MERIDIONAL
    _check_c1_across(lo, hi, alpha, hessian_jump=5.0)


def test_boundary_values_match_from_both_sides():
    """On the tense-hoop boundary itself W = Wbar and W2 = 0 (the reason for C1)."""
    for l1 in (1.2, 2.0, 3.5):
        for alpha in (0.0, 0.5):
            value, gradient, _ = evaluate(PLAIN, l1, l1**-0.5, alpha)
            expected, slope = wbar(l1, alpha)
            assert value == pytest.approx(expected, rel=1e-13)
            assert gradient[0] == pytest.approx(slope, rel=1e-13)
            assert abs(gradient[1]) <= 1e-12


# ---------------------------------------------------------------------- smooth switching
def test_smooth_step_shape():
    s, w = ca.SX.sym("s"), ca.SX.sym("w")
    step = ca.Function("step", [s, w], [smooth_step(s, w), ca.gradient(smooth_step(s, w), s)])
    for width in (1e-3, 0.1):
        assert float(step(-width, width)[0]) == 0.0 and float(step(width, width)[0]) == 1.0
        assert float(step(-2 * width, width)[0]) == 0.0 and float(step(3 * width, width)[0]) == 1.0
        assert float(step(0.0, width)[0]) == 0.5
        assert float(step(-width, width)[1]) == 0.0 and float(step(width, width)[1]) == 0.0
        values = [float(step(t * width, width)[0]) for t in np.linspace(-1, 1, 41)]
        assert np.all(np.diff(values) > 0)


@settings(max_examples=80, deadline=None)
@given(l1=STRETCH, l2=STRETCH, alpha=ALPHA, width=WIDTH)
def test_smooth_equals_exact_outside_the_bands(l1, l2, alpha, width):
    indicators = (l2 - l1**-0.5, l1 - l2**-0.5, l1 - 1, l2 - 1)
    assume(min(abs(g) for g in indicators) >= 1.001 * width)
    v_exact, g_exact, h_exact = evaluate(EXACT, l1, l2, alpha)
    v_smooth, g_smooth, h_smooth = evaluate(SMOOTH, l1, l2, alpha, width)
    assert v_smooth == pytest.approx(v_exact, rel=1e-13, abs=1e-14)
    assert close(g_smooth, g_exact)
    assert close(h_smooth, h_exact, rel=1e-10)


def _convergence_points(width: float) -> tuple[np.ndarray, np.ndarray]:
    """A uniform grid of (0.3, 4)^2 plus points across every boundary at offsets within +-1.5 width."""
    grid = np.linspace(0.3, 4.0, 121)
    a, b = np.meshgrid(grid, grid)
    l1, l2 = [a.ravel()], [b.ravel()]
    offsets = np.linspace(-1.5, 1.5, 31) * width
    for s in np.linspace(0.3, 4.0, 60):
        if s > 1:
            l1 += [np.full_like(offsets, s), s**-0.5 + offsets]      # tense - hoop, tense - meridional
            l2 += [s**-0.5 + offsets, np.full_like(offsets, s)]
        else:
            l1 += [1 + offsets, np.full_like(offsets, s)]            # hoop - slack, meridional - slack
            l2 += [np.full_like(offsets, s), 1 + offsets]
    u, v = np.meshgrid(offsets, offsets)                            # the corner (1, 1)
    l1.append(1 + u.ravel())
    l2.append(1 + v.ravel())
    return np.concatenate(l1), np.concatenate(l2)


def _max_smooth_error(width: float, alpha: float) -> float:
    l1, l2 = _convergence_points(width)
    n = l1.size
    exact = EXACT.map(n)(np.vstack([l1, l2]), alpha, width)[0]
    smooth = SMOOTH.map(n)(np.vstack([l1, l2]), alpha, width)[0]
    return float(np.max(np.abs(np.array(smooth) - np.array(exact))))


def test_convergence_points_cross_every_boundary():
    l1, l2 = _convergence_points(1e-2)
    states = set(classify(l1, l2).tolist())
    assert states == {TENSE, HOOP, MERIDIONAL, SLACK}
    # the boundary points include points on the tense-hoop curve within the band
    s2 = l2 - l1**-0.5
    assert np.sum((np.abs(s2) < 1e-2) & (l1 > 1.1)) > 100


@pytest.mark.parametrize("alpha", [0.0, 0.1, 1.0])
def test_smooth_switch_converges_at_second_order(alpha, measured):
    # W_R is C1 and the step is exact outside |indicator| < width, so a consistent blend
    # differs from W_R by (W - Wbar) = O(s^2) = O(width^2) inside the band: order 2.
    widths = (1e-2, 5e-3, 2.5e-3)
    errors = [_max_smooth_error(w, alpha) for w in widths]
    orders = [np.log2(errors[k] / errors[k + 1]) for k in range(len(errors) - 1)]
    measured(f"smooth_rate.errors[{alpha:g}]", errors)
    measured(f"smooth_rate.orders[{alpha:g}]", orders)
    assert min(orders) >= 1.8, f"max errors {errors}, observed orders {orders}"
    assert errors[-1] < 1e-4 * (1 + alpha)


def test_smooth_energy_on_tense_hoop_boundary_is_close_to_exact():
    l1, width, alpha = 4.0, 1e-3, 0.1
    value, _, _ = evaluate(SMOOTH, l1, l1**-0.5, alpha, width)
    expected, _ = wbar(l1, alpha)
    assert value == pytest.approx(expected, rel=1e-3)


# ---------------------------------------------------------------------- NaN guards
# States where some unused branch (or the unguarded blend) is singular or overflows.
GUARD_STATES = [
    (0.5, 1e-9), (1e-9, 0.5), (1e-9, 1e-9), (1e-3, 1e-3), (0.5, 1e-3),
    (2.0, 1e-9), (1e-9, 2.0), (2.0, 1e-80), (1e-80, 2.0),
    (0.5, 1e-60), (0.5, 1e-80), (1e-80, 0.5), (1e-60, 1e-60), (1e-100, 1e-100), (0.5, 1e-120),
]
# States at which the unguarded smooth blend is not finite (0 * inf in a derivative)
POWER_STATES = [(0.5, 1e-60), (0.5, 1e-80), (1e-80, 0.5), (2.0, 1e-80), (1e-80, 2.0), (1e-60, 1e-60)]


def _expected_value(l1: float, l2: float, alpha: float) -> float:
    state = int(classify(l1, l2))
    if state == HOOP:
        return wbar(l1, alpha)[0]
    if state == MERIDIONAL:
        return wbar(l2, alpha)[0]
    assert state == SLACK
    return 0.0


@pytest.mark.parametrize("state", GUARD_STATES)
@pytest.mark.parametrize("function", [EXACT, SMOOTH], ids=["exact", "smooth"])
def test_derivatives_finite_where_unused_branches_are_singular(function, state):
    alpha = 0.1
    value, gradient, hessian = evaluate(function, *state, alpha, 1e-2)
    assert np.isfinite(value) and np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian))
    assert value == pytest.approx(_expected_value(*state, alpha), rel=1e-13, abs=0)


@pytest.mark.parametrize("state", POWER_STATES)
def test_guards_are_needed_unguarded_blend_is_not_finite(state):
    """The previous test has power: without guards the derivatives are NaN at these states."""
    _, gradient, hessian = evaluate(NAIVE_SMOOTH, *state, 0.1, 1e-2)
    assert not (np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian)))
    _, gradient, hessian = evaluate(SMOOTH, *state, 0.1, 1e-2)
    assert np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian))


@pytest.mark.parametrize("state", [(0.0, 0.5), (0.5, 0.0), (0.0, 0.0), (2.0, 0.0), (0.0, 2.0), (0.5, 1e-300),
                                   (-0.1, 0.5)])
def test_exact_switching_finite_at_degenerate_stretches(state):
    value, gradient, hessian = evaluate(EXACT, *state, 0.1)
    assert np.isfinite(value) and np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian))


@pytest.mark.parametrize("state", [(0.0, 0.5), (0.5, 0.0), (2.0, 0.0), (0.0, 2.0)])
def test_smooth_switching_finite_at_zero_stretch(state):
    value, gradient, hessian = evaluate(SMOOTH, *state, 0.1, 1e-2)
    assert np.isfinite(value) and np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian))


@pytest.mark.parametrize("state", [(0.5, 1e-200), (1e-200, 0.5), (2.0, 1e-160), (0.5, 1e-300)])
def test_smooth_switching_finite_at_extremely_small_stretch(state):
    assert _exact_finite(state)
    _, gradient, hessian = evaluate(SMOOTH, *state, 0.1, 1e-2)
    assert np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian))


def _exact_finite(state) -> bool:
    value, gradient, hessian = evaluate(EXACT, *state, 0.1)
    return bool(np.isfinite(value) and np.all(np.isfinite(gradient)) and np.all(np.isfinite(hessian)))
