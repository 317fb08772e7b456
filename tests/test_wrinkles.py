"""Wrinkled intervals located inside elements (docs/theory.md section 13), on hand-made stretches."""

from __future__ import annotations

import numpy as np
import pytest

from wrinkle_casadi.results.wrinkles import HOOP, MERIDIONAL, SLACK, TENSE, classify, state_margin, wrinkled_intervals

GRID = np.linspace(0.0, 10.0, 11)  # 10 elements of length 1, midpoints 0.5, 1.5, ..., 9.5
C = 1.44**-0.5  # natural width at l1 = 1.44: 1/1.2


def approx_intervals(intervals, expected):
    assert len(intervals) == len(expected)
    for got, (start, end, kind) in zip(intervals, expected):
        assert got["kind"] == kind
        assert got["start"] == pytest.approx(start, abs=1e-12)
        assert got["end"] == pytest.approx(end, abs=1e-12)


def test_all_tense_has_no_interval():
    l1 = np.full(10, 1.2)
    l2 = np.full(10, 1.0)
    assert np.all(classify(l1, l2) == TENSE)
    assert wrinkled_intervals(l1, l2, GRID) == []


def test_hoop_band_in_the_middle_by_linear_interpolation():
    l1 = np.full(10, 1.44)
    l2 = np.array([0.9, 0.9, 0.9, 0.75, 0.8, 0.8, 0.8, 0.85, 0.9, 0.9])
    assert classify(l1, l2).tolist() == [TENSE] * 3 + [HOOP] * 4 + [TENSE] * 3
    # s2 = l2 - l1^-1/2 changes sign between midpoints 2.5 (s2 = 0.9 - C) and 3.5 (0.75 - C) ...
    start = 2.5 + (0.9 - C) / ((0.9 - C) - (0.75 - C))      # = 2.5 + 0.0667/0.15 = 2.9444
    # ... and between midpoints 6.5 (0.8 - C) and 7.5 (0.85 - C)
    end = 6.5 + (0.8 - C) / ((0.8 - C) - (0.85 - C))        # = 6.5 + 0.0333/0.05 = 7.1667
    assert start == pytest.approx(2.9444444444444, abs=1e-10)
    assert end == pytest.approx(7.1666666666667, abs=1e-10)
    approx_intervals(wrinkled_intervals(l1, l2, GRID), [(start / 10, end / 10, "hoop")])


def test_band_on_non_uniform_grid_uses_element_midpoints():
    grid = np.array([1.0, 1.5, 2.5, 4.0, 4.5, 6.0])  # starts at 1: positions are relative to grid[0]
    l1 = np.full(5, 1.44)
    l2 = np.array([0.9, 0.75, 0.8, 0.9, 0.9])
    mid = 0.5 * (grid[1:] + grid[:-1])  # 1.25, 2.0, 3.25, 4.25, 5.25
    start = mid[0] + (mid[1] - mid[0]) * (0.9 - C) / (0.15)
    end = mid[2] + (mid[3] - mid[2]) * (0.8 - C) / (0.8 - 0.9)
    approx_intervals(wrinkled_intervals(l1, l2, grid), [((start - 1) / 5, (end - 1) / 5, "hoop")])


def test_band_touching_the_ends():
    l1 = np.full(10, 1.44)
    l2 = np.array([0.7, 0.7, 0.9, 0.9, 0.9, 0.9, 0.9, 0.9, 0.78, 0.7])
    first_end = 1.5 + (0.7 - C) / ((0.7 - C) - (0.9 - C))
    last_start = 7.5 + (0.9 - C) / ((0.9 - C) - (0.78 - C))
    approx_intervals(wrinkled_intervals(l1, l2, GRID),
                     [(0.0, first_end / 10, "hoop"), (last_start / 10, 1.0, "hoop")])
    # all wrinkled: the whole membrane
    approx_intervals(wrinkled_intervals(l1, np.full(10, 0.7), GRID), [(0.0, 1.0, "hoop")])


def test_hoop_band_next_to_slack_band():
    l1 = np.array([1.2, 1.2, 1.2, 1.1, 1.1, 1.1, 0.95, 0.95, 0.9, 0.9])
    l2 = np.array([1.0, 1.0, 1.0, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8])
    assert classify(l1, l2).tolist() == [TENSE] * 3 + [HOOP] * 3 + [SLACK] * 4
    # tense - hoop: s2 = l2 - l1^-1/2 of each element, midpoints 2.5 and 3.5
    a, b = 1.0 - 1.2**-0.5, 0.8 - 1.1**-0.5
    start = 2.5 + a / (a - b)
    # hoop - slack: l1 - 1, midpoints 5.5 (0.1) and 6.5 (-0.05)
    middle = 5.5 + 0.1 / 0.15
    approx_intervals(wrinkled_intervals(l1, l2, GRID),
                     [(start / 10, middle / 10, "hoop"), (middle / 10, 1.0, "slack")])


