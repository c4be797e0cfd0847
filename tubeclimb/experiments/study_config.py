"""The study YAML (``studies/*.yaml``) of ``tubeclimb ablate``: its schema, loading and checks.

:class:`StudyConfig` is the schema; :func:`load_study` reads and checks a file (agents, tasks
and budget keys must exist, so that a typo fails now, not after hours of training). A task is a
name or a variant (:class:`TaskEntry`: a task with dotted ``set`` keys such as
``reward.progress_weight``), validated by the task schema like an agent's ``set`` by its own.
Planner entries (``{name: exact, planner: exact}``) are not agent YAML files:
:func:`planner_support` says whether ``tubeclimb.experiments.evaluate`` can evaluate them yet.
How a study runs: :mod:`tubeclimb.experiments.study`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, model_validator

from tubeclimb.config.base import PROJECT_ROOT, ConfigError, StrictModel, load_yaml, validate
from tubeclimb.protocols import SEARCH_PLANNERS

#: Folder of the study YAML files (a bare name given to ``tubeclimb ablate`` is looked up here).
STUDIES_DIR = PROJECT_ROOT / "studies"
#: Planners the study knows by name (they are not agent YAML files).
PLANNERS = SEARCH_PLANNERS


# ----------------------------------------------------------------------------- schema


class AgentEntry(StrictModel):
    """One column of the comparison: an agent YAML (with overrides) or a planner."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", description="Column name, folder name.")
    agent: str | None = Field(None, description="agents/<agent>.yaml (default: name).")
    planner: Literal["exact", "greedy"] | None = Field(None, description="A search planner.")
    set: dict[str, Any] = Field(default_factory=dict, description="Agent config overrides.")

    @model_validator(mode="after")
    def _agent_or_planner(self) -> AgentEntry:
        if self.planner is not None and (self.agent is not None or self.set):
            raise ValueError("a planner entry takes neither agent nor set")
        return self


