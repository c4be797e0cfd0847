"""Planning a study: the checked study YAML expanded into one :class:`RunSpec` per run.

:func:`plan_study` writes the study folder (resolved YAML, derived held-out tasks) and lists
the runs, each with its run folder ``<study>/runs/<entry>/<agent>/<task>_<seed>/`` (a planner
entry: ``<study>/runs/<entry>/<task>_<seed>/``, one seed). How a study runs:
:mod:`tubeclimb.experiments.study`.
"""

from __future__ import annotations

import shlex
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from tubeclimb.config.base import ConfigError, runs_dir
from tubeclimb.experiments.study_config import (
    StudyConfig,
    load_study,
    planner_support,
    set_overrides,
    study_file,
    variant_data,
)
from tubeclimb.experiments.study_heldout import derive_heldout_tasks


@dataclass(frozen=True)
class RunSpec:
    """One unit of work, plain data so that it pickles to a process or a Ray worker."""

    entry: str
    agent: str | None
    planner: str | None
    task: str
    seed: int
    timesteps: int | None
    overrides: list[str]
    run_dir: str
    runs_root: str
    cache_root: str
    heldout: list[str] = field(default_factory=list)
    heldout_episodes: int | None = None
    eval_episodes: int | None = None
    #: Exact-search budget (nodes, seconds) of the held-out cases; None: the search defaults.
    heldout_node_budget: int | None = None
    heldout_time_budget: float | None = None

    @property
    def label(self) -> str:
        task = Path(self.task).stem if self.task.endswith((".yaml", ".yml")) else self.task
        return f"{self.entry}/{task}_{self.seed}"


@dataclass(frozen=True)
class StudyPlan:
    """A checked study: its folder, its config and every run."""

    config: StudyConfig
    folder: Path
    runs: list[RunSpec]


def default_folder(study: StudyConfig) -> Path:
    """Where a study lives unless ``--out`` says otherwise: ``runs/studies/<name>/``."""
    return runs_dir() / "studies" / study.name


def plan_study(path: str | Path, folder: Path | None = None) -> StudyPlan:
    """Check the study, write its folder (resolved YAML, command, commit, derived tasks) and
    list its runs. Planner entries need planner support (else a one-line error, nothing run)."""
    from tubeclimb.experiments.envs import resolve_env

    study = load_study(path)
    for i, entry in enumerate(study.entries()):
        if entry.planner is not None:
            try:
                planner_support(entry.planner)
            except ConfigError as exc:
                raise ConfigError(f"{study_file(path)}: agents.{i}: {exc}") from None
    out = Path(folder) if folder is not None else default_folder(study)
    out.mkdir(parents=True, exist_ok=True)
    _write_study_files(out, study)
    runs: list[RunSpec] = []
    for name, task in zip(study.task_names(), _task_files(study, out / "tasks"), strict=True):
        target = resolve_env(task)
        derived = [str(p) for p in derive_heldout_tasks(task, study.heldout, out / "tasks")]
        derived += list(study.heldout.tasks)
        for entry in study.entries():
            seeds = study.seeds[:1] if entry.planner is not None else study.seeds
            for seed in seeds:
                root = out / "runs" / entry.name
                if entry.planner is not None:
                    run_dir = root / f"{target.name}_{seed}"
                    agent = None
                else:
                    from tubeclimb.config.agent import agent_path

                    agent = entry.agent or entry.name
                    run_dir = root / agent_path(agent).stem / f"{target.name}_{seed}"
                runs.append(
                    RunSpec(
                        entry=entry.name,
                        agent=agent,
                        planner=entry.planner,
                        task=task,
                        seed=seed,
                        timesteps=study.budgets.timesteps(entry.name, name),
                        overrides=[] if entry.planner else set_overrides(study.set, entry.set),
                        run_dir=str(run_dir),
                        runs_root=str(root),
                        cache_root=str(runs_dir()),
                        heldout=derived,
                        heldout_episodes=study.heldout.episodes,
                        eval_episodes=study.eval_episodes,
                        heldout_node_budget=study.heldout.node_budget,
                        heldout_time_budget=study.heldout.time_budget_s,
                    )
                )
    return StudyPlan(study, out, runs)


def _task_files(study: StudyConfig, folder: Path) -> list[str]:
    """Each study task as ``--env`` takes it: a name as given, a variant written into
    ``folder`` as ``<name>.yaml`` (checked like any task file)."""
    out = []
    for i, task in enumerate(study.tasks):
        if isinstance(task, str):
            out.append(task)
            continue
        data = variant_data(task, f"tasks.{i} ({task.name})")
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"{task.name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        from tubeclimb.experiments.envs import resolve_env

        try:
            resolve_env(str(path))  # the fit checks of any task file
        except ConfigError as exc:
            raise ConfigError(f"tasks.{i} ({task.name}): {exc}") from None
        out.append(str(path))
    return out


def _write_study_files(out: Path, study: StudyConfig) -> None:
    """What reproducing the study needs: the resolved YAML (command and commit: below)."""
    text = yaml.safe_dump(study.model_dump(mode="json"), sort_keys=False)
    (out / "study.yml").write_text(text, encoding="utf-8")


def write_attempt_files(out: Path) -> None:
    """The command and commit of the attempt that runs something (an attempt that finds
    every run finished leaves those of the attempt that did the work)."""
    from tubeclimb.experiments.run_dir import run_metadata

    command = " ".join(shlex.quote(p) for p in ["tubeclimb", *sys.argv[1:]])
    (out / "command.txt").write_text(command + "\n", encoding="utf-8")
    meta = run_metadata(0)
    meta.pop("seed", None)
    (out / "meta.yml").write_text(yaml.safe_dump(meta, sort_keys=False), encoding="utf-8")
