"""``tubeclimb ablate STUDY.yaml``: many agents x tasks x seeds, each an ordinary run folder.

A study (``studies/*.yaml``, schema :class:`StudyConfig`) lists agents (agent YAML names, an
agent with ``--set``-style overrides under a new name, or a search planner), tasks, seeds,
budgets and the held-out evaluations. :func:`plan_study` expands it into :class:`RunSpec`
items; :func:`run_study` executes them in worker processes (``ProcessPoolExecutor``, one torch
thread each) or as Ray tasks (``backend="ray"``), RL-Zoo style: each learned run goes through
the ordinary :func:`tubeclimb.experiments.train.train` into
``<study>/runs/<entry>/<agent>/<task>_<seed>/``, so ``tubeclimb evaluate`` and ``--resume``
work on it as on any other run.

Restarting a study runs only what is not finished: a run is finished when its folder holds
``final_model.zip`` and ``study_run.json`` (:data:`MARKER`, written last, after every
evaluation); the other states (resume, evaluate, start again) are explained in
:mod:`tubeclimb.experiments.study_run`.

Held-out evaluation: the final model is also played on derived tasks (another evaluation
seed, random plugging, other tasks) written into ``<study>/tasks/``; why and how:
:mod:`tubeclimb.experiments.study_heldout`.

Planners (``{name: exact, planner: exact}``) go through
:func:`tubeclimb.experiments.evaluate.evaluate_planner` (an unknown planner name stops the study
before it runs anything).

The parts, each in its module (every public name is importable from this one too):

- :mod:`~tubeclimb.experiments.study_config`: the study YAML schema, loading and checks;
- :mod:`~tubeclimb.experiments.study_plan`: the study expanded into runs, the study folder;
- :mod:`~tubeclimb.experiments.study_heldout`: derived held-out tasks and the evaluations;
- :mod:`~tubeclimb.experiments.study_run`: one run (train or resume, evaluate, marker);
- :mod:`~tubeclimb.experiments.study_backends`: the local process pool and Ray;
- this module: :func:`run_study` (plan, run what is left, ``outcomes.json``) and progress.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Literal

from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.study_backends import Runner, run_local, run_ray
from tubeclimb.experiments.study_config import (
    PLANNERS,
    STUDIES_DIR,
    AgentEntry,
    Budgets,
    HeldOutConfig,
    StudyConfig,
    evaluate_planner,
    load_study,
    planner_support,
)
from tubeclimb.experiments.study_heldout import derive_heldout_tasks
from tubeclimb.experiments.study_plan import (
    RunSpec,
    StudyPlan,
    default_folder,
    plan_study,
    write_attempt_files,
)
from tubeclimb.experiments.study_run import (
    MARKER,
    TIME_FILE,
    RunOutcome,
    execute_run,
    run_state,
    write_json,
)

__all__ = [
    "MARKER",
    "PLANNERS",
    "STUDIES_DIR",
    "TIME_FILE",
    "AgentEntry",
    "Budgets",
    "HeldOutConfig",
    "Progress",
    "RunOutcome",
    "RunSpec",
    "Runner",
    "StudyConfig",
    "StudyPlan",
    "StudyResult",
    "default_folder",
    "derive_heldout_tasks",
    "evaluate_planner",
    "execute_run",
    "finished_runs",
    "load_study",
    "plan_study",
    "planner_support",
    "run_local",
    "run_ray",
    "run_state",
    "run_study",
]


class Progress:
    """n of N runs and the ones running now, on stderr (tqdm)."""

    def __init__(self, total: int, skipped: int, enabled: bool = True) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            initial=skipped,
            unit="run",
            disable=not enabled,
            file=sys.stderr,
            dynamic_ncols=True,
        )
        self.current: list[str] = []

    def __call__(self, event: str, spec: RunSpec, outcome: RunOutcome | None = None) -> None:
        if event == "start":
            self.current.append(spec.label)
        else:
            self.current.remove(spec.label)
            self.bar.update(1)
            if outcome is not None and outcome.status == "failed":
                self.bar.write(f"failed: {spec.label}: {outcome.error}")
        self.bar.set_postfix_str(", ".join(self.current) or "-")

    def close(self) -> None:
        self.bar.close()


@dataclass
class StudyResult:
    """The study folder and what happened to each run."""

    folder: Path
    outcomes: list[RunOutcome]
    skipped: list[str]

    @property
    def failed(self) -> list[RunOutcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    @property
    def interrupted(self) -> bool:
        return any(o.status == "interrupted" for o in self.outcomes)


def run_study(
    path: str | Path,
    folder: Path | None = None,
    workers: int = 1,
    backend: Literal["local", "ray"] = "local",
    address: str | None = None,
    progress: bool = True,
    runner: Runner = execute_run,
) -> StudyResult:
    """Plan the study and run what is not finished (see the module docstring)."""
    if workers < 1:
        raise ConfigError(f"--workers {workers}: must be at least 1")
    plan = plan_study(path, folder)
    todo = [s for s in plan.runs if run_state(Path(s.run_dir)) != "finished"]
    skipped = [s.label for s in plan.runs if s not in todo]
    bar = Progress(len(plan.runs), len(skipped), progress)
    load_start = os.getloadavg()[0]  # the machine is shared: timings mean little without it
    if todo:
        write_attempt_files(plan.folder)
    try:
        if backend == "ray":
            outcomes = run_ray(todo, workers, address, bar, runner)
        elif backend == "local":
            outcomes = run_local(todo, workers, bar, runner)
        else:
            raise ConfigError(f"--backend {backend}: must be local or ray")
    finally:
        bar.close()
    if not todo:
        return StudyResult(plan.folder, outcomes, skipped)
    write_json(
        plan.folder / "outcomes.json",
        {
            "backend": backend,
            "workers": workers,
            "skipped": skipped,
            "outcomes": [asdict(o) for o in outcomes],
            "load_average_1min": [load_start, os.getloadavg()[0]],
            "cpus": os.cpu_count(),
        },
    )
    return StudyResult(plan.folder, outcomes, skipped)


def finished_runs(folder: Path) -> Iterable[Path]:
    """Run folders of a study that hold the completed marker."""
    return sorted(p.parent for p in (Path(folder) / "runs").rglob(MARKER))
