"""Which environment a run uses, and how training and evaluation copies of it are built.

``--env`` accepts a task name (``envs/tasks/<name>.yaml``), a task YAML path or any registered
gymnasium id; TubeClimb ids resolve to their task, so every spelling of one task lands in the
same run folder. Evaluation plays the task's fixed evaluation episodes in order
(:class:`FixedEpisodes`), so every method and every evaluation is scored on the same cases; an
environment without fixed cases gets seeded resets instead (same cases every time, too).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from tubeclimb.config.base import ConfigError
from tubeclimb.config.task import load_task

#: The per-episode metrics the monitor CSV keeps next to reward and length.
MONITOR_KEYWORDS = ("is_success", "termination_reason")
#: First reset seed of the seeded evaluation cases of environments without fixed cases.
EVAL_SEED_BASE = 10_000
#: Evaluation episodes of an environment without fixed cases (seeded resets).
DEFAULT_EVAL_EPISODES = 10


@dataclass(frozen=True)
class EnvTarget:
    """A resolved ``--env``: a TubeClimb task file or a plain gymnasium id."""

    name: str
    task_path: Path | None = None
    gym_id: str | None = None

    def make(self, max_steps: int | None = None) -> gym.Env:
        """A fresh environment; ``max_steps`` overrides a task's step limit (training only)."""
        if self.task_path is not None:
            from tubeclimb.env import TubeClimbEnv

            if max_steps is None:
                return TubeClimbEnv(self.task_path)
            task, _ = load_task(self.task_path)
            termination = task.termination.model_copy(update={"max_steps": max_steps})
            return TubeClimbEnv(task.model_copy(update={"termination": termination}))
        assert self.gym_id is not None
        env = gym.make(self.gym_id)
        if max_steps is not None:
            env = gym.wrappers.TimeLimit(env, max_steps)
        return env

    def as_dict(self) -> dict[str, Any]:
        """Plain values for ``config.yml``."""
        return {
            "name": self.name,
            "task_path": None if self.task_path is None else str(self.task_path),
            "gym_id": self.gym_id,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> EnvTarget:
        task = data.get("task_path")
        return cls(
            name=data["name"],
            task_path=None if task is None else Path(task),
            gym_id=data.get("gym_id"),
        )


def resolve_env(spec: str) -> EnvTarget:
    """Resolve ``--env``: task name, task YAML path or gymnasium id (one-line error otherwise)."""
    from tubeclimb.env import TASKS_DIR

    if spec in gym.registry:
        kwargs = gym.registry[spec].kwargs or {}
        if "config" in kwargs and str(gym.registry[spec].entry_point).startswith("tubeclimb."):
            return _task_target(Path(kwargs["config"]))
        return EnvTarget(name=_safe_name(spec), gym_id=spec)
    path = Path(spec)
    if path.suffix in (".yaml", ".yml") or path.is_file():
        if not path.is_file():
            raise ConfigError(f"--env {spec}: file not found")
        return _task_target(path)
    candidate = Path(TASKS_DIR) / f"{spec}.yaml"
    if candidate.is_file():
        return _task_target(candidate)
    known = ", ".join(sorted(p.stem for p in Path(TASKS_DIR).glob("*.yaml")))
    raise ConfigError(f"--env {spec}: not a task name, task YAML or gymnasium id; tasks: {known}")


def _task_target(path: Path) -> EnvTarget:
    task, _ = load_task(path)
    return EnvTarget(name=_safe_name(task.name), task_path=path.resolve())


def _safe_name(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text)


class FixedEpisodes(gym.Wrapper):
    """Each reset plays the next fixed evaluation case (wrapping around); ``restart_cases()``
    goes back to the first, which the evaluation callback does before every evaluation."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        cases = getattr(env.unwrapped, "evaluation_episodes", None)
        self.n_cases = len(cases()) if callable(cases) else 0
        self.next_case = 0

    def restart_cases(self) -> None:
        """The next reset plays case 0."""
        self.next_case = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        index = self.next_case
        self.next_case += 1
        if self.n_cases:
            options = {**(options or {}), "eval_index": index % self.n_cases}
            return self.env.reset(seed=seed, options=options)
        return self.env.reset(seed=EVAL_SEED_BASE + index, options=options)


def make_train_env(
    target: EnvTarget,
    n_envs: int,
    seed: int,
    log_dir: Path | None,
    max_steps: int | None = None,
    append: bool = False,
) -> VecEnv:
    """``n_envs`` monitored training copies in a DummyVecEnv, seeded ``seed, seed + 1, ...``.

    Each copy writes ``<log_dir>/<i>.monitor.csv`` (RL-Zoo naming; ``append`` on resume keeps
    the episodes of the interrupted run).
    """

    def factory(index: int) -> Callable[[], gym.Env]:
        def make() -> gym.Env:
            env = target.make(max_steps)
            filename = None if log_dir is None else str(log_dir / f"{index}.monitor.csv")
            return Monitor(
                env, filename, info_keywords=_keywords(env), override_existing=not append
            )

        return make

    venv = DummyVecEnv([factory(i) for i in range(n_envs)])
    venv.seed(seed)
    return venv


def make_eval_env(target: EnvTarget) -> VecEnv:
    """One monitored environment playing the fixed evaluation cases (no file)."""
    return DummyVecEnv([lambda: Monitor(FixedEpisodes(target.make()))])


def _keywords(env: gym.Env) -> tuple[str, ...]:
    """Monitor keywords the environment provides (plain gym envs may lack them)."""
    from tubeclimb.env import TubeClimbEnv

    return MONITOR_KEYWORDS if isinstance(env.unwrapped, TubeClimbEnv) else ()
