"""The gait-planning MDP (paper section 4.4) as gymnasium environments.

Importing this package registers ``TubeClimb-v0`` (``gymnasium.make("TubeClimb-v0",
config="envs/tasks/tiny.yaml")``) and one id per task file, ``TubeClimb-<task name>-v0``
(e.g. ``TubeClimb-square_patch-v0``). The observation layout constants are exported here so
agents can route on them without importing the environment class.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from tubeclimb.config.base import PROJECT_ROOT
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.gait_env import DEFAULT_TASK, TubeClimbEnv
from tubeclimb.env.masks import LandingTable, Reason
from tubeclimb.env.observation import (
    FEET_SLICE,
    GOAL_SLICE,
    MASK_SLICE,
    MASK_START,
    SWING_ONEHOT,
    YAW_SLICE,
)

TASKS_DIR = PROJECT_ROOT / "envs" / "tasks"
ENTRY_POINT = "tubeclimb.env.gait_env:TubeClimbEnv"


def task_env_id(name: str) -> str:
    """Gymnasium id of a task file's environment."""
    return f"TubeClimb-{name}-v0"


def _register_all() -> list[str]:
    ids = ["TubeClimb-v0"]
    if "TubeClimb-v0" not in gym.registry:
        gym.register(id="TubeClimb-v0", entry_point=ENTRY_POINT)
    for path in sorted(Path(TASKS_DIR).glob("*.yaml")):
        env_id = task_env_id(path.stem)
        ids.append(env_id)
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"config": str(path)})
    return ids


#: Every id registered on import.
REGISTERED_IDS = _register_all()

__all__ = [
    "DEFAULT_TASK",
    "FEET_SLICE",
    "GOAL_SLICE",
    "MASK_SLICE",
    "MASK_START",
    "REGISTERED_IDS",
    "SWING_ONEHOT",
    "YAW_SLICE",
    "EpisodeSpec",
    "LandingTable",
    "Reason",
    "TubeClimbEnv",
    "task_env_id",
]
