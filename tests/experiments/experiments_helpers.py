"""Settings shared by the experiment tests: the toy env's gymnasium id, fast overrides."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym

sys.path.insert(0, str(Path(__file__).parents[1] / "agents"))  # toy_env lives there

TOY_ID = "ToyMasked-v0"
if TOY_ID not in gym.registry:
    gym.register(
        id=TOY_ID,
        entry_point="toy_env:ToyMaskedEnv",
        kwargs={"size": 5, "n_blocked": 3, "max_steps": 20},
    )


#: Settings that keep a toy run to a few seconds.
FAST = [
    "learning_starts=100",
    "replay_size=2000",
    "batch_size=32",
    "eval_freq=200",
    "checkpoint_freq=200",
    "learning_rate=2e-3",
    "discount=0.9",
    "tau=0.01",
    "epsilon_decay=0.998",
]
