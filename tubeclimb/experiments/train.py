"""``tubeclimb train``: one agent, one environment, one seed, one run folder.

Starting: the agent config (``agents/<name>.yaml`` plus ``--set`` overrides), the environment
and the seed are resolved and checked before anything is written; the run folder is then
prepared (``--overwrite`` moves the previous run aside) and kept only once training actually
starts: a command that fails before leaves the folder as it was.

Resuming (``--resume RUN_DIR``): agent, task and seed come from the folder's ``config.yml``
(the resolved copies, not the files they were read from), model and replay buffer from its
checkpoint, verified as one unit (:mod:`tubeclimb.experiments.checkpoint`). When training
starts, the run files go back to the checkpoint's step: the evaluations and best model saved
with it, the monitor CSVs cut to their length at that step; a new ``--timesteps`` is recorded
in ``config.yml`` only then. Evaluation and checkpoint schedules count from the run's start, so
a resumed run evaluates and saves at the same steps as an uninterrupted one. A checkpoint
saved between rollouts (all periodic and stop checkpoints) also restores the random
generators and rebuilds the environments' episodes in progress
(:mod:`tubeclimb.experiments.rng_state`): the resumed run is then the uninterrupted one, bit
for bit (same weights, evaluations, best model and monitor rows).

Stopping: Ctrl-C or SIGTERM saves a checkpoint at the next consistent point and exits (130 /
143). A non-finite loss or parameter, or any error once training has started, saves a
checkpoint first and ends with a one-line :class:`TrainingFailed` (exit 1); the traceback goes
to ``error.log`` in the run folder.
"""

from __future__ import annotations

import shutil
import signal
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import torch as th
from sb3_contrib.common.maskable.utils import is_masking_supported
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, StopTrainingOnMaxEpisodes
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from tubeclimb.config.agent import AgentConfig, agent_path, load_agent_config
from tubeclimb.config.base import ConfigError, runs_dir, validate
from tubeclimb.experiments.buffer_io import load_buffer
from tubeclimb.experiments.callbacks import (
    CheckpointCallback,
    CommitCallback,
    EpisodeMetricsCallback,
    FixedCasesEvalCallback,
)
from tubeclimb.experiments.checkpoint import Checkpoint, read_checkpoint
from tubeclimb.experiments.envs import (
    DEFAULT_EVAL_EPISODES,
    EnvTarget,
    make_eval_env,
    make_train_env,
    resolve_env,
)
from tubeclimb.experiments.factory import build_model
from tubeclimb.experiments.model_io import load_model_file
from tubeclimb.experiments.rng_state import arm_environments, install_recorders, load_state
from tubeclimb.experiments.run_dir import PreparedRun, RunDir, prepare_run_folder
from tubeclimb.experiments.stopping import (
    StopRequested,
    StopRequests,
    TrainingDiverged,
)
from tubeclimb.experiments.tensorboard import EpisodeSnapshot, HParamsCallback

#: Seeds are 32-bit (numpy's and gymnasium's seeding accept [0, 2**32 - 1]).
MAX_SEED = 2**32 - 1
ERROR_LOG = "error.log"


class TrainingInterrupted(Exception):  # noqa: N818  (an outcome, not a bug)
    """Ctrl-C or SIGTERM during training; the run folder holds a checkpoint to resume from."""

    def __init__(self, run: Path, signum: int = signal.SIGINT, saved: bool = True) -> None:
        name = signal.Signals(signum).name
        if saved:
            text = f"{name}: checkpoint saved, continue with: tubeclimb train --resume {run}"
        else:
            text = f"{name} before training started; {run} is unchanged"
        super().__init__(text)
        self.run = run
        self.signum = signum


class TrainingFailed(Exception):
    """Training stopped on an error (non-finite values, a failing env...), after a checkpoint."""

    def __init__(self, run: Path, step: int, reason: str) -> None:
        super().__init__(
            f"training failed at step {step}: {reason}; checkpoint saved in {run} "
            f"(details in {run / ERROR_LOG})"
        )
        self.run = run
        self.step = step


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


