"""Helpers of the study tests: small study YAMLs on the tiny task and a train-call counter."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

#: Small and frequent, as tiny_runs.FAST_TINY: a run of a hundred steps evaluates and saves.
FAST = {
    "learning_starts": 20,
    "replay_size": 2000,
    "batch_size": 16,
    "eval_freq": 50,
    "checkpoint_freq": 50,
}


#: A study agent entry: the exact search planner.
EXACT = {"name": "exact", "planner": "exact"}


def write_study(folder: Path, seeds: list[int], timesteps: int, **extra: Any) -> Path:
    """A one-agent (md3qn) study on ``tiny`` with two evaluation cases and no held-out tasks."""
    data = {
        "name": "t",
        "agents": [{"name": "md3qn", "set": dict(FAST)}],
        "tasks": ["tiny"],
        "seeds": seeds,
        "budgets": {"default": timesteps},
        "eval_episodes": 2,
        **extra,
    }
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


class TrainSpy:
    """Wraps ``tubeclimb.experiments.train.train``, recording each call's keyword arguments."""

    def __init__(self, real: Any) -> None:
        self.real = real
        self.calls: list[dict[str, Any]] = []

    def __call__(self, **kwargs: Any) -> Any:
        self.calls.append(kwargs)
        return self.real(**kwargs)
