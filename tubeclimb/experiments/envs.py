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

from tubeclimb.config.base import ConfigError, validate
from tubeclimb.config.task import TaskConfig, load_task

#: The per-episode metrics the monitor CSV keeps next to reward and length.
MONITOR_KEYWORDS = ("is_success", "termination_reason")
#: First reset seed of the seeded evaluation cases of environments without fixed cases.
EVAL_SEED_BASE = 10_000
#: Evaluation episodes of an environment without fixed cases (seeded resets).
DEFAULT_EVAL_EPISODES = 10


@dataclass(frozen=True)
class EnvTarget:
    """A resolved ``--env``: a TubeClimb task (file, or the copy a run folder keeps) or a plain
    gymnasium id.

    ``task`` is the resolved task a run folder stored in ``config.yml``: when set, it is what
    the environment is built from, so editing the task file after training changes neither
    the evaluation nor a resume (``task_path`` then only records where it came from).
    """

    name: str
    task_path: Path | None = None
    gym_id: str | None = None
    task: TaskConfig | None = None

    def make(self, max_steps: int | None = None, render_mode: str | None = None) -> gym.Env:
        """A fresh environment; ``max_steps`` overrides a task's step limit (training only)."""
        if self.task is not None or self.task_path is not None:
            from tubeclimb.env import TubeClimbEnv

            if self.task is None and max_steps is None:  # a task file, as it is
                return TubeClimbEnv(self.task_path, render_mode=render_mode)
            task = self.resolved_task()
            assert task is not None
            if max_steps is not None:
                termination = task.termination.model_copy(update={"max_steps": max_steps})
                task = task.model_copy(update={"termination": termination})
            return TubeClimbEnv(task, render_mode=render_mode)
        assert self.gym_id is not None
        env = gym.make(self.gym_id)
        if max_steps is not None:
            env = gym.wrappers.TimeLimit(env, max_steps)
        return env

    def as_dict(self) -> dict[str, Any]:
        """Plain values for ``config.yml`` (the task itself is stored beside, as ``task``)."""
        return {
            "name": self.name,
            "task_path": None if self.task_path is None else str(self.task_path),
            "gym_id": self.gym_id,
        }

    def resolved_task(self) -> TaskConfig | None:
        """The task this target plays (read from its file unless already stored)."""
        if self.task is not None or self.task_path is None:
            return self.task
        return anchored_task(*load_task(self.task_path))

    @classmethod
    def from_dict(
        cls, data: dict[str, Any], task: dict[str, Any] | None = None, source: str = "config.yml"
    ) -> EnvTarget:
        """The target stored in a run folder; ``task``: its stored task (validated again)."""
        path = data.get("task_path")
        return cls(
            name=data["name"],
            task_path=None if path is None else Path(path),
            gym_id=data.get("gym_id"),
            task=None if task is None else validate(TaskConfig, task, f"{source}: task"),
        )


def anchored_task(task: TaskConfig, base_dir: Path) -> TaskConfig:
    """``task`` with the robot, plate and plugging-map paths it reads made absolute, resolved
    against ``base_dir`` (its file's folder) as the world builder does: a copy stored in a run
    folder then reads the same files wherever it is built from (not relative to the project).
    A plate file's own plugging path stays relative to that file, as it is read."""
    from tubeclimb.config.base import resolve_path
    from tubeclimb.config.plate import MapPlugging, PlateConfig
    from tubeclimb.config.task import robot_path
    from tubeclimb.plate.build import plate_path

    plate: PlateConfig | str
    if isinstance(task.plate, PlateConfig):
        plate = task.plate
        if isinstance(plate.plugging, MapPlugging):
            csv = str(resolve_path(plate.plugging.csv, base_dir).resolve())
            plate = plate.model_copy(
                update={"plugging": plate.plugging.model_copy(update={"csv": csv})}
            )
    else:
        plate = str(plate_path(resolve_path(task.plate, base_dir)).resolve())
    robot = str(robot_path(task, base_dir).resolve())
    return task.model_copy(update={"plate": plate, "robot": robot})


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
