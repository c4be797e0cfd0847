"""``tubeclimb plan`` for straight paths: legs played in the gait environment, one plan.

The robot keeps the heading of the policy's task (turning is the turning planner's job, not
joined yet) and walks each leg of the path (:func:`tubeclimb.mission.path.split_legs`) as one
episode of the gait environment on the given plate, starting from the stance the previous leg
ended in. Each episode starts its swing cycle with lf, while the previous leg left the base
placed for whichever leg came next, so between legs the base first shifts onto lf's support
triangle (the environment's own start placement, ``sampler.place``): a short base translation
that validation checks like every other. A leg that does not reach its end fails the whole
plan with one line naming the leg, where the robot stopped and why; the plan is replayed in
PyBullet before it is written, so a written plan is always a validated one.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from tubeclimb.config.base import PROJECT_ROOT, ConfigError, load_model, resolve_path
from tubeclimb.config.plate import MapPlugging, PlateConfig
from tubeclimb.config.task import TaskConfig, load_task
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.mission.builder import Stance
from tubeclimb.mission.path import check_straight, parse_path, split_legs
from tubeclimb.mission.play import Policy, env_builder, play_episode
from tubeclimb.mission.schema import Plan
from tubeclimb.mission.validate import validate_plan
from tubeclimb.plate.build import build_plate, plate_path

#: The task whose rules (reward, termination, base motion) the scripted policy plays under.
DEFAULT_TASK = PROJECT_ROOT / "envs" / "tasks" / "tiny.yaml"


class PlanFailed(Exception):
    """The path cannot be followed: one line naming the leg, the position and the reason."""


def plate_config(plate: str, plugging: str | None) -> PlateConfig:
    """The plate YAML's config with its relative paths made absolute (and ``--plugging``)."""
    file = plate_path(plate)
    cfg = load_model(PlateConfig, file)
    plug = cfg.plugging
    if plugging is not None:
        csv = Path(plugging)
        if not csv.is_file():
            raise ConfigError(f"--plugging {plugging}: file not found")
        plug = MapPlugging(kind="map", csv=str(csv.resolve()))
    elif isinstance(plug, MapPlugging):
        plug = MapPlugging(kind="map", csv=str(resolve_path(plug.csv, file.parent).resolve()))
    return cfg.model_copy(update={"plugging": plug})


def mission_env(task: TaskConfig | None, cfg: PlateConfig) -> Any:
    """The gait environment of ``task`` (default: the tiny task's rules) on plate ``cfg``."""
    from tubeclimb.env import TubeClimbEnv

    base = task if task is not None else load_task(DEFAULT_TASK)[0]
    robot = str(resolve_path(base.robot, PROJECT_ROOT))
    return TubeClimbEnv(base.model_copy(update={"plate": cfg, "robot": robot}))


def plan_straight(
    plate: str, path: str, policy: Policy, task: TaskConfig | None, plugging: str | None = None
) -> tuple[Plan, int]:
    """The validated plan of a straight path, and its number of legs."""
    cfg = plate_config(plate, plugging)
    built = build_plate(cfg, None)
    points = parse_path(path, built)
    check_straight(points)
    env = mission_env(task, cfg)
    world_plate = env.world.plate
    # A trained policy walks legs of the distances it was trained on; the scripted policy has
    # no such range, so it walks the whole path as one leg (within the task's max_steps).
    max_leg = float(env.task.start_goal.distance_mm[1]) if task is not None else math.inf
    ends = split_legs(points, max_leg)
    start = env.world.sampler.stance_at(points[0], world_plate)
    if start is None:
        x, y = points[0]
        raise PlanFailed(
            f"leg 1: no feasible stance around the path's start ({x:.1f}, {y:.1f}) "
            "mm (plugged or missing holes, or the plate edge)"
        )
    base, feet = start
    stances: list[Stance] = []
    yaw = float(env.yaw)
    for n, goal in enumerate(ends, start=1):
        if stances:
            placed = env.world.sampler.place(world_plate.lattice.to_xy(feet), base, world_plate)
            if placed is None:
                raise PlanFailed(
                    f"leg {n} of {len(ends)}: no base position at ({base[0]:.1f}, "
                    f"{base[1]:.1f}) mm that holds the first swing (lf)"
                )
            if not np.allclose(placed, base, atol=1e-9):
                stances.append(Stance(np.asarray(placed, float), yaw, np.asarray(feet)))
                base = placed
        spec = EpisodeSpec(np.asarray(base, float), np.asarray(feet, np.int64), goal)
        leg, reason = play_episode(env, policy, {"episode": spec})
        stances += leg if not stances else leg[1:]
        last = leg[-1]
        if reason != "success":
            gap = float(np.hypot(*(goal - last.base)))
            raise PlanFailed(
                f"leg {n} of {len(ends)}: stopped at ({last.base[0]:.1f}, "
                f"{last.base[1]:.1f}) mm, {gap:.1f} mm before the leg's end "
                f"({goal[0]:.1f}, {goal[1]:.1f}): {reason.replace('_', ' ')}"
            )
        base, feet = last.base, last.feet_ij
    plan = env_builder(env).build(stances)
    result = validate_plan(plan, "the new plan")
    if result.violation is not None:
        v = result.violation
        raise PlanFailed(f"the plan fails validation at event {v.event}: {v.reason}")
    return plan, len(ends)
