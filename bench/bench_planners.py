"""Base motion planner per call: closed-form KKT against cvxpy + Clarabel, plan and plan_batch.

The desired-point solve runs once per candidate foot-point per env step (the action mask), so
its cost decides whether the mask is affordable; cvxpy is the reference, solved on a problem
built once. ``plan`` / ``plan_batch(C=60)`` use a cheap disk oracle, so their times are the
planner's own overhead, not the stance checker's. Writes ``runs/bench/planners.json``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import median_time, write_report  # noqa: E402

from tubeclimb.planners.base_motion import BaseMotionPlanner  # noqa: E402
from tubeclimb.planners.kkt import (  # noqa: E402
    CvxpyDesiredBase,
    desired_base_position,
    rotate_from_heading,
)


def main() -> None:
    rng = np.random.default_rng(0)
    n = 64
    lo = rng.uniform(-60, -20, size=(n, 2))
    hi = lo + rng.uniform(20, 80, size=(n, 2))
    dest = rng.uniform(-150, 150, size=(n, 2))
    cvx = CvxpyDesiredBase()
    state = {"i": 0}

    def closed_form() -> None:
        i = state["i"] = (state["i"] + 1) % n
        desired_base_position(dest[i], lo[i], hi[i])

    def with_cvxpy() -> None:
        i = state["i"] = (state["i"] + 1) % n
        cvx.solve(dest[i], lo[i], hi[i])

    t_kkt = median_time(closed_form, repeats=7, number=400)
    t_cvx = median_time(with_cvxpy, repeats=5, number=40)
    t_kkt_batch = median_time(lambda: desired_base_position(dest, lo, hi), repeats=7, number=50)

    planner = BaseMotionPlanner(
        margin=5.0, search_radius=15.0, search_step=2.5, trajectory_step=2.5
    )
    yaw = 0.3
    nominal = np.array([[60.0, 50.0], [60.0, -50.0], [-60.0, -50.0]])
    feet = rotate_from_heading(nominal, yaw)
    stances = feet[None] + rng.uniform(-25, 25, size=(60, 3, 2))
    goal = rotate_from_heading(np.array([300.0, 40.0]), yaw)
    base = np.zeros(2)
    # disk oracle: about half the desired points are feasible outright, the rest need the
    # search (some succeed, some find nothing), so all three stages of plan_batch run
    centre, radius = np.zeros(2), 75.0

    def disk(p: np.ndarray) -> np.ndarray:
        return np.linalg.norm(p - centre, axis=-1) <= radius

    def disk_batch(p: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return np.linalg.norm(p - centre, axis=-1) <= radius

    def everywhere_batch(p: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return np.ones(p.shape[:2], dtype=bool)

    t_plan = median_time(
        lambda: planner.plan(base, yaw, stances[0], goal, disk), repeats=7, number=100
    )
    t_plan_loop = median_time(
        lambda: [planner.plan(base, yaw, s, goal, disk) for s in stances], repeats=5, number=3
    )
    t_batch = median_time(
        lambda: planner.plan_batch(base, yaw, stances, goal, disk_batch), repeats=7, number=20
    )
    t_batch_easy = median_time(
        lambda: planner.plan_batch(base, yaw, stances, goal, everywhere_batch),
        repeats=7,
        number=20,
    )
    batch = planner.plan_batch(base, yaw, stances, goal, disk_batch)
    at_desired = batch.ok & np.all(batch.target == batch.desired, axis=1)

    results = {
        "kkt_closed_form_us": t_kkt * 1e6,
        "kkt_cvxpy_clarabel_us": t_cvx * 1e6,
        "kkt_cvxpy_over_closed_form": t_cvx / t_kkt,
        "kkt_closed_form_batch64_us_per_case": t_kkt_batch / n * 1e6,
        "plan_us": t_plan * 1e6,
        "plan_loop_60_ms": t_plan_loop * 1e3,
        "plan_batch_60_ms": t_batch * 1e3,
        "plan_loop_over_batch": t_plan_loop / t_batch,
        "plan_batch_60_all_feasible_ms": t_batch_easy * 1e3,
        "plan_batch_60_oracle_calls": batch.oracle_calls,
        "plan_batch_60_ok": int(batch.ok.sum()),
        "plan_batch_60_ok_at_desired": int(at_desired.sum()),
    }
    write_report("planners", results)


if __name__ == "__main__":
    main()
