"""rliable's estimates as the report uses them, against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.experiments.report import (
    estimate,
    probability_of_improvement,
    relative_change,
    steps_to_success,
)


def test_iqm_of_known_scores_is_the_mean_of_the_middle_half() -> None:
    # 8 runs: the IQM drops the lowest 2 and the highest 2, leaving 3, 4, 5, 6 -> 4.5,
    # while the mean (1 + ... + 7 + 100) / 8 is pulled up by the outlier to 16.0.
    est = estimate(np.array([1, 2, 3, 4, 5, 6, 7, 100], dtype=float), reps=500)
    assert est.n == 8
    assert est.iqm == pytest.approx(4.5)
    assert est.mean == pytest.approx(16.0)
    # Any bootstrap resample's mean lies between the smallest and largest score.
    assert 1.0 <= est.mean_low <= est.mean <= est.mean_high <= 100.0


def test_degenerate_scores_give_a_zero_width_interval() -> None:
    est = estimate(np.full(5, 0.7), reps=300)
    assert (est.mean, est.mean_low, est.mean_high) == pytest.approx((0.7, 0.7, 0.7))
    assert (est.iqm, est.iqm_low, est.iqm_high) == pytest.approx((0.7, 0.7, 0.7))


def test_two_valued_scores_bracket_the_hand_bounds() -> None:
    # Scores 0 and 1, ten of each: a resample's mean is Binomial(20, 1/2) / 20, whose central
    # 95 % range is [6/20, 14/20] (P(X <= 5) = 0.021, P(X <= 6) = 0.058); the percentile
    # interval must sit near those bounds and contain the point estimate 0.5.
    est = estimate(np.array([0.0] * 10 + [1.0] * 10), reps=4000)
    assert est.mean == pytest.approx(0.5)
    assert 0.25 <= est.mean_low <= 0.35
    assert 0.65 <= est.mean_high <= 0.75


def test_nan_runs_are_left_out_and_all_nan_is_nan() -> None:
    est = estimate(np.array([2.0, math.nan, 4.0]), reps=200)
    assert est.n == 2 and est.mean == pytest.approx(3.0)
    assert math.isnan(estimate(np.array([math.nan, math.nan])).mean)


def test_relative_change_of_constant_groups_is_exact() -> None:
    # 100 (1.1 - 1.0) / 1.0 = +10 %, with no spread in either group: a point interval.
    point, low, high = relative_change(np.full(4, 1.1), np.full(3, 1.0), reps=300)
    assert (point, low, high) == pytest.approx((10.0, 10.0, 10.0))
    point, _, _ = relative_change(np.array([-2.0]), np.array([-4.0]), reps=100)
    assert point == pytest.approx(50.0)  # a less negative score is an improvement


def test_probability_of_improvement_of_separated_runs() -> None:
    # Every MD3QN run beats every D3QN run on both tasks: P(X > Y) = 1; equal runs give 0.5.
    rows = []
    for seed in range(3):
        for task in ("a", "b"):
            rows.append(
                {
                    "entry": "md3qn",
                    "task": task,
                    "seed": seed,
                    "eval": "train",
                    "overall_score": 10.0 + seed,
                }
            )
            rows.append(
                {
                    "entry": "d3qn",
                    "task": task,
                    "seed": seed,
                    "eval": "train",
                    "overall_score": float(seed),
                }
            )
            rows.append(
                {
                    "entry": "same",
                    "task": task,
                    "seed": seed,
                    "eval": "train",
                    "overall_score": 10.0 + seed,
                }
            )
    points, intervals = probability_of_improvement(rows, "overall_score", reps=200)
    assert points["md3qn,d3qn"] == pytest.approx(1.0)
    assert points["md3qn,same"] == pytest.approx(0.5)
    assert intervals["md3qn,d3qn"].shape == (2, 1)


def test_steps_to_success_is_the_first_evaluation_at_the_level() -> None:
    assert steps_to_success([100, 200, 300], [0.5, 0.95, 1.0]) == 200
    assert math.isnan(steps_to_success([100, 200], [0.9, 0.94]))
