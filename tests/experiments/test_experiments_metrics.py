"""The metric definitions on episodes whose aggregates are worked out by hand."""

from __future__ import annotations

import math

import pytest

from tubeclimb.experiments.metrics import METRICS, format_table, summarize

EPISODES = [
    # success, 4 steps of 50 mm, 3 of 4 stable, return 2.0
    {
        "success": True,
        "steps": 4,
        "mean_stride_length": 50.0,
        "stability_rate": 0.75,
        "overall_return": 2.0,
        "invalid_actions": 0,
        "mean_deviation": 1.0,
    },
    # failure after 2 steps of 80 mm, both stable, return -1.0
    {
        "success": False,
        "steps": 2,
        "mean_stride_length": 80.0,
        "stability_rate": 1.0,
        "overall_return": -1.0,
        "invalid_actions": 0,
        "mean_deviation": 3.0,
    },
    # an invalid first action: no step, return -1.0
    {
        "success": False,
        "steps": 0,
        "mean_stride_length": 0.0,
        "stability_rate": 0.0,
        "overall_return": -1.0,
        "invalid_actions": 1,
        "mean_deviation": 0.0,
    },
]


def test_summary_by_hand() -> None:
    s = summarize(EPISODES)
    assert s["success_rate"] == pytest.approx(1 / 3)
    assert s["overall_score"] == pytest.approx(0.0)  # (2 - 1 - 1) / 3
    assert s["stride_length_mm"] == pytest.approx((4 * 50 + 2 * 80) / 6)  # per step: 60 mm
    assert s["stability_rate"] == pytest.approx((3 + 2) / 6)
    assert s["steps_to_goal"] == pytest.approx(4.0)  # successful episodes only
    assert s["invalid_action_rate"] == pytest.approx(1 / 7)  # 1 invalid of 7 actions
    assert s["mean_deviation_mm"] == pytest.approx(4 / 3)
    assert set(s) == set(METRICS)


def test_no_success_gives_nan_steps_and_empty_input_is_nan() -> None:
    assert math.isnan(summarize(EPISODES[1:])["steps_to_goal"])
    assert all(math.isnan(v) for v in summarize([]).values())


def test_table_lists_every_metric() -> None:
    text = format_table(summarize(EPISODES), "title")
    assert text.splitlines()[0] == "title"
    assert all(key in text for key in METRICS)


def test_budget_exhausted_rate_counts_cases_without_a_known_optimum() -> None:
    from tubeclimb.experiments.metrics import BUDGET
    from tubeclimb.planners.search import BUDGET as SEARCH_BUDGET

    assert BUDGET == SEARCH_BUDGET  # the metric reads the search's own status string
    statuses = ["optimal", BUDGET, BUDGET, "unreachable"]
    rows = [{**EPISODES[0], "optimum_status": s} for s in statuses]
    assert summarize(rows)["budget_exhausted_rate"] == pytest.approx(0.5)
    # An optimum known from a larger search, but not found within the planner's budget.
    rows[0]["termination_reason"] = BUDGET
    assert summarize(rows)["budget_exhausted_rate"] == pytest.approx(0.75)
    assert math.isnan(summarize(EPISODES)["budget_exhausted_rate"])  # no search: undefined