class TaskEntry(StrictModel):
    """A task variant: a task file with ``set`` overrides under a new name (e.g. other reward
    weights). The study writes it into ``<study>/tasks/<name>.yaml``; it is checked like any
    task file (:class:`tubeclimb.config.task.TaskConfig`), so a bad key fails before training."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", description="Task name, folder name.")
    task: str = Field(description="The task it varies: a name in envs/tasks/ or a task YAML.")
    set: dict[str, Any] = Field(
        default_factory=dict,
        description="Task keys, dotted (reward.progress_weight: 2.0); a value replaces the key's.",
    )


class Budgets(StrictModel):
    """Training budgets (env steps): per agent entry, else per task, else the default."""

    default: int | None = Field(None, gt=0, description="None: the agent YAML's own budget.")
    tasks: dict[str, int] = Field(default_factory=dict)
    agents: dict[str, int] = Field(default_factory=dict)

    def timesteps(self, agent: str, task: str) -> int | None:
        return self.agents.get(agent, self.tasks.get(task, self.default))


class HeldOutConfig(StrictModel):
    """Cases training never saw, each a derived task evaluated like ``evaluate --env``."""

    eval_seeds: list[int] = Field(default_factory=list, description="Other start-goal seeds.")
    plugging: list[float] = Field(
        default_factory=list, description="Random plugging fractions (0-1), e.g. 0, .05, .1, .2."
    )
    plugging_mode: Literal["uniform", "clustered", "periphery"] = "uniform"
    tasks: list[str] = Field(default_factory=list, description="Other tasks, e.g. sg_half.")
    seed: int = Field(90210, ge=0, description="Evaluation seed of the plugging tasks.")
    episodes: int | None = Field(None, gt=0, description="Cases per held-out task (None: all).")
    node_budget: int | None = Field(
        None,
        gt=0,
        description="Expanded nodes of each exact search of a held-out case (the exact "
        "planner and every optimality gap; None: tubeclimb.planners.search.NODE_BUDGET).",
    )
    time_budget_s: float | None = Field(
        None, gt=0, description="Seconds of each such search (None: search.TIME_BUDGET_S)."
    )

    @model_validator(mode="after")
    def _fractions(self) -> HeldOutConfig:
        for value in self.plugging:
            if not 0.0 <= value < 1.0:
                raise ValueError(f"plugging fraction {value} outside [0, 1)")
        return self


class StudyConfig(StrictModel):
    """A study YAML (``studies/*.yaml``)."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    agents: list[AgentEntry | str] = Field(min_length=1)
    tasks: list[TaskEntry | str] = Field(min_length=1)
    seeds: list[int] = Field(min_length=1)
    budgets: Budgets = Field(default_factory=Budgets)
    set: dict[str, Any] = Field(
        default_factory=dict, description="Overrides for every learned agent (before its own)."
    )
    heldout: HeldOutConfig = Field(default_factory=HeldOutConfig)
    eval_episodes: int | None = Field(None, gt=0, description="Training-task cases (None: all).")
    notes: list[str] = Field(
        default_factory=list, description="Markdown lines the report prints under its header."
    )

    def task_names(self) -> list[str]:
        """The study's task names (a variant's own name)."""
        return [t if isinstance(t, str) else t.name for t in self.tasks]

    def entries(self) -> list[AgentEntry]:
        out = [AgentEntry(name=a) if isinstance(a, str) else a for a in self.agents]
        return [AgentEntry(name=e.name, planner=e.name) if _is_bare_planner(e) else e for e in out]


def _is_bare_planner(entry: AgentEntry) -> bool:
    return (
        entry.agent is None and entry.planner is None and not entry.set and (entry.name in PLANNERS)
    )


# ----------------------------------------------------------------------------- loading


def study_file(path: str | Path) -> Path:
    """A study path, or a bare name looked up in ``studies/``."""
    file = Path(path)
    if not file.is_file() and not file.suffix:
        file = STUDIES_DIR / f"{path}.yaml"
    return file


def load_study(path: str | Path) -> StudyConfig:
    """A study YAML, checked (one-line :class:`ConfigError` naming the file and the key)."""
    file = study_file(path)
    data = load_yaml(file)
    study = validate(StudyConfig, data, str(file))
    _check_names(study, str(file))
    return study


def _check_names(study: StudyConfig, source: str) -> None:
    """Agents, tasks and budget keys must exist: errors now, not after hours of training."""
    from tubeclimb.config.agent import load_agent_config
    from tubeclimb.experiments.envs import resolve_env

    entries = study.entries()
    names = [e.name for e in entries]
    for i, entry in enumerate(entries):
        if names.count(entry.name) > 1:
            raise ConfigError(f"{source}: agents.{i}.name: {entry.name!r} given twice")
        if entry.planner is not None:
            continue
        try:
            load_agent_config(entry.agent or entry.name, set_overrides(study.set, entry.set))
        except ConfigError as exc:
            raise ConfigError(f"{source}: agents.{i} ({entry.name}): {exc}") from None
    for key, tasks in (("tasks", study.tasks), ("heldout.tasks", study.heldout.tasks)):
        for i, task in enumerate(tasks):
            if isinstance(task, TaskEntry):
                variant_data(task, f"{source}: {key}.{i} ({task.name})")
                continue
            try:
                resolve_env(task)
            except ConfigError as exc:
                raise ConfigError(f"{source}: {key}.{i}: {exc}") from None
    task_names = study.task_names()
    for i, name in enumerate(task_names):
        if name in task_names[:i]:
            raise ConfigError(f"{source}: tasks.{i}: {name!r} given twice")
    for key in study.budgets.tasks:
        if key not in task_names:
            raise ConfigError(f"{source}: budgets.tasks.{key}: not one of the study's tasks")
    for key in study.budgets.agents:
        if key not in names:
            raise ConfigError(f"{source}: budgets.agents.{key}: not one of the study's agents")
    if len(set(study.seeds)) != len(study.seeds):
        raise ConfigError(f"{source}: seeds: a seed is given twice")


def base_task_data(task: str) -> dict[str, Any]:
    """The YAML mapping of ``task`` (a name or a path) with its plate and robot paths made
    absolute, so that a copy written elsewhere loads from anywhere."""
    from tubeclimb.config.base import resolve_path
    from tubeclimb.experiments.envs import resolve_env

    target = resolve_env(task)
    if target.task_path is None:
        raise ConfigError(f"{task}: a gymnasium id, not a task file (allowed: a TubeClimb task)")
    data = load_yaml(target.task_path)
    for key in ("plate", "robot"):
        if isinstance(data.get(key), str):
            data[key] = str(resolve_path(data[key], target.task_path.parent).resolve())
    return data


def variant_data(entry: TaskEntry, source: str) -> dict[str, Any]:
    """The task YAML mapping of a variant: its base task with ``set`` applied, checked against
    the task schema (one-line :class:`ConfigError` naming ``source`` and the key)."""
    from tubeclimb.config.task import TaskConfig

    try:
        data = base_task_data(entry.task)
    except ConfigError as exc:
        raise ConfigError(f"{source}: task: {exc}") from None
    for key, value in entry.set.items():
        parts = key.split(".")
        node = data
        for depth, part in enumerate(parts[:-1]):
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                prefix = ".".join(parts[: depth + 1])
                raise ConfigError(f"{source}: set.{key}: {prefix} is not a mapping of keys")
        node[parts[-1]] = value
    base = data.get("description", "")
    change = ", ".join(f"{k}={v}" for k, v in entry.set.items()) or "no change"
    data = {**data, "name": entry.name, "description": f"{base} (study variant: {change})"}
    validate(TaskConfig, data, f"{source} (with set)")
    return data


def set_overrides(*layers: dict[str, Any]) -> list[str]:
    """``--set`` strings (YAML values) of the merged override layers, later ones winning."""
    merged: dict[str, Any] = {}
    for layer in layers:
        merged.update(layer)
    return [f"{k}={_yaml_value(v)}" for k, v in merged.items()]


def _yaml_value(value: Any) -> str:
    """``value`` as the one-line YAML that ``--set`` parses back to it."""
    text = yaml.safe_dump(value, default_flow_style=True).strip()
    return text.removesuffix("...").strip()


# ----------------------------------------------------------------------------- planners


def planner_support(name: str) -> Callable[..., Any]:
    """:func:`tubeclimb.experiments.evaluate.evaluate_planner` for a known planner ``name``;
    an unknown one is a one-line error before the study runs anything."""
    from tubeclimb.experiments import evaluate

    if name not in evaluate.PLANNERS:
        raise ConfigError(
            f"planner {name}: not a planner (allowed: {', '.join(evaluate.PLANNERS)})"
        )
    return evaluate.evaluate_planner


def evaluate_planner(
    name: str,
    task: str,
    episodes: int | None,
    node_budget: int | None = None,
    time_budget: float | None = None,
) -> Any:
    """A planner on ``task``'s fixed cases: the same :class:`Evaluation` as ``evaluate_run``;
    the budgets bound each exact search (None: the search module's defaults)."""
    return planner_support(name)(
        name, task, episodes, node_budget=node_budget, time_budget=time_budget
    )
