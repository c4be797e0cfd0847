"""The learned gait policy of whole-path planning: a trained run folder's best model.

A run folder's model is loaded the way ``tubeclimb evaluate`` loads it (no unpickling, shapes
checked against the task's environment), and acts deterministically with the action mask.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tubeclimb.config.base import ConfigError
from tubeclimb.config.task import TaskConfig
from tubeclimb.mission.play import Policy


def load_run_policy(run_dir: Path) -> tuple[Policy, TaskConfig]:
    """The best model of ``run_dir`` as a policy, and the task it was trained on."""
    import torch as th

    from tubeclimb.experiments.envs import make_eval_env
    from tubeclimb.experiments.model_io import load_model_file
    from tubeclimb.experiments.run_dir import RunDir

    th.set_num_threads(1)
    run = RunDir.open(Path(run_dir))
    _, cfg, target, _ = run.settings()
    task = target.resolved_task()
    if task is None:
        raise ConfigError(f"{run_dir}: the run was trained on a gym id, not a tubeclimb task")
    model_file = run.path / "best_model.zip"
    if not model_file.is_file():
        model_file = run.path / "final_model.zip"
    if not model_file.is_file():
        raise ConfigError(f"{run_dir}: no best_model.zip or final_model.zip")
    vec = make_eval_env(target)
    try:
        model = load_model_file(cfg, model_file, vec, target.name)
    finally:
        vec.close()

    def act(env: Any, obs: Any) -> int:
        # MD3QN and MaskablePPO both take MaskablePPO's action_masks keyword.
        predict: Any = model.predict
        action, _ = predict(obs, deterministic=True, action_masks=env.action_masks())
        return int(np.asarray(action).reshape(-1)[0])

    return act, task
