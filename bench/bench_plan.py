"""Whole-path planning: a 1 m two-turn path, learned policy (exact fallback) against exact search.

The path runs 400 mm along +x, turns to +y for 300 mm, then to -x for 300 mm, on the CPR1000-like
hot half (``cpr1000_hot``). It is planned by ``tubeclimb plan`` with the learned policy of
``make train`` (``runs/md3qn/square_patch_0``, or ``$TUBECLIMB_BENCH_POLICY``) and with
``--planner exact``, in the same process; reported: median planning time over repeats (turns and
legs, validation excluded, s), the ratio exact / policy, the foot moves of each plan and their
ratio, and how many legs the exact planner took over from the policy. Without a trained policy
the benchmark says so and reports the exact planner alone. Writes ``runs/bench/plan.json``.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch as th

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_report  # noqa: E402

from tubeclimb.config.base import runs_dir  # noqa: E402
from tubeclimb.mission.gait import SearchGait  # noqa: E402
from tubeclimb.mission.route import Gait, RoutePlanner, plate_config  # noqa: E402
from tubeclimb.mission.schema import Plan  # noqa: E402

PLATE = "cpr1000_hot"
#: mm: 400 + 300 + 300 = 1000 mm, two 90 deg corners.
PATH = np.array([[-200.0, 800.0], [200.0, 800.0], [200.0, 1100.0], [-100.0, 1100.0]])
REPEATS = 3


def planning_seconds(plan: Plan) -> float:
    """Time of the legs and turns recorded in the plan's route, s."""
    assert plan.route is not None
    return plan.route.planning_seconds


def measure(planner: RoutePlanner) -> tuple[float, Plan, float]:
    """(median planning s, the plan, median wall s with validation) over :data:`REPEATS`."""
    plans, walls = [], []
    for _ in range(REPEATS):
        start = time.perf_counter()
        plans.append(planner.plan(PATH))
        walls.append(time.perf_counter() - start)
    return (
        statistics.median(planning_seconds(p) for p in plans),
        plans[-1],
        statistics.median(walls),
    )


def main() -> None:
    th.set_num_threads(1)
    cfg = plate_config(PLATE, None)
    results: dict[str, object] = {"plate": PLATE, "path_mm": PATH.tolist(), "repeats": REPEATS}
    exact_s, exact_plan, exact_wall = measure(RoutePlanner(cfg, Gait(SearchGait("exact"))))
    results.update(
        exact_planning_s=exact_s,
        exact_wall_s=exact_wall,
        exact_foot_moves=exact_plan.summary.foot_moves,
    )
    policy_dir = Path(
        os.environ.get("TUBECLIMB_BENCH_POLICY", runs_dir() / "md3qn" / "square_patch_0")
    )
    if not (policy_dir / "best_model.zip").is_file():
        results["policy"] = f"none: no trained model in {policy_dir} (run make train first)"
    else:
        from tubeclimb.mission.policy import load_run_policy

        act, task = load_run_policy(policy_dir)
        planner = RoutePlanner(cfg, Gait(SearchGait("exact"), act, task, True))
        policy_s, policy_plan, policy_wall = measure(planner)
        route = policy_plan.route
        assert route is not None
        results.update(
            policy=str(policy_dir),
            policy_planning_s=policy_s,
            policy_wall_s=policy_wall,
            policy_foot_moves=policy_plan.summary.foot_moves,
            policy_legs=len(route.legs),
            legs_taken_over_by_exact=route.legs_taken_over,
            time_ratio_exact_over_policy=exact_s / policy_s,
            foot_moves_ratio_policy_over_exact=(
                policy_plan.summary.foot_moves / exact_plan.summary.foot_moves
            ),
        )
    write_report("plan", results)


if __name__ == "__main__":
    main()
