"""TensorBoard extras: the resolved config as an HParams record, a top view per evaluation.

- :class:`HParamsCallback` records the run's resolved config (agent keys, env, seed) once at
  the start of training with SB3's ``HParam`` object, so TensorBoard's HPARAMS tab can compare
  runs by their settings against their evaluation metrics.
- :class:`EpisodeSnapshot` plays the first fixed evaluation case with the current model
  (deterministic, masked as the evaluation is) in its own environment and returns the top view
  of the final state drawn by :func:`tubeclimb.env.render.top_view`; the evaluation callback
  logs it as an ``Image`` at each evaluation. Only TubeClimb tasks can be drawn.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import HParam, Image

from tubeclimb.experiments.envs import EnvTarget, FixedEpisodes

#: Formats that cannot hold images or HParams (everything but TensorBoard).
NOT_TENSORBOARD = ("stdout", "log", "json", "csv")
#: Metrics the HParams tab shows beside the settings (logged by the evaluation callback).
HPARAM_METRICS = ("eval/success_rate", "eval/mean_reward", "eval/overall_score")
#: Step limit of the snapshot episode when the env gives none.
SNAPSHOT_MAX_STEPS = 500


def flat_hparams(config: dict[str, Any], prefix: str = "") -> dict[str, bool | str | float]:
    """Nested config -> ``{"agent/learning_rate": 5e-4, ...}`` with TensorBoard's value types
    (lists and None become text)."""
    flat: dict[str, bool | str | float] = {}
    for key, value in config.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flat_hparams(value, f"{name}/"))
        elif isinstance(value, bool | str):
            flat[name] = value
        elif isinstance(value, int | float):
            flat[name] = float(value)
        else:
            flat[name] = str(value)
    return flat


class HParamsCallback(BaseCallback):
    """Records ``hparams`` (written at the logger's next dump) when training starts."""

    def __init__(self, config: dict[str, Any]) -> None:
        super().__init__()
        self.hparams = flat_hparams(config)

    def _on_training_start(self) -> None:
        record = HParam(self.hparams, {key: 0.0 for key in HPARAM_METRICS})
        self.logger.record("hparams", record, exclude=NOT_TENSORBOARD)

    def _on_step(self) -> bool:
        return True


class EpisodeSnapshot:
    """Top view of the final state of fixed evaluation case 0 played by a model."""

    def __init__(self, target: EnvTarget, use_masking: bool) -> None:
        self.target = target
        self.use_masking = use_masking
        self._env: Any = None

    def __call__(self, model: BaseAlgorithm) -> NDArray[np.uint8] | None:
        if self.target.task_path is None and self.target.task is None:
            return None
        if self._env is None:
            self._env = FixedEpisodes(self.target.make(render_mode="rgb_array"))
        env = self._env
        env.restart_cases()
        obs, _ = env.reset()
        for _ in range(SNAPSHOT_MAX_STEPS):
            masks = env.unwrapped.action_masks() if self.use_masking else None
            action, _ = model.predict(obs, deterministic=True, action_masks=masks)  # type: ignore[call-arg]
            obs, _, terminated, truncated, _ = env.step(int(action))
            if terminated or truncated:
                break
        return env.render()

    def log(self, model: BaseAlgorithm) -> None:
        """Record the snapshot as ``eval/top_view`` (TensorBoard only)."""
        image = self(model)
        if image is not None:
            model.logger.record("eval/top_view", Image(image, "HWC"), exclude=NOT_TENSORBOARD)

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
            self._env = None
