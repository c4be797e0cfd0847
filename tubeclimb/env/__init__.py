"""The gait-planning MDP (paper section 4.4) as gymnasium environments.

Importing ``tubeclimb`` (so also this package) registers ``TubeClimb-v0``
(``gymnasium.make("TubeClimb-v0", config="envs/tasks/tiny.yaml")``) and one id per task file,
``TubeClimb-<task name>-v0`` (e.g. ``TubeClimb-square_patch-v0``). The observation layout
constants are exported here so agents can route on them without importing the environment
class.
"""

from __future__ import annotations

from tubeclimb import ENTRY_POINT, register_envs, task_env_id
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
#: Every id registered on import (by ``import tubeclimb``, which this package implies).
REGISTERED_IDS = register_envs()

__all__ = [
    "DEFAULT_TASK",
    "FEET_SLICE",
    "GOAL_SLICE",
    "MASK_SLICE",
    "MASK_START",
    "REGISTERED_IDS",
    "SWING_ONEHOT",
    "YAW_SLICE",
    "ENTRY_POINT",
    "EpisodeSpec",
    "LandingTable",
    "Reason",
    "TubeClimbEnv",
    "task_env_id",
]
