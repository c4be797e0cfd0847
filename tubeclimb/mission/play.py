"""Stances from the gait environment: play one episode with a policy, record every stance.

This is how a leg of a whole path becomes a plan today: the environment's own base motion
planner moves the base after each foot move, and its reported base trajectory becomes the
plan's translation samples. The policy is any callable of the environment (a trained agent's
``predict`` wrapped, or a search plan replayed action by action, :mod:`tubeclimb.mission.gait`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tubeclimb.config.base import load_model, resolve_path
from tubeclimb.config.plate import PlateConfig
from tubeclimb.config.task import robot_path
from tubeclimb.env.swing import SWING_SAMPLES
from tubeclimb.mission.builder import PlanBuilder, Stance
from tubeclimb.mission.hashes import plugging_hash
from tubeclimb.mission.schema import Plan, Settings
from tubeclimb.plate.build import build_plate

#: A policy: the environment and its current observation to an action index.
Policy = Callable[[Any, Any], int]


def play_episode(
    env: Any, policy: Policy, options: dict[str, Any] | None = None, max_steps: int | None = None
) -> tuple[list[Stance], str]:
    """Reset ``env`` with ``options``, step ``policy`` to the end; stances and the outcome."""
    obs, _ = env.reset(options=options)
    state = env.state
    stances = [Stance(state["base"], env.yaw, state["feet_ij"])]
    reason = "max_steps"
    steps = 0
    while max_steps is None or steps < max_steps:
        if env.landing_table.n_landable == 0:
            reason = "stuck"
            break
        obs, _, terminated, truncated, info = env.step(policy(env, obs))
        steps += 1
        state = env.state
        if info.get("invalid_reason") is None:
            stances.append(
                Stance(
                    state["base"],
                    env.yaw,
                    state["feet_ij"],
                    np.asarray(info["base_trajectory"], dtype=np.float64),
                )
            )
        if terminated or truncated:
            reason = str(info.get("termination_reason", "max_steps"))
            break
    return stances, reason


def env_settings(env: Any) -> Settings:
    """The rules of the environment's task, as plan settings."""
    task = env.task
    return Settings(
        stability_threshold_mm=float(task.stability_threshold_mm),
        max_base_step_mm=float(task.base_motion.trajectory_step_mm),
        max_yaw_step_rad=float(np.radians(5.0)),
        swing_samples=SWING_SAMPLES,  # the env's swing test checks the same samples
    )


def env_builder(env: Any, settings: Settings | None = None) -> PlanBuilder:
    """A plan builder for the environment's plate and robot.

    The plan names the plate by its config; an episode whose plate differs from the one the
    config builds (drawn plugging per episode) cannot be named that way and is refused.
    """
    task, base_dir = env.task, Path(env.world.base_dir)
    if isinstance(task.plate, PlateConfig):
        config, plate_dir = task.plate, base_dir
    else:
        file = resolve_path(task.plate, base_dir)
        config, plate_dir = load_model(PlateConfig, file), file.parent
    plate = env.state["plate"]
    if plugging_hash(plate) != plugging_hash(build_plate(config, plate_dir)):
        raise ValueError(
            "the episode's plugged holes differ from the plate config's (drawn per "
            "episode): such a plate cannot be named in a plan"
        )
    return PlanBuilder(
        plate,
        config,
        plate_dir.resolve(),
        env.world.robot,
        robot_path(task, base_dir),
        settings or env_settings(env),
    )


def plan_episode(
    env: Any, policy: Policy, options: dict[str, Any] | None = None
) -> tuple[Plan, str]:
    """Play one episode and build its plan; also the episode's termination reason."""
    stances, reason = play_episode(env, policy, options)
    return env_builder(env).build(stances), reason
