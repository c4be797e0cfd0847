"""Training callbacks: the paper's metrics in TensorBoard, fixed-case evaluation, checkpoints.

- :class:`EpisodeMetricsCallback`: ``rollout/<metric>`` over the last training episodes.
- :class:`FixedCasesEvalCallback`: sb3-contrib's ``MaskableEvalCallback`` on the task's fixed
  evaluation episodes, with ``eval/<metric>`` and the metrics saved in ``evaluations.npz``
  next to SB3's arrays; it can continue the arrays of an interrupted run.
- :class:`CheckpointCallback`: the checkpoint (:mod:`tubeclimb.experiments.checkpoint`) every
  ``checkpoint_freq`` steps, saved at the next rollout boundary with what an exact resume
  needs; it also honours stop requests (:mod:`tubeclimb.experiments.stopping`) and stops
  training that diverges.

Both scheduled callbacks count env steps from the start of the run, not of the process: a
resumed run evaluates and saves at the same steps as one that was never interrupted.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from sb3_contrib.common.maskable.callbacks import MaskableEvalCallback
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from tubeclimb.experiments.checkpoint import save_checkpoint
from tubeclimb.experiments.metrics import METRICS, summarize
from tubeclimb.experiments.rng_state import (
    EpisodeRecorder,
    ResumeState,
    capture,
    restore_generators,
)
from tubeclimb.experiments.stopping import (
    StopRequested,
    StopRequests,
    TrainingDiverged,
    non_finite_reason,
)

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
        snapshot: Callable[[BaseAlgorithm], None] | None = None,
    ) -> None:
        """``snapshot(model)``: called before each evaluation is logged (the top view)."""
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
        self.snapshot = snapshot

    def restore(self, npz_file: Path | None, up_to: int) -> None:
        """Continue the arrays (and the best score) of an earlier run's ``evaluations.npz``,
        keeping the evaluations of steps ``<= up_to`` (the checkpoint's)."""
        if npz_file is None or not npz_file.is_file():
            return
        with np.load(npz_file, allow_pickle=False) as data:
            keep = int(np.sum(data["timesteps"] <= up_to))
            self.evaluations_timesteps = data["timesteps"][:keep].tolist()
            self.evaluations_results = data["results"][:keep].tolist()
            self.evaluations_length = data["ep_lengths"][:keep].tolist()
            if "successes" in data:
                self.evaluations_successes = data["successes"][:keep].tolist()
            for key in METRICS:
                if key in data:
                    self.metric_history[key] = data[key][:keep].tolist()
        if self.evaluations_results:
            self.best_mean_reward = float(max(np.mean(r) for r in self.evaluations_results))
            self.last_mean_reward = float(np.mean(self.evaluations_results[-1]))

    def _on_step(self) -> bool:
        due = self.eval_freq > 0 and self.n_calls % self.eval_freq == 0
        if due:
            self._episodes = []
            self.eval_env.env_method("restart_cases")
            if self.snapshot is not None:
                self.snapshot(self.model)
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


class CheckpointCallback(BaseCallback):
    """The checkpoint every ``save_freq`` callback calls (one per ``env.step``), saved where
    the whole run state is consistent, with what an exact resume needs
    (:mod:`tubeclimb.experiments.rng_state`).

    SB3 calls ``on_step`` after counting step ``t`` but before storing its transition and
    training on it. A checkpoint due there is saved at the next ``on_rollout_start``: step
    ``t`` (and every step of its rollout) stored and trained on, nothing of the next one done
    yet; for an on-policy model, the rollout trained on. Its label is that real step. Its
    state, the random generators' included, is then the one the next step starts from, and a
    resume from it repeats the uninterrupted run exactly. At the due step MD3QN's pending
    target updates are flushed, where the checkpoint's save always did it (the arithmetic of a
    run stays what it was); the save itself flushes nothing.

    Also at ``on_rollout_start``, a stop request (SIGINT, SIGTERM) saves and raises
    :class:`StopRequested`, and a non-finite loss or parameter saves and raises
    :class:`TrainingDiverged`. :meth:`save_now` outside those points (an error cut a step
    short) records :attr:`consistent_step`, the last step whose transition is stored, in a
    checkpoint marked not exact.
    """

    def __init__(
        self,
        save_freq: int,
        folder: Path,
        run_path: Path,
        stops: StopRequests,
        recorders: list[EpisodeRecorder] | None = None,
        restore: ResumeState | None = None,
    ) -> None:
        """``recorders``: the training environments' (:func:`install_recorders`); ``restore``:
        the state of the checkpoint being resumed, applied when training starts."""
        super().__init__()
        self.save_freq = save_freq
        self.folder = folder
        self.run_path = run_path
        self.stops = stops
        self.recorders = recorders
        self.restore = restore
        self.consistent_step: int | None = None
        self.saved_step: int | None = None
        self.due = False
        #: Whether a step was taken since the last rollout ended (its training not yet done).
        self._mid_rollout = False
        #: Byte length of each monitor CSV once :attr:`consistent_step` was logged, and once
        #: the step being taken was.
        self._monitor_bytes: dict[str, int] = {}
        self._bytes_at_step: dict[str, int] = {}
        self._monitors: list[Path] = []

    @property
    def _off_policy(self) -> bool:
        return isinstance(self.model, OffPolicyAlgorithm)

    def _on_training_start(self) -> None:
        self._monitors = sorted(self.run_path.glob("*.monitor.csv"))
        self._mark_consistent()
        if self.restore is not None:  # the last callback: nothing draws a number after this
            restore_generators(self.model, self.restore)
            self.restore = None

    def _sizes(self) -> dict[str, int]:
        return {path.name: path.stat().st_size for path in self._monitors}

    def _mark_consistent(self) -> None:
        self.consistent_step = int(self.model.num_timesteps)
        self._monitor_bytes = self._bytes_at_step = self._sizes()

    def _on_step(self) -> bool:
        self._mid_rollout = True
        if self._off_policy:  # the previous step is stored; this one is not yet
            self.consistent_step = int(self.model.num_timesteps) - self.model.n_envs
            self._monitor_bytes = self._bytes_at_step
            self._bytes_at_step = self._sizes()  # with the episodes that ended at this step
        else:
            self._mark_consistent()
        if self.n_calls % self.save_freq == 0:
            self.due = True
            flush = getattr(self.model, "flush_targets", None)
            if callable(flush):
                flush()
        return True

    def _on_rollout_end(self) -> None:
        self._mid_rollout = False
        if self._off_policy:  # every transition of the rollout is stored
            self._mark_consistent()

    def _on_rollout_start(self) -> None:
        # The previous rollout is stored and trained on: the state the next step starts from.
        self._mark_consistent()
        reason = non_finite_reason(_last_loss(self.model), list(self.model.policy.parameters()))
        if self.due or self.stops.requested or reason:
            self.save_now(exact=not reason)
        if reason:
            raise TrainingDiverged(reason)
        if self.stops.signum is not None:
            raise StopRequested(self.stops.signum)
        self._mid_rollout = True  # the next action is about to be drawn

    def save_now(self, exact: bool | None = None) -> int:
        """Save the checkpoint of :attr:`consistent_step` (once per step); returns that step.

        The model's step count reads :attr:`consistent_step` while it is saved, so a step
        counted but not yet stored is not in the checkpoint; the count is put back after.
        ``exact``: whether the run's state is the one its next step starts from; by default,
        whether no step was taken since the last rollout ended (the end of ``learn``)."""
        model = self.model
        counted = int(model.num_timesteps)
        step = counted if self.consistent_step is None else min(counted, self.consistent_step)
        if step != self.saved_step:
            if exact is None:
                exact = not self._mid_rollout
            exact = exact and step == counted
            state = capture(model, self.recorders, exact)
            model.num_timesteps = step
            try:
                with self.stops.saving_section():
                    save_checkpoint(model, self.folder, self.run_path, self._monitor_bytes, state)
            finally:
                model.num_timesteps = counted
            self.saved_step = step
        self.due = False
        return step


def _last_loss(model: BaseAlgorithm) -> float | None:
    """The loss of the latest gradient step (SB3 keeps it in the logger until the next dump)."""
    value = model.logger.name_to_value.get("train/loss") if model.logger is not None else None
    return None if value is None else float(value)


class CommitCallback(BaseCallback):
    """Runs ``commit()`` when training actually starts (see :mod:`tubeclimb.experiments.train`):
    until then a failing command leaves the run folder as it was. A stop requested before
    that point ends the command without committing."""

    def __init__(self, commit: Callable[[], None], stops: StopRequests) -> None:
        super().__init__()
        self.commit = commit
        self.stops = stops
        self.committed = False

    def _on_training_start(self) -> None:
        if self.stops.signum is not None:
            raise StopRequested(self.stops.signum)
        self.commit()
        self.committed = True

    def _on_step(self) -> bool:
        return True