def check_seed(seed: int) -> int:
    """The seed, or a one-line error when numpy and gymnasium cannot take it."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise ConfigError(f"--seed {seed}: must be an integer in [0, {MAX_SEED}]")
    return seed


@dataclass
class _Plan:
    """Everything a training command needs, checked; the folder set-up still undoable."""

    prepared: PreparedRun
    agent_name: str
    cfg: AgentConfig
    target: EnvTarget
    seed: int
    checkpoint: Checkpoint | None = None

    @property
    def run(self) -> RunDir:
        return self.prepared.run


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
    with StopRequests() as stops:
        if resume is not None:
            plan = _plan_resume(Path(resume), timesteps)
        else:
            plan = _plan_start(agent, env, seed, timesteps, overrides, overwrite, runs_root)
        return _run(plan, stops, progress_bar, verbose)


def _plan_start(
    agent: str,
    env: str,
    seed: int,
    timesteps: int | None,
    overrides: list[str] | None,
    overwrite: bool,
    runs_root: Path | None,
) -> _Plan:
    check_seed(seed)
    cfg = load_agent_config(agent, overrides)
    if timesteps is not None:
        cfg = with_budget(cfg, timesteps)
    agent_name = agent_path(agent).stem
    target = resolve_env(env)
    root = runs_root if runs_root is not None else runs_dir()
    prepared = prepare_run_folder(root / agent_name / f"{target.name}_{seed}", overwrite)
    args = {
        "agent": agent,
        "env": env,
        "seed": seed,
        "timesteps": timesteps,
        "set": overrides or [],
    }
    try:
        prepared.run.write_settings(agent_name, cfg, target, seed, args)
    except BaseException:
        prepared.abort()
        raise
    return _Plan(prepared, agent_name, cfg, target, seed)


def _plan_resume(path: Path, timesteps: int | None) -> _Plan:
    """Read and check everything a resume needs; nothing is written before training starts."""
    run = RunDir.open(path)
    agent_name, cfg, target, seed = run.settings()
    run.check_inputs()
    if timesteps is not None:
        cfg = with_budget(cfg, timesteps)
    checkpoint = read_checkpoint(run.checkpoints)
    for name, size in checkpoint.monitor_bytes.items():
        csv = run.path / name
        if not csv.is_file() or csv.stat().st_size < size:
            raise ConfigError(
                f"{csv}: shorter than at the checkpoint of step "
                f"{checkpoint.num_timesteps}; cannot resume"
            )
    if cfg.total_timesteps <= checkpoint.num_timesteps:
        raise ConfigError(
            f"{run.path}: already trained {checkpoint.num_timesteps} steps of "
            f"{cfg.total_timesteps}; pass --timesteps with a larger budget"
        )
    if cfg.max_episodes is not None and checkpoint.episodes >= cfg.max_episodes:
        raise ConfigError(f"{run.path}: max_episodes ({cfg.max_episodes}) already reached")

    def commit() -> None:
        if timesteps is not None:
            run.update_total_timesteps(timesteps)
        _restore_run_files(run, checkpoint)

    return _Plan(PreparedRun(run, commit=commit), agent_name, cfg, target, seed, checkpoint)


def _restore_run_files(run: RunDir, checkpoint: Checkpoint) -> None:
    """Put the run's evaluations, best model and monitor logs back to the checkpoint's step."""
    for name in ("evaluations.npz", "best_model.zip"):
        saved = checkpoint.run_file(name)
        if saved is not None:
            shutil.copyfile(saved, run.path / name)
        else:
            (run.path / name).unlink(missing_ok=True)
    if checkpoint.run_file("evaluations.npz") is not None:
        _keep_evaluations_up_to(run.path / "evaluations.npz", checkpoint.num_timesteps)
    for name, size in checkpoint.monitor_bytes.items():
        with (run.path / name).open("r+b") as handle:
            handle.truncate(size)


def _keep_evaluations_up_to(path: Path, step: int) -> None:
    """Drop the evaluations after ``step`` (a checkpoint saved while its step was evaluated
    holds that evaluation, which the resumed run makes again)."""
    with np.load(path, allow_pickle=False) as data:
        keep = int(np.sum(data["timesteps"] <= step))
        arrays = {name: data[name][:keep] for name in data.files}
    np.savez(path, **arrays)


def _run(plan: _Plan, stops: StopRequests, progress_bar: bool, verbose: int) -> TrainResult:
    run, cfg, target = plan.run, plan.cfg, plan.target
    resuming = plan.checkpoint is not None
    envs: list[VecEnv] = []
    snapshot = EpisodeSnapshot(target, cfg.uses_masking)
    commit = CommitCallback(plan.prepared.commit, stops)
    saver = CheckpointCallback(
        max(cfg.checkpoint_freq // cfg.n_envs, 1), run.checkpoints, run.path, stops
    )
    model: BaseAlgorithm | None = None
    try:
        train_env = make_train_env(
            target, cfg.n_envs, plan.seed, run.path, cfg.max_steps_per_episode, append=resuming
        )
        envs.append(train_env)
        saver.recorders = install_recorders(train_env)
        _check_env(cfg, train_env, target)
        eval_env = make_eval_env(target)
        envs.append(eval_env)
        eval_callback = FixedCasesEvalCallback(
            eval_env,
            n_eval_episodes=eval_env.get_attr("n_cases")[0] or DEFAULT_EVAL_EPISODES,
            eval_freq=max(cfg.eval_freq // cfg.n_envs, 1),
            log_dir=run.path,
            use_masking=cfg.uses_masking,
            verbose=verbose,
            snapshot=snapshot.log,
        )
        model = _model(plan, train_env, verbose)
        if plan.checkpoint is not None:
            eval_callback.restore(
                plan.checkpoint.run_file("evaluations.npz"), plan.checkpoint.num_timesteps
            )
            saver.saved_step = plan.checkpoint.num_timesteps
            if plan.checkpoint.has_resume_state:
                state = load_state(plan.checkpoint.folder)
                arm_environments(train_env, saver.recorders, state)
                saver.restore = state  # the generators, once nothing else draws
        callbacks: list[BaseCallback] = [
            commit,
            HParamsCallback(_resolved_config(plan)),
            EpisodeMetricsCallback(),
            eval_callback,
            saver,
        ]
        # The schedules count env steps of the whole run: continue where the checkpoint was.
        done_calls = int(model.num_timesteps) // cfg.n_envs
        eval_callback.n_calls = saver.n_calls = done_calls
        if cfg.max_episodes is not None:
            left = cfg.max_episodes - _episodes_done(model, run)
            callbacks.append(StopTrainingOnMaxEpisodes(-(-left // cfg.n_envs)))
        model.learn(
            cfg.total_timesteps - int(model.num_timesteps),
            callback=callbacks,
            tb_log_name=plan.agent_name,
            reset_num_timesteps=not resuming,
            progress_bar=progress_bar,
        )
        saver.save_now()  # a stop by max_episodes leaves the last step's transition out
        model.save(run.path / "final_model.zip")
    except StopRequested as stop:
        if not commit.committed:
            plan.prepared.abort()
            raise TrainingInterrupted(run.path, stop.signum, saved=False) from None
        raise TrainingInterrupted(run.path, stop.signum) from None
    except KeyboardInterrupt:  # a third signal, or an interrupt outside the handlers
        if not commit.committed:
            plan.prepared.abort()
            raise
        saver.save_now(exact=False)
        raise TrainingInterrupted(run.path) from None
    except TrainingDiverged as exc:
        _log_error(run, exc)
        raise TrainingFailed(run.path, saver.saved_step or 0, str(exc)) from None
    except Exception as exc:
        if not commit.committed or model is None:
            plan.prepared.abort()
            raise
        _log_error(run, exc)
        step = saver.save_now(exact=False)
        raise TrainingFailed(run.path, step, _one_line(exc)) from None
    finally:
        for env in envs:
            env.close()
        snapshot.close()
    return TrainResult(run.path, int(model.num_timesteps), model)


def _model(plan: _Plan, env: VecEnv, verbose: int) -> BaseAlgorithm:
    """A new model, or the checkpoint's with its replay buffer (one-line errors)."""
    cfg = plan.cfg
    if plan.checkpoint is None:
        try:
            return build_model(cfg, env, plan.seed, tensorboard_log=plan.run.path, verbose=verbose)
        except (ValueError, TypeError, KeyError) as exc:
            raise ConfigError(
                f"--env {plan.target.name}: {plan.agent_name} cannot use this "
                f"environment ({_one_line(exc)})"
            ) from None
    checkpoint = plan.checkpoint
    model = load_model_file(cfg, checkpoint.model_file, env, plan.target.name)
    model.tensorboard_log = str(plan.run.path)  # the folder may have moved since it was saved
    model.verbose = verbose
    if isinstance(model, OffPolicyAlgorithm):
        if not checkpoint.has_buffer or model.replay_buffer is None:
            raise ConfigError(f"{checkpoint.folder}: the checkpoint has no replay buffer")
        load_buffer(model.replay_buffer, checkpoint.folder, checkpoint.num_timesteps)
    return model


