"""Training callbacks: the paper's metrics in TensorBoard, fixed-case evaluation, checkpoints.

- :class:`EpisodeMetricsCallback`: ``rollout/<metric>`` over the last training episodes.
- :class:`FixedCasesEvalCallback`: sb3-contrib's ``MaskableEvalCallback`` on the task's fixed
  evaluation episodes, with ``eval/<metric>`` and the metrics saved in ``evaluations.npz``
  next to SB3's arrays; it can continue the arrays of an interrupted run.
- :class:`CheckpointCallback`: the latest model and replay buffer, for ``--resume``.
"""

from __future__ import annotations

import json
import os
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from tubeclimb.experiments.metrics import METRICS, summarize

#: Info key of the per-episode metrics the environment reports at an episode's end.
EPISODE_METRICS_KEY = "episode_metrics"


class EpisodeMetricsCallback(BaseCallback):
    """Records :data:`METRICS` over the last ``window`` training episodes as ``rollout/...``."""

    def __init__(self, window: int = 100) -> None:
        super().__init__()
        self.episodes: deque[dict[str, Any]] = deque(maxlen=window)

    def _on_step(self) -> bool:
        finished = False
        for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
            if done and EPISODE_METRICS_KEY in info:
                self.episodes.append(info[EPISODE_METRICS_KEY])
                finished = True
        if finished:
            for key, value in summarize(self.episodes).items():
                self.logger.record(f"rollout/{key}", value)
        return True


class FixedCasesEvalCallback(MaskableEvalCallback):
    """Masked deterministic evaluation on the fixed cases every ``eval_freq`` callback calls.

    ``eval_env`` must be :func:`tubeclimb.experiments.envs.make_eval_env`'s environment;
    ``n_eval_episodes`` its number of cases, so each evaluation plays each case once.
    """

    def __init__(
        self,
        eval_env: VecEnv,
        n_eval_episodes: int,
        eval_freq: int,
        log_dir: Path,
        use_masking: bool = True,
        verbose: int = 0,
    ) -> None:
        super().__init__(
            eval_env,
            n_eval_episodes=n_eval_episodes,
            eval_freq=eval_freq,
            log_path=str(log_dir),
            best_model_save_path=str(log_dir),
            deterministic=True,
            use_masking=use_masking,
            warn=False,
            verbose=verbose,
        )
        self.metric_history: dict[str, list[float]] = {key: [] for key in METRICS}
        self._episodes: list[dict[str, Any]] = []

    def restore(self, npz_file: Path) -> None:
        """Continue the arrays (and the best score) of an earlier run's ``evaluations.npz``."""
        if not npz_file.is_file():
            return
        with np.load(npz_file) as data:
            self.evaluations_timesteps = data["timesteps"].tolist()
            self.evaluations_results = data["results"].tolist()
            self.evaluations_length = data["ep_lengths"].tolist()
            if "successes" in data:
                self.evaluations_successes = data["successes"].tolist()
            for key in METRICS:
                if key in data:
                    self.metric_history[key] = data[key].tolist()
        if self.evaluations_results:
            self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))

    def _on_step(self) -> bool:
        due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if due:
            self._episodes = []
            self.eval_env.env_method("restart_cases")
        result = super()._on_step()
        if due and self.log_path is not None:
            self._save_with_metrics()
        return result

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        super()._log_success_callback(locals_, globals_)
        if not locals_["done"]:
            return
        self._episodes.append(dict(locals_["info"].get(EPISODE_METRICS_KEY, {})))
        if len(self._episodes) == self.n_eval_episodes:
            # Recorded before the parent dumps the logger, so they land at this evaluation.
            for key, value in summarize(self._episodes).items():
                self.logger.record(f"eval/{key}", value)
                self.metric_history[key].append(value)

    def _save_with_metrics(self) -> None:
        arrays: dict[str, Any] = {
            "timesteps": self.evaluations_timesteps,
            "results": self.evaluations_results,
            "ep_lengths": self.evaluations_length,
        }
        if self.evaluations_successes:
            arrays["successes"] = self.evaluations_successes
        arrays.update({key: np.asarray(values) for key, values in self.metric_history.items()})
        assert self.log_path is not None
        np.savez(self.log_path, **arrays)


def save_checkpoint(model: BaseAlgorithm, folder: Path) -> Path:
    """Write ``last_model.zip`` (+ ``last_replay_buffer.pkl``) and ``last.json`` atomically.

    Files are written under temporary names and renamed, so an interrupt during a save never
    leaves a half-written checkpoint behind.
    """
    folder.mkdir(parents=True, exist_ok=True)
    model_file = folder / "last_model.zip"
    model.save(folder / "last_model.tmp.zip")
    os.replace(folder / "last_model.tmp.zip", model_file)
    if isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None:
        model.save_replay_buffer(folder / "last_replay_buffer.tmp.pkl")
        os.replace(folder / "last_replay_buffer.tmp.pkl", folder / "last_replay_buffer.pkl")
    meta = {"num_timesteps": int(model.num_timesteps), "episodes": int(model._episode_num)}
    (folder / "last.tmp.json").write_text(json.dumps(meta), encoding="utf-8")
    os.replace(folder / "last.tmp.json", folder / "last.json")
    return model_file


class CheckpointCallback(BaseCallback):
    """Saves :func:`save_checkpoint` every ``save_freq`` callback calls (one per env.step)."""

    def __init__(self, save_freq: int, folder: Path) -> None:
        super().__init__()
        self.save_freq = save_freq
        self.folder = folder

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            save_checkpoint(self.model, self.folder)
        return True
