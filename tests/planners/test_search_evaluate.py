"""Planners scored like trained models: evaluate_planner and `tubeclimb evaluate --planner`."""

from __future__ import annotations

import json

import pytest

from tubeclimb.cli import main
from tubeclimb.env import TubeClimbEnv
from tubeclimb.experiments.evaluate import Evaluation, evaluate_planner
from tubeclimb.experiments.metrics import METRICS
from tubeclimb.experiments.optima import cache_file


@pytest.fixture()
def runs(tmp_path, monkeypatch):
    monkeypatch.setenv("TUBECLIMB_RUNS", str(tmp_path))
    return tmp_path


def test_exact_planner_is_optimal_and_cached(runs) -> None:
    result = evaluate_planner("exact", "tiny", episodes=3)
    assert isinstance(result, Evaluation)
    assert set(result.summary) == set(METRICS)
    assert result.summary["success_rate"] == 1.0
    assert result.summary["optimality_gap"] == 0.0
    for row in result.episodes:
        assert row["steps"] == row["optimal_steps"] and row["optimality_gap"] == 0.0
        assert row["invalid_actions"] == 0
    cache = json.loads(cache_file(TubeClimbEnv("tiny")).read_text())
    assert len(cache) == 3 and all(e["status"] == "optimal" for e in cache.values())
    saved = json.loads(result.saved_as.read_text())
    assert saved["planner"] == "exact" and saved["episodes"] == 3


def test_greedy_gap_is_its_excess_over_the_optimum(runs) -> None:
    result = evaluate_planner("greedy", "tiny", episodes=3)
    for row in result.episodes:
        if row["success"]:
            assert row["optimality_gap"] == pytest.approx(row["steps"] / row["optimal_steps"] - 1.0)
            assert row["optimality_gap"] >= 0.0
        else:
            assert row["optimality_gap"] is None
    assert result.episodes[0]["optimality_gap"] > 0.0  # tiny case 0: greedy 3 moves, optimum 2


def test_cli_planner_table(runs, capsys) -> None:
    assert main(["evaluate", "--planner", "greedy", "--env", "tiny", "--episodes", "2"]) == 0
    out = capsys.readouterr().out
    assert "planner greedy on tiny, 2 episodes" in out and "optimality_gap" in out
    assert main(["evaluate", "--planner", "exact"]) == 2  # --env is required


def test_an_optimum_cached_by_a_larger_search_is_no_solution_under_a_smaller_budget(runs) -> None:
    first = evaluate_planner("exact", "tiny", episodes=2)
    assert first.summary["success_rate"] == 1.0
    cache = json.loads(cache_file(TubeClimbEnv("tiny")).read_text())
    assert all(e["expanded"] > 1 for e in cache.values())  # each search expanded several nodes
    # The cached optima stay known (gaps of other methods), but a one-node exact search
    # could not have found them: its cases are failed as budget_exhausted, never solved.
    small = evaluate_planner("exact", "tiny", episodes=2, node_budget=1)
    assert small.summary["success_rate"] == 0.0 and small.summary["budget_exhausted_rate"] == 1.0
    assert [r["termination_reason"] for r in small.episodes] == ["budget_exhausted"] * 2
    assert all(r["optimal_steps"] is not None for r in small.episodes)