def _check_env(cfg: AgentConfig, env: VecEnv, target: EnvTarget) -> None:
    """One-line errors for environments the agents cannot train on."""
    from gymnasium import spaces

    if not isinstance(env.action_space, spaces.Discrete):
        raise ConfigError(
            f"--env {target.name}: needs a discrete action space, "
            f"got {type(env.action_space).__name__}"
        )
    if cfg.uses_masking and not is_masking_supported(env):
        raise ConfigError(
            f"--env {target.name}: a masked agent needs an environment with "
            "action_masks() (use an unmasked variant such as d3qn)"
        )


def _resolved_config(plan: _Plan) -> dict[str, Any]:
    """What ``config.yml`` records, without the task: the HParams record."""
    return {
        "agent_name": plan.agent_name,
        "agent": plan.cfg.model_dump(mode="json"),
        "env": plan.target.as_dict(),
        "seed": plan.seed,
    }


def _log_error(run: RunDir, exc: BaseException) -> None:
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    (run.path / ERROR_LOG).write_text(text, encoding="utf-8")


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0] if text else ''}".rstrip(": ")


def _episodes_done(model: BaseAlgorithm, run: RunDir) -> int:
    """Training episodes so far: the off-policy counter, else the monitor CSV rows."""
    if isinstance(model, OffPolicyAlgorithm):
        return int(model._episode_num)
    rows = 0
    for csv in run.path.glob("*.monitor.csv"):
        rows += max(sum(1 for _ in csv.open(encoding="utf-8")) - 2, 0)
    return rows
