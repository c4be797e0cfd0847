"""One run of a study, as a worker process or a Ray worker executes it.

Why a marker file: a run is *finished* only when its folder holds ``final_model.zip`` and
``study_run.json`` (:data:`MARKER`, written last, after every evaluation). :func:`run_state`
reads the folder, so restarting a study skips finished runs, resumes a folder that has a
checkpoint but no final model (the existing exact resume), evaluates a folder whose training
finished but whose evaluations did not, and starts again a folder that holds neither (killed
before its first checkpoint). :func:`execute_run` is what the backends call: a module-level
function of plain data, so that it pickles to a process or a Ray worker.
"""

from __future__ import annotations

import json
import os
import time
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from tubeclimb.experiments.study_config import evaluate_planner
from tubeclimb.experiments.study_heldout import episodes_for, evaluate_all
from tubeclimb.experiments.study_plan import RunSpec

#: Written last into a run folder: the run is finished (training and every evaluation).
MARKER = "study_run.json"


@dataclass
class RunOutcome:
    """What a worker reports back (the run folder holds the details)."""

    label: str
    status: str  # "done", "failed" or "interrupted" (Ctrl-C / SIGTERM, checkpoint saved)
    action: str = ""  # "train", "resume", "evaluate" (training already finished), "plan"
    seconds: float = 0.0
    error: str = ""


def run_state(run_dir: Path) -> str:
    """``finished``, ``evaluate`` (trained, not evaluated), ``resume``, ``restart`` or ``new``."""
    if (run_dir / MARKER).is_file():
        return "finished"
    if (run_dir / "final_model.zip").is_file():
        return "evaluate"
    if (run_dir / "checkpoints" / "manifest.json").is_file():
        return "resume"
    if run_dir.exists() and any(run_dir.iterdir()):
        return "restart"
    return "new"


def execute_run(spec: RunSpec) -> RunOutcome:
    """Train (or resume), then evaluate one run; never raises (the error goes in the outcome).

    Runs in a worker process or a Ray worker: one torch thread, the study's cache root.
    """
    os.environ["TUBECLIMB_RUNS"] = spec.cache_root
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    start = time.perf_counter()
    from tubeclimb.experiments.train import TrainingInterrupted

    try:
        import torch as th

        th.set_num_threads(1)
        action = _execute(spec)
        return RunOutcome(spec.label, "done", action, time.perf_counter() - start)
    except TrainingInterrupted as exc:  # the checkpoint is saved; the study stops here
        return RunOutcome(spec.label, "interrupted", "", time.perf_counter() - start, str(exc))
    except Exception as exc:  # a worker reports; the study goes on with the other runs
        text = " ".join(str(exc).split()) or type(exc).__name__
        log = Path(spec.run_dir)
        if log.is_dir():
            (log / "study_error.log").write_text(traceback.format_exc(), encoding="utf-8")
        return RunOutcome(spec.label, "failed", "", time.perf_counter() - start, text)


def _execute(spec: RunSpec) -> str:
    run_dir = Path(spec.run_dir)
    state = run_state(run_dir)
    if state == "finished":
        return "skip"
    if spec.planner is not None:
        return _execute_planner(spec, run_dir)
    train_seconds = 0.0
    action = {"new": "train", "restart": "train", "resume": "resume", "evaluate": "evaluate"}[state]
    if state != "evaluate":
        train_seconds = _train(spec, resume=state == "resume", overwrite=state == "restart")
    else:
        train_seconds = _previous_train_seconds(run_dir)
    evaluations = evaluate_all(spec, run_dir)
    marker = {
        **asdict(spec),
        "action": action,
        "train_seconds": train_seconds,
        "evaluations": evaluations,
        "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    write_json(run_dir / MARKER, marker)
    return action


TIME_FILE = "study_train_seconds.json"


def _train(spec: RunSpec, resume: bool, overwrite: bool) -> float:
    """Ordinary ``train``; its wall time is added to the run's total (resumed runs too)."""
    from tubeclimb.experiments.train import train

    run_dir = Path(spec.run_dir)
    before = _previous_train_seconds(run_dir) if resume else 0.0
    start = time.perf_counter()
    if resume:  # the study's budget, so that a raised budget also applies to resumed runs
        train(agent="", env="", resume=run_dir, timesteps=spec.timesteps, progress_bar=False)
    else:
        assert spec.agent is not None
        train(
            agent=spec.agent,
            env=spec.task,
            seed=spec.seed,
            timesteps=spec.timesteps,
            overrides=spec.overrides,
            overwrite=overwrite,
            progress_bar=False,
            runs_root=Path(spec.runs_root),
        )
    total = before + time.perf_counter() - start
    write_json(run_dir / TIME_FILE, {"train_seconds": total})
    return total


def _previous_train_seconds(run_dir: Path) -> float:
    file = run_dir / TIME_FILE
    if not file.is_file():
        return 0.0
    return float(json.loads(file.read_text(encoding="utf-8"))["train_seconds"])


def _execute_planner(spec: RunSpec, run_dir: Path) -> str:
    """A planner entry: its evaluation on the training task and the held-out tasks."""
    from tubeclimb.experiments.metrics import METRICS

    run_dir.mkdir(parents=True, exist_ok=True)
    assert spec.planner is not None
    evaluations: dict[str, Any] = {}
    for key, task, count in [("train_task", spec.task, spec.eval_episodes)] + [
        (Path(t).stem, t, episodes_for(t, spec.heldout_episodes)) for t in spec.heldout
    ]:
        # Held-out cases take the study's search budget (None: the defaults); so does every
        # learned run's optimality gap on them (study_heldout.evaluate_all), one cache entry.
        nodes, seconds = (
            (None, None)
            if key == "train_task"
            else (spec.heldout_node_budget, spec.heldout_time_budget)
        )
        result = evaluate_planner(spec.planner, task, count, nodes, seconds)
        summary = {"env": result.env_name, "metrics": result.summary}
        evaluations[key if key == "train_task" else result.env_name] = summary
        stem = "evaluation" if key == "train_task" else f"evaluation_{result.env_name}"
        write_json(
            run_dir / f"{stem}.json", {**summary, "planner": spec.planner, "definitions": METRICS}
        )
    write_json(
        run_dir / MARKER,
        {**asdict(spec), "action": "plan", "train_seconds": 0.0, "evaluations": evaluations},
    )
    return "plan"


def write_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str), encoding="utf-8")
    os.replace(tmp, path)
