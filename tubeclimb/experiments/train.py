"""``tubeclimb train``: one agent, one environment, one seed, one run folder.

Starting: the agent config (``agents/<name>.yaml`` plus ``--set`` overrides) and the
environment are resolved and written to a new run folder before anything trains. Resuming
(``--resume RUN_DIR``): everything comes from the folder's ``config.yml`` and its latest
checkpoint (model + replay buffer), and training continues up to the run's budget (or a new
``--timesteps``), appending to its monitor CSV, evaluations and TensorBoard run. Ctrl-C
saves a checkpoint first, so an interrupted run can always be resumed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, StopTrainingOnMaxEpisodes
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from tubeclimb.config.agent import AgentConfig, agent_path, load_agent_config
from tubeclimb.config.base import ConfigError, runs_dir, validate
from tubeclimb.experiments.callbacks import (
    CheckpointCallback,
    EpisodeMetricsCallback,
    FixedCasesEvalCallback,
    save_checkpoint,
)
from tubeclimb.experiments.envs import (
    DEFAULT_EVAL_EPISODES,
    EnvTarget,
    make_eval_env,
    make_train_env,
    resolve_env,
)
from tubeclimb.experiments.factory import build_model, load_model
from tubeclimb.experiments.run_dir import RunDir


class TrainingInterrupted(Exception):
    """Ctrl-C during training; the run folder holds a checkpoint to resume from."""

    def __init__(self, run: Path) -> None:
        super().__init__(
            f"interrupted; checkpoint saved, continue with: tubeclimb train --resume {run}"
        )
        self.run = run


@dataclass(frozen=True)
class TrainResult:
    """Where the run lives and how far it got."""

    run_dir: Path
    num_timesteps: int
    model: BaseAlgorithm


AgentConfigT = TypeVar("AgentConfigT", bound=AgentConfig)


def with_budget(cfg: AgentConfigT, timesteps: int) -> AgentConfigT:
    """``cfg`` with a new training budget, validated like the YAML value (one-line error)."""
    data = {**cfg.model_dump(), "total_timesteps": int(timesteps)}
    return validate(type(cfg), data, "--timesteps")


def train(
    agent: str,
    env: str,
    seed: int = 0,
    timesteps: int | None = None,
    overrides: list[str] | None = None,
    resume: Path | None = None,
    overwrite: bool = False,
    progress_bar: bool = True,
    verbose: int = 0,
    runs_root: Path | None = None,
) -> TrainResult:
    """Train (or resume) one run; see the module docstring. Returns the run folder."""
    th.set_num_threads(1)
    if resume is not None:
        run = RunDir.open(Path(resume))
        agent_name, cfg, target, seed = run.settings()
        if timesteps is not None:
            cfg = with_budget(cfg, timesteps)
            run.update_total_timesteps(timesteps)
    else:
        cfg = load_agent_config(agent, overrides)
        if timesteps is not None:
            cfg = with_budget(cfg, timesteps)
        agent_name = agent_path(agent).stem
        target = resolve_env(env)
        root = runs_root if runs_root is not None else runs_dir()
        run = RunDir.create(root / agent_name / f"{target.name}_{seed}", overwrite=overwrite)
        args = {
            "agent": agent,
            "env": env,
            "seed": seed,
            "timesteps": timesteps,
            "set": overrides or [],
        }
        run.write_settings(agent_name, cfg, target, seed, args)
    return _run(
        run,
        agent_name,
        cfg,
        target,
        seed,
        resuming=resume is not None,
        progress_bar=progress_bar,
        verbose=verbose,
    )


def _run(
    run: RunDir,
    agent_name: str,
    cfg: AgentConfig,
    target: EnvTarget,
    seed: int,
    resuming: bool,
    progress_bar: bool,
    verbose: int,
) -> TrainResult:
    train_env = make_train_env(
        target, cfg.n_envs, seed, run.path, cfg.max_steps_per_episode, append=resuming
    )
    eval_env = make_eval_env(target)
    eval_callback = FixedCasesEvalCallback(
        eval_env,
        n_eval_episodes=eval_env.get_attr("n_cases")[0] or DEFAULT_EVAL_EPISODES,
        eval_freq=max(cfg.eval_freq // cfg.n_envs, 1),
        log_dir=run.path,
        use_masking=cfg.uses_masking,
        verbose=verbose,
    )
    if resuming:
        model = _resume_model(run, cfg, train_env)
        eval_callback.restore(run.path / "evaluations.npz")
    else:
        model = build_model(cfg, train_env, seed, tensorboard_log=run.path, verbose=verbose)
    callbacks: list[BaseCallback] = [
        EpisodeMetricsCallback(),
        eval_callback,
        CheckpointCallback(max(cfg.checkpoint_freq // cfg.n_envs, 1), run.checkpoints),
    ]
    if cfg.max_episodes is not None:
        left = cfg.max_episodes - _episodes_done(model, run)
        if left <= 0:
            raise ConfigError(f"{run.path}: max_episodes ({cfg.max_episodes}) already reached")
        callbacks.append(StopTrainingOnMaxEpisodes(-(-left // cfg.n_envs)))
    remaining = cfg.total_timesteps - model.num_timesteps
    if remaining <= 0:
        raise ConfigError(
            f"{run.path}: already trained {model.num_timesteps} steps of {cfg.total_timesteps}; "
            "pass --timesteps with a larger budget"
        )
    try:
        model.learn(
            remaining,
            callback=callbacks,
            tb_log_name=agent_name,
            reset_num_timesteps=not resuming,
            progress_bar=progress_bar,
        )
    except KeyboardInterrupt:
        save_checkpoint(model, run.checkpoints)
        raise TrainingInterrupted(run.path) from None
    finally:
        train_env.close()
        eval_env.close()
    model.save(run.path / "final_model.zip")
    save_checkpoint(model, run.checkpoints)
    return TrainResult(run.path, int(model.num_timesteps), model)


def _resume_model(run: RunDir, cfg: AgentConfig, env: Any) -> BaseAlgorithm:
    checkpoint = run.checkpoints / "last_model.zip"
    if not checkpoint.is_file():
        raise ConfigError(f"{run.path}: no checkpoint to resume from ({checkpoint} missing)")
    model = load_model(cfg, checkpoint, env=env)
    model.tensorboard_log = str(run.path)  # the folder may have moved since it was saved
    buffer = run.checkpoints / "last_replay_buffer.pkl"
    if isinstance(model, OffPolicyAlgorithm) and buffer.is_file():
        model.load_replay_buffer(buffer)
    return model


def _episodes_done(model: BaseAlgorithm, run: RunDir) -> int:
    """Training episodes so far: the off-policy counter, else the monitor CSV rows."""
    if isinstance(model, OffPolicyAlgorithm):
        return int(model._episode_num)
    rows = 0
    for csv in run.path.glob("*.monitor.csv"):
        rows += max(sum(1 for _ in csv.open(encoding="utf-8")) - 2, 0)
    return rows
