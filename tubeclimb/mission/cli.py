"""What ``tubeclimb validate`` and ``tubeclimb plan`` print: a verdict line, then the summary.

Kept out of :mod:`tubeclimb.cli` so that the command module stays a thin argument parser that
other subcommands share.
"""

from __future__ import annotations

import sys
from pathlib import Path

from tubeclimb.mission.io import load_plan
from tubeclimb.mission.schema import Summary
from tubeclimb.mission.validate import validate_plan
from tubeclimb.protocols import SEARCH_PLANNERS


def format_summary(summary: Summary) -> str:
    """The plan's totals as one line (mm, rad, s)."""
    return (
        f"{summary.foot_moves} foot moves, base path {summary.distance_mm:.1f} mm, "
        f"{summary.turns} base rotations ({summary.turned_rad:.3f} rad), estimated duration "
        f"{summary.duration_s:.1f} s"
    )


def validate_command(
    path: Path, png: Path | None = None, gif: Path | None = None, frames: Path | None = None
) -> int:
    """Validate the plan file ``path``; 0 clean, 1 violation (ConfigError for bad input)."""
    plan = load_plan(path)
    result = validate_plan(plan, str(path))
    if png is not None or gif is not None or frames is not None:
        from tubeclimb.mission import draw

        if png is not None:
            print(f"saved {draw.save_plan_png(plan, png)}")
        if gif is not None:
            print(f"saved {draw.save_plan_gif(plan, gif)}")
        if frames is not None:
            print(f"saved {len(draw.save_pybullet_frames(plan, frames))} frames in {frames}")
    timing = (
        f"{result.keyframes} keyframes and {result.stances} PyBullet stances in "
        f"{result.seconds:.2f} s"
    )
    if result.violation is not None:
        v = result.violation
        print(f"{path}: event {v.event}: {v.reason}", file=sys.stderr)
        print(f"invalid after {timing}")
        return 1
    print(f"{path}: valid plan, {len(plan.events)} events ({timing})")
    print(format_summary(plan.summary))
    return 0


def plan_command(
    plate: str,
    path: str,
    out: Path,
    plugging: str | None = None,
    policy: str | None = None,
    planner: str | None = None,
    fallback: bool = True,
    leg_mm: float | None = None,
    png: Path | None = None,
    gif: Path | None = None,
) -> int:
    """Plan a path and write it; 0 written, 1 the path cannot be followed."""
    from tubeclimb.config.base import ConfigError
    from tubeclimb.mission.gait import SearchGait
    from tubeclimb.mission.io import save_plan
    from tubeclimb.mission.route import Gait, PlanFailed, plan_route

    if (policy is None) == (planner is None):
        raise ConfigError(
            "tubeclimb plan: give one gait planner: --policy RUN_DIR (a trained run folder) "
            f"or --planner {'|'.join(SEARCH_PLANNERS)}"
        )
    if planner is not None and planner not in SEARCH_PLANNERS:
        raise ConfigError(f"--planner {planner}: must be one of {', '.join(SEARCH_PLANNERS)}")
    if policy is not None:
        from tubeclimb.mission.policy import load_run_policy

        act, task = load_run_policy(Path(policy))
        gait = Gait(SearchGait("exact"), act, task, fallback)
    else:
        gait = Gait(SearchGait(str(planner)))
    try:
        plan = plan_route(
            plate, path, gait, plugging, leg_mm, progress=lambda line: print(line, flush=True)
        )
    except PlanFailed as exc:
        print(f"tubeclimb: error: {exc}", file=sys.stderr)
        return 1
    save_plan(plan, out)
    route = plan.route
    assert route is not None
    print(
        f"wrote {out}: {len(route.legs)} legs, {len(route.turns)} turns, {len(plan.events)} "
        f"events, validated in PyBullet; planning {route.planning_seconds:.1f} s"
    )
    if policy is not None:
        taken, legs = route.legs_taken_over, len(route.legs)
        print(f"fallback: the exact planner took over {taken} of {legs} legs")
    print(format_summary(plan.summary))
    if png is not None or gif is not None:
        from tubeclimb.mission import draw

        if png is not None:
            print(f"saved {draw.save_plan_png(plan, png)}")
        if gif is not None:
            print(f"saved {draw.save_plan_gif(plan, gif)}")
    return 0
