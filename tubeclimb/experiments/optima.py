"""Exact optima of evaluation cases, cached, and the optimality gap of played episodes.

The exact optimum of a case (:func:`tubeclimb.planners.search.exact_plan`) costs seconds to
minutes, and every evaluation of every method on a task asks for the same cases. So optima are
cached per task and case under ``runs/cache/optima/``: one JSON file per task, named by the
task's name and a hash of its whole (resolved) configuration, so that editing a task never
reuses stale optima; inside, one entry per case, keyed by a hash of the case itself. An entry
that hit its budget is kept with that budget and recomputed only when a larger one is asked.

**Optimality gap** of an episode: ``steps / optimal_steps - 1`` (0 for an optimal plan, 0.5 for
half as many moves again), defined only for a successful episode whose case has a known optimum
(status ``optimal``). Failed episodes, and cases whose search ran out of budget, get no gap
(``None``, an empty CSV cell); the summary's ``optimality_gap`` is the mean over the episodes
that have one, and ``optimality_known`` counts them.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from tubeclimb.atomic import temp_sibling
from tubeclimb.config.base import runs_dir
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.gait_env import TubeClimbEnv
from tubeclimb.env.search_model import SearchModel
from tubeclimb.planners.search import NODE_BUDGET, OPTIMAL, TIME_BUDGET_S, exact_plan


def cache_file(env: TubeClimbEnv) -> Path:
    """The optima cache of the env's task."""
    digest = hashlib.sha256(env.task.model_dump_json().encode()).hexdigest()[:16]
    return runs_dir() / "cache" / "optima" / f"{env.task.name}_{digest}.json"


def case_key(spec: EpisodeSpec) -> str:
    """A stable key of one case (start, feet, goal, plugging seed)."""
    return hashlib.sha256(json.dumps(spec.as_dict(), sort_keys=True).encode()).hexdigest()[:20]


def exact_optima(
    env: TubeClimbEnv,
    specs: list[EpisodeSpec],
    node_budget: int = NODE_BUDGET,
    time_budget: float = TIME_BUDGET_S,
) -> list[dict[str, Any]]:
    """Per case ``{"status", "cost", "lower_bound", ...}``: from the cache, else computed (and
    cached)."""
    path = cache_file(env)
    cache: dict[str, Any] = {}
    if path.is_file():
        try:
            cache = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            cache = {}  # a damaged cache is recomputed, never trusted
    out, changed = [], False
    for spec in specs:
        key = case_key(spec)
        entry = cache.get(key)
        if entry is None or (
            entry["status"] != OPTIMAL
            and (entry["node_budget"] < node_budget or entry["time_budget"] < time_budget)
            and entry["status"] != "unreachable"
        ):
            result = exact_plan(SearchModel(env, spec), node_budget, time_budget)
            entry = {
                "status": result.status,
                "cost": result.cost,
                "lower_bound": result.lower_bound,
                "actions": list(result.actions),
                "expanded": result.expanded,
                "seconds": result.seconds,
                "node_budget": node_budget,
                "time_budget": time_budget,
            }
            cache[key] = entry
            changed = True
        out.append(entry)
    if changed:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = temp_sibling(path)
        tmp.write_text(json.dumps(cache, indent=1, sort_keys=True), encoding="utf-8")
        tmp.replace(path)
    return out


def add_gaps(rows: list[dict[str, Any]], optima: list[dict[str, Any]]) -> None:
    """Put ``optimal_steps``, ``optimum_status`` and ``optimality_gap`` into each row."""
    for row, opt in zip(rows, optima, strict=True):
        known = opt["status"] == OPTIMAL
        row["optimum_status"] = opt["status"]
        row["optimal_steps"] = opt["cost"] if known else None
        row["optimality_gap"] = (
            int(row["steps"]) / int(opt["cost"]) - 1.0
            if known and row.get("success") and opt["cost"]
            else None
        )
