"""The paper's evaluation metrics over a set of episodes, one definition for every method.

Input: the environment's ``info["episode_metrics"]`` of each finished episode (see
``tubeclimb/env/metrics.py``). Step-level quantities (stride length, stability) are averaged over
all steps of all episodes, so long episodes weigh by their steps, as "share of steps" says.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

#: The optimum status of a case whose exact search ran out of budget
#: (``tubeclimb.planners.search.BUDGET``; not imported, so metrics stays free of the planners).
BUDGET = "budget_exhausted"

#: Metric name -> definition (shown by ``tubeclimb evaluate`` and in the saved tables).
METRICS: dict[str, str] = {
    "success_rate": "share of episodes that reached the goal within the step limit",
    "overall_score": "mean undiscounted episode return under the task's reward",
    "stride_length_mm": "mean distance a swing foot moved per step, over all steps (mm)",
    "stability_rate": "share of steps whose stability margin met the task's stable margin",
    "steps_to_goal": "mean foot moves of the successful episodes (NaN without any success)",
    "invalid_action_rate": "invalid actions / all actions taken (one ends its episode)",
    "mean_deviation_mm": "mean distance of the base to the start-goal segment (mm)",
    "optimality_gap": "mean of steps / exact optimum - 1 over successful episodes whose case "
    "has a known optimum (NaN without any)",
    "budget_exhausted_rate": "share of episodes whose case's exact search ran out of its budget "
    "(no known optimum, so no gap; the exact planner fails such a case, also one whose optimum "
    "only a larger search found); NaN without searches",
}


def summarize(episodes: Iterable[Mapping[str, Any]]) -> dict[str, float]:
    """Aggregate per-episode metric dicts into :data:`METRICS` (NaN where nothing to average)."""
    rows = list(episodes)
    n = len(rows)
    steps = [int(r.get("steps", 0)) for r in rows]
    total_steps = sum(steps)
    invalid = sum(int(r.get("invalid_actions", 0)) for r in rows)
    successes = [r for r in rows if r.get("success")]

    def step_weighted(key: str) -> float:
        pairs = [(float(r[key]), s) for r, s in zip(rows, steps, strict=True) if key in r and s]
        weight = sum(s for _, s in pairs)
        return sum(v * s for v, s in pairs) / weight if weight else math.nan

    def mean(values: list[float]) -> float:
        return sum(values) / len(values) if values else math.nan

    return {
        "success_rate": len(successes) / n if n else math.nan,
        "overall_score": mean([float(r["overall_return"]) for r in rows if "overall_return" in r]),
        "stride_length_mm": step_weighted("mean_stride_length"),
        "stability_rate": step_weighted("stability_rate"),
        "steps_to_goal": mean([float(r.get("steps", 0)) for r in successes]),
        "invalid_action_rate": invalid / (total_steps + invalid)
        if total_steps + invalid
        else math.nan,
        "mean_deviation_mm": mean(
            [float(r["mean_deviation"]) for r in rows if "mean_deviation" in r]
        ),
        "optimality_gap": mean(
            [float(r["optimality_gap"]) for r in rows if r.get("optimality_gap") is not None]
        ),
        "budget_exhausted_rate": mean(
            [
                float(BUDGET in (r["optimum_status"], r.get("termination_reason")))
                for r in rows
                if "optimum_status" in r
            ]
        ),
    }


def format_table(summary: Mapping[str, float], title: str = "") -> str:
    """Plain-text table: metric, value, definition."""
    width = max(len(k) for k in METRICS)
    lines = [title] if title else []
    for key, text in METRICS.items():
        value = summary.get(key, math.nan)
        lines.append(f"{key:<{width}}  {value:>10.4f}  {text}")
    return "\n".join(lines)
