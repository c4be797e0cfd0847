"""Stage 1 of ``tubeclimb report``: a study's run folders to the summary files.

:func:`collect` reads every finished run folder of a study (``study_run.json``, the
``evaluation*.json`` files, ``evaluations.npz``, the monitor CSV) into the rows of ``runs.csv``
(one row per run and evaluated task) and ``curves.csv`` (one row per run and periodic
evaluation), plus what goes into ``study.json`` (study YAML, command, commit, wall time).
:func:`write_csv`, :func:`read_csv` and :func:`load_summary` write and read those files, so
that a report regenerates from them alone. The metric names and labels shared by the other
``report_*`` modules live here too.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterable, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from tubeclimb.config.base import ConfigError

#: Metrics of a run's evaluation (summary keys), with their label and unit for tables and axes.
METRIC_LABELS: dict[str, str] = {
    "success_rate": "success rate",
    "overall_score": "overall score",
    "stride_length_mm": "stride length (mm)",
    "steps_to_goal": "steps to goal (foot moves)",
    "stability_rate": "stability rate",
    "optimality_gap": "optimality gap (moves / optimum - 1)",
    "budget_exhausted_rate": "exact search out of budget (share of cases)",
    "invalid_action_rate": "invalid-action rate",
    "train_seconds": "training wall time (s)",
    "steps_to_95": "steps to 95 % success (env steps)",
}
#: The metrics of the held-out columns (one column per held-out task and metric).
HELDOUT_METRICS = ("success_rate", "overall_score")
#: Held-out metrics summarised too, shown in their own table: the exact search's budget.
HELDOUT_SEARCH_METRICS = ("budget_exhausted_rate", "optimality_gap")
#: The metrics drawn as learning curves (from ``evaluations.npz``).
CURVE_METRICS = ("success_rate", "overall_score", "stride_length_mm", "stability_rate")
RUN_KEYS = ("entry", "agent", "planner", "task", "seed", "eval")
SUMMARY_FILES = ("runs.csv", "curves.csv", "study.json")


def steps_to_success(
    timesteps: Sequence[float] | np.ndarray,
    success: Sequence[float] | np.ndarray,
    level: float = 0.95,
) -> float:
    """First evaluation step whose success rate reached ``level`` (NaN if none did)."""
    for step, rate in zip(timesteps, success, strict=True):
        if rate >= level:
            return float(step)
    return math.nan


def monitor_rate(path: Path) -> float | None:
    """Training env steps per second between the first and the last training episode of a
    monitor CSV (SB3's ``t``: seconds since the env was made): the steady rate, start-up
    excluded, periodic evaluations included. None with fewer than two episodes."""
    if not path.is_file():
        return None
    with path.open(encoding="utf-8") as handle:
        handle.readline()  # SB3's JSON header line
        rows = list(csv.DictReader(handle))
    if len(rows) < 2:
        return None
    t0, t1 = float(rows[0]["t"]), float(rows[-1]["t"])
    steps = sum(int(r["l"]) for r in rows[1:])
    return steps / (t1 - t0) if t1 > t0 else None


def _curve_arrays(npz: Path) -> dict[str, np.ndarray]:
    """Per-evaluation metric arrays of ``evaluations.npz`` (success from ``successes``)."""
    with np.load(npz, allow_pickle=False) as data:
        out = {"timesteps": np.asarray(data["timesteps"], dtype=float)}
        if "results" in data:
            out.setdefault("overall_score", np.asarray(data["results"]).mean(axis=-1))
        if "successes" in data:
            out["success_rate"] = np.asarray(data["successes"], dtype=float).mean(axis=-1)
        for key in data.files:
            if key in METRIC_LABELS:
                out[key] = np.asarray(data[key], dtype=float)
    return out


def collect(study_dir: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Any]]:
    """Rows of ``runs.csv`` and ``curves.csv`` and the ``study.json`` of a study folder."""
    from tubeclimb.config.base import load_yaml
    from tubeclimb.experiments.study import finished_runs

    folder = Path(study_dir)
    runs: list[dict[str, Any]] = []
    curves: list[dict[str, Any]] = []
    for run_dir in finished_runs(folder):
        marker = json.loads((run_dir / "study_run.json").read_text(encoding="utf-8"))
        base = {k: marker.get(k) for k in ("entry", "agent", "planner", "task", "seed")}
        from tubeclimb.experiments.envs import resolve_env

        base["task"] = resolve_env(str(base["task"])).name
        extra: dict[str, Any] = {}
        if not marker.get("planner"):  # a planner trains nothing: no training time, not 0 s
            extra["train_seconds"] = marker.get("train_seconds", math.nan)
        if (run_dir / "config.yml").is_file():
            config = load_yaml(run_dir / "config.yml")
            extra["timesteps"] = float(config["agent"]["total_timesteps"])
        rate = monitor_rate(run_dir / "0.monitor.csv")
        if rate is not None:
            extra["steps_per_second"] = rate
        npz = run_dir / "evaluations.npz"
        arrays = _curve_arrays(npz) if npz.is_file() else {}
        if "success_rate" in arrays:
            extra["steps_to_95"] = steps_to_success(arrays["timesteps"], arrays["success_rate"])
        for i, step in enumerate(arrays.get("timesteps", [])):
            curves.append(
                {
                    **base,
                    "timesteps": float(step),
                    **{k: float(v[i]) for k, v in arrays.items() if k != "timesteps"},
                }
            )
        for key, evaluation in marker.get("evaluations", {}).items():
            if "metrics" not in evaluation:
                continue  # a held-out task the model cannot play (recorded with its reason)
            name = "train" if key == "train_task" else _heldout_name(key, base["task"])
            row = {**base, "eval": name, **evaluation["metrics"]}
            if name == "train":
                row.update(extra)
            runs.append(row)
    study: dict[str, Any] = {}
    for name in ("study.yml", "meta.yml"):
        if (folder / name).is_file():
            study[name.split(".")[0]] = load_yaml(folder / name)
    if (folder / "command.txt").is_file():
        study["command"] = (folder / "command.txt").read_text(encoding="utf-8").strip()
    outcomes = folder / "outcomes.json"
    if outcomes.is_file() and "meta" in study:
        # Study wall time: from the study's start to its last outcome (this attempt's runs).
        started = datetime.fromisoformat(str(study["meta"]["started"]))
        ended = datetime.fromtimestamp(outcomes.stat().st_mtime, UTC)
        info = json.loads(outcomes.read_text(encoding="utf-8"))
        study["wall"] = {
            "seconds": (ended - started).total_seconds(),
            "runs": len(info.get("outcomes", [])),
            "workers": info.get("workers"),
            "backend": info.get("backend"),
            "skipped": len(info.get("skipped", [])),
            "load": info.get("load_average_1min"),
            "cpus": info.get("cpus"),
        }
    return runs, curves, study


def _heldout_name(env: str, task: str) -> str:
    """``square_patch_plug05`` -> ``plug05``; another task keeps its own name."""
    prefix = f"{task}_"
    return env[len(prefix) :] if env.startswith(prefix) else env


def write_csv(path: Path, rows: list[dict[str, Any]]) -> None:
    """Rows with the union of their keys, first-seen order."""
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys)
        writer.writeheader()
        writer.writerows(rows)


def read_csv(path: Path) -> list[dict[str, Any]]:
    """Rows with numbers as floats (seeds as ints), empty cells as NaN."""
    out = []
    with path.open(encoding="utf-8") as handle:
        for row in csv.DictReader(handle):
            parsed: dict[str, Any] = {}
            for key, value in row.items():
                if key in ("entry", "agent", "planner", "task", "eval"):
                    parsed[key] = value
                elif key == "seed":
                    parsed[key] = int(value)
                else:
                    parsed[key] = float(value) if value not in ("", None) else math.nan
            out.append(parsed)
    return out


def load_summary(source: Path) -> tuple[list[dict[str, Any]], list[dict[str, Any]], dict[str, Any]]:
    """The summary files of a study folder (collected now) or of a summary folder."""
    folder = Path(source)
    if (folder / "runs").is_dir():
        runs, curves, study = collect(folder)
        if not runs:
            raise ConfigError(f"{folder}: no finished run (no study_run.json under runs/)")
        return runs, curves, study
    data = folder / "summary" if (folder / "summary" / "runs.csv").is_file() else folder
    if not (data / "runs.csv").is_file():
        raise ConfigError(f"{folder}: neither a study folder (runs/) nor summary files (runs.csv)")
    curves = read_csv(data / "curves.csv") if (data / "curves.csv").is_file() else []
    study = (
        json.loads((data / "study.json").read_text(encoding="utf-8"))
        if (data / "study.json").is_file()
        else {}
    )
    return read_csv(data / "runs.csv"), curves, study


def _ordered(values: Iterable[str]) -> list[str]:
    out: list[str] = []
    for v in values:
        if v not in out:
            out.append(v)
    return out
