"""The world of a task is built once and shared, so environments cannot write into it."""

from __future__ import annotations

import dataclasses

import pytest

from tubeclimb.env import TubeClimbEnv


def test_world_is_shared_and_frozen(tiny_env: TubeClimbEnv) -> None:
    other = TubeClimbEnv("tiny")
    assert other.world is tiny_env.world  # one world per task (and one landability memo)
    with pytest.raises(dataclasses.FrozenInstanceError):
        other.world.plate = None  # type: ignore[misc]
    cases = other.evaluation_episodes()
    assert cases is other.evaluation_episodes()  # kept by the environment, not the world
    assert not hasattr(other.world, "_eval")


def test_a_workspace_without_foot_points_is_a_one_line_config_error() -> None:
    """Holes 400 mm apart are beyond every leg's reach: no action at all, said at build time
    instead of ``Discrete(0)`` deep in the environment."""
    from pathlib import Path

    import yaml

    from tubeclimb.config.base import ConfigError
    from tubeclimb.config.task import TaskConfig

    task = yaml.safe_load((Path(__file__).parents[2] / "envs/tasks/tiny.yaml").read_text())
    task["name"] = "far_holes"
    task["plate"].update(
        lattice={"kind": "square", "pitch": 400.0}, hole_diameter=300.0, tube_od=320.0
    )
    with pytest.raises(ConfigError, match="task far_holes: no candidate foot-point") as error:
        TubeClimbEnv(TaskConfig.model_validate(task))
    assert "\n" not in str(error.value)