def test_meridional_band_next_to_slack_band():
    l1 = np.array([0.6, 0.6, 0.6, 0.6, 0.6, 0.6, 1.0, 1.0, 1.0, 1.0])
    l2 = np.array([0.9, 0.9, 1.3, 1.2, 2.0, 2.0, 2.0, 2.0, 2.0, 2.0])
    assert classify(l1, l2).tolist() == [SLACK] * 2 + [MERIDIONAL] * 4 + [TENSE] * 4
    # slack - meridional: l2 - 1 between midpoints 1.5 (-0.1) and 2.5 (0.3)
    first = 1.5 + (-0.1) / (-0.1 - 0.3)
    # meridional - tense: s1 = l1 - l2^-1/2 between midpoints 5.5 and 6.5
    a, b = 0.6 - 2.0**-0.5, 1.0 - 2.0**-0.5
    second = 5.5 + a / (a - b)
    approx_intervals(wrinkled_intervals(l1, l2, GRID),
                     [(0.0, first / 10, "slack"), (first / 10, second / 10, "meridional")])


def test_transition_without_indicator_is_placed_midway():
    # hoop directly next to meridional, and slack directly next to tense: no indicator, midway
    l1 = np.array([1.2, 1.2, 1.2, 1.2, 1.2, 0.5, 0.5, 0.9, 0.9, 1.2])
    l2 = np.array([1.0, 1.0, 0.5, 0.5, 0.5, 2.0, 2.0, 0.9, 0.9, 1.0])
    assert classify(l1, l2).tolist() == [TENSE] * 2 + [HOOP] * 3 + [MERIDIONAL] * 2 + [SLACK] * 2 + [TENSE]
    hoop_start = 1.5 + (1.0 - 1.2**-0.5) / ((1.0 - 1.2**-0.5) - (0.5 - 1.2**-0.5))
    # meridional - slack does have one: l2 - 1 between midpoints 6.5 (1.0) and 7.5 (-0.1)
    slack_start = 6.5 + 1.0 / (1.0 + 0.1)
    approx_intervals(wrinkled_intervals(l1, l2, GRID),
                     [(hoop_start / 10, 0.5, "hoop"), (0.5, slack_start / 10, "meridional"),
                      (slack_start / 10, 0.9, "slack")])


def test_classify_ties_count_as_tense():
    # on the tense-hoop boundary l2 = l1^-1/2 exactly (4 * 0.25 = 1), and its twin
    assert classify(4.0, 0.5) == TENSE
    assert classify(0.5, 4.0) == TENSE
    assert classify(1.0, 1.0) == TENSE
    assert classify(np.array([4.0, 4.0, 0.5, 0.5]), np.array([0.5, 0.4999, 4.0, 3.9999])).tolist() == [
        TENSE, HOOP, TENSE, MERIDIONAL]
    # l1 = 1 with l2 < 1 is not hoop (l1 > 1 is strict): slack, and its twin
    assert classify(1.0, 0.9) == SLACK
    assert classify(0.9, 1.0) == SLACK
    assert classify(0.5, 0.5) == SLACK


def test_tied_element_is_tense_and_boundary_sits_at_its_midpoint():
    l1 = np.full(10, 4.0)
    l2 = np.array([0.6, 0.6, 0.5, 0.45, 0.45, 0.45, 0.45, 0.45, 0.45, 0.45])
    assert classify(l1, l2).tolist() == [TENSE] * 3 + [HOOP] * 7
    # s2 = 0 exactly in element 2 (midpoint 2.5): the interpolated boundary is at 2.5
    approx_intervals(wrinkled_intervals(l1, l2, GRID), [(0.25, 1.0, "hoop")])


def test_state_margin_changes_sign_exactly_where_the_classification_changes():
    """Across each boundary of the table: tense where the margin is >= 0, wrinkled (not slack) where it is > 0."""
    rng = np.random.default_rng(3)
    for a, b, positive in ((TENSE, HOOP, TENSE), (TENSE, MERIDIONAL, TENSE), (HOOP, SLACK, HOOP),
                           (MERIDIONAL, SLACK, MERIDIONAL)):
        l1, l2 = rng.uniform(0.6, 1.6, 20000), rng.uniform(0.6, 1.6, 20000)
        if {a, b} == {TENSE, HOOP}:  # close to the tie: l2 = l1^-1/2 (1 + 1e-9 x)
            l2 = l1**-0.5 * (1 + 1e-9 * rng.uniform(-2, 2, l1.size))
        state = classify(l1, l2)
        both = (state == a) | (state == b)
        margin = state_margin(a, b, l1[both], l2[both])
        assert both.sum() > 100
        assert np.array_equal(margin >= 0 if positive == TENSE else margin > 0, state[both] == positive)
    assert state_margin(TENSE, SLACK, 1.0, 1.0) is None
