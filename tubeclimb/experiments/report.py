"""``tubeclimb report STUDY_DIR``: a study's run folders to a CSV, a Markdown table and figures.

Two stages, so that the published results regenerate from small committed files:

1. :func:`collect` reads every finished run folder of a study (``study_run.json``, the
   ``evaluation*.json`` files, ``evaluations.npz``) into two long tables, ``runs.csv`` (one row
   per run and evaluated task) and ``curves.csv`` (one row per run and periodic evaluation),
   plus ``study.json`` (study YAML, command, commit). These are the summary files.
2. :func:`build_report` turns the summary files into ``summary.csv``, a Markdown page and PNG
   figures. ``STUDY_DIR`` may be a study folder (stage 1 runs first) or a folder holding the
   summary files alone (``docs/results/data``): that is how ``docs/results.md`` is regenerated.

Every interval is rliable's: the mean and the interquartile mean (IQM) per agent and task with
a 95 % stratified-bootstrap confidence interval (``rliable.library.get_interval_estimates``;
the tasks are the strata of the across-task figures), the probability of improvement
(``rliable.metrics.probability_of_improvement``). Nothing here is hand-rolled statistics: a
reader can check the numbers against the rliable paper's definitions.
"""

from __future__ import annotations

import csv
import json
import math
import shlex
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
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
    "optimality_gap": "optimality gap (moves / optimum)",
    "invalid_action_rate": "invalid-action rate",
    "train_seconds": "training wall time (s)",
    "steps_to_95": "steps to 95 % success (env steps)",
}
#: The metrics of the held-out columns (one column per held-out task and metric).
HELDOUT_METRICS = ("success_rate", "overall_score")
#: The metrics drawn as learning curves (from ``evaluations.npz``).
CURVE_METRICS = ("success_rate", "overall_score", "stride_length_mm", "stability_rate")
#: The baseline and method of the paper's claim.
PAPER_METHOD, PAPER_BASELINE = "md3qn", "d3qn"
#: What the paper reports for MD3QN against D3QN (section 5): the signs to reproduce.
PAPER_CLAIM = {"overall_score_pct": 6.27, "stride_length_mm_pct": -39.04, "stability_rate": 0.5802}
RUN_KEYS = ("entry", "agent", "planner", "task", "seed", "eval")
SUMMARY_FILES = ("runs.csv", "curves.csv", "study.json")


# ----------------------------------------------------------------------------- stage 1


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
        extra: dict[str, Any] = {"train_seconds": marker.get("train_seconds", math.nan)}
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


# ----------------------------------------------------------------------------- statistics


@dataclass(frozen=True)
class Estimate:
    """Mean and IQM of some runs, each with its 95 % bootstrap interval (rliable)."""

    n: int
    mean: float
    mean_low: float
    mean_high: float
    iqm: float
    iqm_low: float
    iqm_high: float


def _rng(seed: int = 0) -> np.random.RandomState:
    """The bootstrap's generator. rliable's independent bootstrap (two groups of runs) draws
    from numpy's global generator whatever ``random_state`` says, so that one is seeded too:
    the same summary files give the same intervals."""
    _quiet_arch()
    np.random.seed(seed)
    return np.random.RandomState(seed)


def _quiet_arch() -> None:
    """arch (rliable's bootstrap) warns that ``random_state`` will go; rliable 1.2 passes it."""
    import warnings

    warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)


def estimate(scores: np.ndarray, reps: int = 2000, seed: int = 0) -> Estimate:
    """Mean and IQM of a (runs x tasks) score matrix with stratified-bootstrap 95 % CIs.

    NaN runs (a metric undefined for a run, e.g. steps to goal without a success) are left
    out; with every run NaN the estimate is NaN.
    """
    from rliable import library as rly
    from rliable import metrics

    matrix = np.asarray(scores, dtype=float)
    if matrix.ndim == 1:
        matrix = matrix[:, None]
    matrix = matrix[~np.isnan(matrix).any(axis=1)]
    if matrix.shape[0] == 0:
        return Estimate(0, *([math.nan] * 6))

    def func(x: np.ndarray) -> np.ndarray:
        return np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])

    points, intervals = rly.get_interval_estimates(
        {"x": matrix}, func, reps=reps, random_state=_rng(seed)
    )
    p, ci = points["x"], intervals["x"]
    return Estimate(
        matrix.shape[0],
        float(p[0]),
        float(ci[0, 0]),
        float(ci[1, 0]),
        float(p[1]),
        float(ci[0, 1]),
        float(ci[1, 1]),
    )


def relative_change(
    method: np.ndarray, baseline: np.ndarray, reps: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """100 (mean(method) - mean(baseline)) / |mean(baseline)| with a 95 % interval from
    rliable's independent bootstrap of the two groups of runs."""
    from rliable import library as rly

    x = np.asarray(method, dtype=float).reshape(-1, 1)
    y = np.asarray(baseline, dtype=float).reshape(-1, 1)
    x, y = x[~np.isnan(x[:, 0])], y[~np.isnan(y[:, 0])]
    if len(x) == 0 or len(y) == 0:
        return math.nan, math.nan, math.nan

    def change(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        base = float(np.mean(b))
        return np.array([100.0 * (float(np.mean(a)) - base) / abs(base) if base else math.nan])

    points, intervals = rly.get_interval_estimates(
        {"d": (x, y)}, change, reps=reps, random_state=_rng(seed)
    )
    return float(points["d"][0]), float(intervals["d"][0, 0]), float(intervals["d"][1, 0])


def _score_matrix(
    rows: list[dict[str, Any]], entry: str, tasks: Sequence[str], metric: str
) -> np.ndarray:
    """(seeds x tasks) of ``metric`` for ``entry``; the seeds every task has."""
    per_task = [
        {r["seed"]: r.get(metric, math.nan) for r in rows if r["entry"] == entry and r["task"] == t}
        for t in tasks
    ]
    seeds = sorted(set.intersection(*(set(p) for p in per_task))) if per_task else []
    return np.array([[p[s] for p in per_task] for s in seeds], dtype=float).reshape(
        len(seeds), len(tasks)
    )


# ----------------------------------------------------------------------------- stage 2


def _ordered(values: Iterable[str]) -> list[str]:
    out: list[str] = []
    for v in values:
        if v not in out:
            out.append(v)
    return out


def summarize_rows(runs: list[dict[str, Any]], reps: int) -> list[dict[str, Any]]:
    """``summary.csv``: per entry, task, evaluated task and metric, rliable's estimates."""
    out = []
    for entry in _ordered(r["entry"] for r in runs):
        for task in _ordered(r["task"] for r in runs):
            for name in _ordered(r["eval"] for r in runs):
                cell = [
                    r
                    for r in runs
                    if r["entry"] == entry and r["task"] == task and r["eval"] == name
                ]
                if not cell:
                    continue
                metrics = METRIC_LABELS if name == "train" else HELDOUT_METRICS
                for metric in metrics:
                    values = np.array([r.get(metric, math.nan) for r in cell], dtype=float)
                    if np.isnan(values).all() and metric not in ("steps_to_goal", "steps_to_95"):
                        continue  # not measured here (e.g. no optimality gap without planners)
                    est = estimate(values, reps)
                    out.append(
                        {
                            "entry": entry,
                            "task": task,
                            "eval": name,
                            "metric": metric,
                            **est.__dict__,
                        }
                    )
    return out


def _fmt(value: float, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if abs(value) >= 1000:
        return f"{value:.0f}"
    return f"{value:.{digits}g}"


def _cell(row: dict[str, Any] | None) -> str:
    if row is None or row["n"] == 0:
        return "n/a"
    return (
        f"{_fmt(row['mean'])} [{_fmt(row['mean_low'])}, {_fmt(row['mean_high'])}]"
        f" (IQM {_fmt(row['iqm'])})"
    )


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def paper_rows(runs: list[dict[str, Any]], reps: int) -> list[dict[str, Any]]:
    """MD3QN against D3QN per task the way the paper states it: score and stride change (%),
    stability rates, each with its 95 % interval, and whether the signs match the paper's."""
    train = [r for r in runs if r["eval"] == "train"]
    out = []
    for task in _ordered(r["task"] for r in train):

        def values(entry: str, metric: str, task: str = task) -> np.ndarray:
            return np.array(
                [
                    r.get(metric, math.nan)
                    for r in train
                    if r["entry"] == entry and r["task"] == task
                ],
                dtype=float,
            )

        if not len(values(PAPER_METHOD, "overall_score")) or not len(
            values(PAPER_BASELINE, "overall_score")
        ):
            continue
        score = relative_change(
            values(PAPER_METHOD, "overall_score"), values(PAPER_BASELINE, "overall_score"), reps
        )
        stride = relative_change(
            values(PAPER_METHOD, "stride_length_mm"),
            values(PAPER_BASELINE, "stride_length_mm"),
            reps,
        )
        stab_m = estimate(values(PAPER_METHOD, "stability_rate"), reps)
        stab_b = estimate(values(PAPER_BASELINE, "stability_rate"), reps)
        signs = {
            "score_higher": bool(score[0] > 0),
            "stride_shorter": bool(stride[0] < 0),
            "stability_higher": bool(stab_m.mean > stab_b.mean),
        }
        out.append(
            {
                "task": task,
                "score_pct": score,
                "stride_pct": stride,
                "stability_method": stab_m,
                "stability_baseline": stab_b,
                **signs,
            }
        )
    return out


def probability_of_improvement(
    runs: list[dict[str, Any]], metric: str, reps: int
) -> tuple[dict[str, float], dict[str, np.ndarray]]:
    """P(MD3QN > baseline) on ``metric`` over the study's tasks, for every other entry."""
    from rliable import library as rly
    from rliable import metrics

    train = [r for r in runs if r["eval"] == "train"]
    tasks = _ordered(r["task"] for r in train)
    method = _score_matrix(train, PAPER_METHOD, tasks, metric)
    pairs = {}
    for entry in _ordered(r["entry"] for r in train):
        if entry == PAPER_METHOD:
            continue
        other = _score_matrix(train, entry, tasks, metric)
        if len(method) and len(other) and not (np.isnan(method).any() or np.isnan(other).any()):
            pairs[f"{PAPER_METHOD},{entry}"] = (method, other)
    if not pairs:
        return {}, {}

    def func(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return np.array([metrics.probability_of_improvement(x, y)])

    points, intervals = rly.get_interval_estimates(pairs, func, reps=reps, random_state=_rng())
    return {k: float(v[0]) for k, v in points.items()}, intervals


# ----------------------------------------------------------------------------- figures


def _figures(
    runs: list[dict[str, Any]],
    curves: list[dict[str, Any]],
    out: Path,
    reps: int,
) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import metrics, plot_utils

    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    train = [r for r in runs if r["eval"] == "train"]
    tasks = _ordered(r["task"] for r in train)
    entries = _ordered(r["entry"] for r in train)

    # Learning curves: mean over seeds with its 95 % bootstrap band, per task and metric.
    learned = _ordered(c["entry"] for c in curves)
    for metric in CURVE_METRICS:
        if not any(metric in c for c in curves):
            continue
        fig, axes = plt.subplots(1, len(tasks), figsize=(4.2 * len(tasks), 3.4), squeeze=False)
        for ax, task in zip(axes[0], tasks, strict=True):
            for entry in learned:
                steps, matrix = _curve_matrix(curves, entry, task, metric)
                if matrix is None:
                    continue

                def per_step(x: np.ndarray) -> np.ndarray:
                    return np.array(
                        [metrics.aggregate_mean(x[:, :, i]) for i in range(x.shape[-1])]
                    )

                points, intervals = rly.get_interval_estimates(
                    {entry: matrix[:, None, :]},
                    per_step,
                    reps=max(reps // 4, 200),
                    random_state=_rng(),
                )
                line = ax.plot(steps, points[entry], label=entry)[0]
                ax.fill_between(
                    steps,
                    intervals[entry][0],
                    intervals[entry][1],
                    color=line.get_color(),
                    alpha=0.2,
                )
            ax.set_title(task)
            ax.set_xlabel("training steps (foot moves)")
            ax.set_ylabel(METRIC_LABELS[metric])
        axes[0][-1].legend(fontsize="small")
        fig.tight_layout()
        written.append(_save(fig, out / f"curves_{metric}.png"))

    # rliable's interval-estimate plot: mean and IQM over tasks (stratified bootstrap).
    for metric in ("success_rate", "overall_score", "stride_length_mm"):
        score_dict = {
            e: m
            for e in entries
            if len(m := _score_matrix(train, e, tasks, metric)) and not np.isnan(m).any()
        }
        if not score_dict:
            continue

        def agg(x: np.ndarray) -> np.ndarray:
            return np.array([metrics.aggregate_mean(x), metrics.aggregate_iqm(x)])

        points, intervals = rly.get_interval_estimates(
            score_dict, agg, reps=reps, random_state=_rng()
        )
        fig, _ = plot_utils.plot_interval_estimates(
            points,
            intervals,
            metric_names=["Mean", "IQM"],
            algorithms=list(score_dict),
            xlabel=METRIC_LABELS[metric],
            subfigure_width=3.6,
            row_height=0.45,
            xlabel_y_coordinate=-0.1 - 0.9 / len(score_dict),
        )
        written.append(_save(fig, out / f"intervals_{metric}.png"))

    # Probability of improvement of MD3QN over each other entry (overall score).
    points, intervals = probability_of_improvement(runs, "overall_score", reps)
    if points:
        ax = plot_utils.plot_probability_of_improvement(
            points,
            intervals,
            figsize=(5, 0.5 + 0.45 * len(points)),
            xlabel="P(MD3QN > baseline), overall score",
        )
        written.append(_save(ax.figure, out / "probability_of_improvement.png"))
    return written


def _curve_matrix(
    curves: list[dict[str, Any]], entry: str, task: str, metric: str
) -> tuple[np.ndarray, np.ndarray | None]:
    """(seeds x evaluations) of ``metric``, cut to the evaluations every seed has."""
    by_seed: dict[int, list[tuple[float, float]]] = {}
    for c in curves:
        if c["entry"] == entry and c["task"] == task and metric in c:
            by_seed.setdefault(c["seed"], []).append((c["timesteps"], c[metric]))
    if not by_seed:
        return np.array([]), None
    length = min(len(v) for v in by_seed.values())
    series = [sorted(v)[:length] for v in by_seed.values()]
    steps = np.array([s for s, _ in series[0]])
    matrix = np.array([[v for _, v in s] for s in series], dtype=float)
    if np.isnan(matrix).any() or length == 0:
        return steps, None
    return steps, matrix


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path


# ----------------------------------------------------------------------------- the page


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


@dataclass(frozen=True)
class ReportFiles:
    """What ``tubeclimb report`` wrote."""

    summary_dir: Path
    markdown: Path
    figures: list[Path]


def build_report(
    source: Path, markdown: Path | None = None, figures_dir: Path | None = None, reps: int = 2000
) -> ReportFiles:
    """Summary files, ``summary.csv``, the Markdown page and the figures (see module doc).

    Default outputs: ``<source>/summary/`` (a study folder) or ``source`` itself, the page
    ``report.md`` and the figures under ``figures/`` beside the summary files.
    """
    runs, curves, study = load_summary(Path(source))
    is_study = (Path(source) / "runs").is_dir()
    summary_dir = Path(source) / "summary" if is_study else Path(source)
    if is_study or markdown is not None:
        # Keep the summary files beside the page, so the page regenerates from them alone.
        data_dir = summary_dir if markdown is None else markdown.with_suffix("") / "data"
        if data_dir.resolve() != Path(source).resolve():
            write_csv(data_dir / "runs.csv", runs)
            write_csv(data_dir / "curves.csv", curves)
            (data_dir / "study.json").write_text(
                json.dumps(study, indent=2, default=str), encoding="utf-8"
            )
        summary_dir = data_dir
    page = markdown if markdown is not None else summary_dir / "report.md"
    fig_dir = figures_dir if figures_dir is not None else page.with_suffix("")
    if markdown is None:
        fig_dir = summary_dir / "figures"
    rows = summarize_rows(runs, reps)
    write_csv(summary_dir / "summary.csv", rows)
    figures = _figures(runs, curves, fig_dir, reps)
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text(_markdown(runs, rows, study, figures, page, reps), encoding="utf-8")
    return ReportFiles(summary_dir, page, figures)


def _markdown(
    runs: list[dict[str, Any]],
    rows: list[dict[str, Any]],
    study: dict[str, Any],
    figures: list[Path],
    page: Path,
    reps: int,
) -> str:
    command = " ".join(shlex.quote(p) for p in ["tubeclimb", *sys.argv[1:]])
    meta = study.get("meta", {})
    cfg = study.get("study", {})
    lines = [
        "# Results",
        "",
        "Generated by `tubeclimb report`; do not edit by hand (edit the study and rerun).",
        "",
        f"- report command: `{command}`",
        f"- study: `{cfg.get('name', '?')}` ({cfg.get('description', '')}), run by "
        f"`{study.get('command', '?')}`",
        f"- study commit: `{meta.get('git_commit', '?')}`"
        f"{' (with uncommitted changes)' if meta.get('git_dirty') else ''}, "
        f"started {meta.get('started', '?')}",
        f"- report generated: {datetime.now(UTC).isoformat(timespec='seconds')}",
        f"- statistics: rliable {_rliable_version()}, mean and interquartile mean (IQM) over "
        f"seeds with 95 % percentile bootstrap intervals ({reps} resamples, tasks as strata)",
        "",
        "Cells: mean [95 % CI] (IQM). Units: mm; steps are foot moves. `n/a`: undefined "
        "(e.g. steps to goal without a success).",
        "",
    ]
    index = {(r["entry"], r["task"], r["eval"], r["metric"]): r for r in rows}
    entries = _ordered(r["entry"] for r in runs)
    tasks = _ordered(r["task"] for r in runs)
    seeds: dict[tuple[Any, Any], set[Any]] = {(r["entry"], r["task"]): set() for r in runs}
    for r in runs:
        seeds[(r["entry"], r["task"])].add(r["seed"])
    metrics = [
        m for m in METRIC_LABELS if any((e, t, "train", m) in index for e in entries for t in tasks)
    ]
    for task in tasks:
        lines += [f"## {task}", "", "Final model on the task's fixed evaluation cases.", ""]
        table = [
            [e, str(len(seeds.get((e, task), ())))]
            + [_cell(index.get((e, task, "train", m))) for m in metrics]
            for e in entries
            if (e, task) in seeds
        ]
        lines += _table(["agent", "seeds", *[METRIC_LABELS[m] for m in metrics]], table)
        lines.append("")
        held = [n for n in _ordered(r["eval"] for r in runs if r["task"] == task) if n != "train"]
        if held:
            lines += ["Held-out cases (final model; success rate, then overall score):", ""]
            header = ["agent"] + [f"{n} {METRIC_LABELS[m]}" for m in HELDOUT_METRICS for n in held]
            table = [
                [e] + [_cell(index.get((e, task, n, m))) for m in HELDOUT_METRICS for n in held]
                for e in entries
                if (e, task) in seeds
            ]
            lines += _table(header, table) + [""]
    paper = paper_rows(runs, reps)
    if paper:
        lines += [
            "## MD3QN against D3QN, as the paper states it",
            "",
            f"Paper: overall score {PAPER_CLAIM['overall_score_pct']:+.2f} %, stride "
            f"length {PAPER_CLAIM['stride_length_mm_pct']:+.2f} %, stability rate "
            f"{PAPER_CLAIM['stability_rate']:.4f}. Changes: 100 (MD3QN - D3QN) / |D3QN| "
            "of the means over seeds, 95 % CI from rliable's independent bootstrap.",
            "",
        ]
        table = []
        for p in paper:
            s, d = p["score_pct"], p["stride_pct"]
            table.append(
                [
                    p["task"],
                    f"{_fmt(s[0])} % [{_fmt(s[1])}, {_fmt(s[2])}]",
                    f"{_fmt(d[0])} % [{_fmt(d[1])}, {_fmt(d[2])}]",
                    _cell(p["stability_method"].__dict__),
                    _cell(p["stability_baseline"].__dict__),
                    ", ".join(
                        k.replace("_", " ") + (" yes" if p[k] else " no")
                        for k in ("score_higher", "stride_shorter", "stability_higher")
                    ),
                ]
            )
        lines += _table(
            [
                "task",
                "overall score change",
                "stride length change",
                "stability rate MD3QN",
                "stability rate D3QN",
                "paper's signs reproduced",
            ],
            table,
        ) + [""]
    lines += _runtime(runs, study)
    if figures:
        lines += ["## Figures", ""]
        for fig in figures:
            rel = (
                fig.resolve().relative_to(page.parent.resolve())
                if fig.resolve().is_relative_to(page.parent.resolve())
                else fig
            )
            lines += [f"![{fig.stem}]({rel.as_posix()})", ""]
    return "\n".join(lines)


def _runtime(runs: list[dict[str, Any]], study: dict[str, Any]) -> list[str]:
    """Measured throughput of this study and what it implies for ``studies/full.yaml``."""
    from tubeclimb.config.base import PROJECT_ROOT

    train = [
        r
        for r in runs
        if r["eval"] == "train" and not math.isnan(float(r.get("timesteps", math.nan) or math.nan))
    ]
    wall = study.get("wall")
    if not train:
        return []
    steps = sum(float(r["timesteps"]) for r in train)
    seconds = sum(float(r["train_seconds"]) for r in train)
    rates = [
        float(r["steps_per_second"])
        for r in train
        if not math.isnan(float(r.get("steps_per_second", math.nan)))
    ]
    rate = float(np.median(rates)) if rates else math.nan
    overhead = max(seconds / len(train) - steps / len(train) / rate, 0.0) if rates else 0.0
    lines = [
        "## Run time",
        "",
        f"- training: {len(train)} runs, {steps:.0f} env steps in {seconds:.0f} s of worker "
        f"time; steady rate (monitor CSV, median over runs) {rate:.1f} env steps/s per "
        f"worker with periodic evaluations, plus about {overhead:.0f} s of start-up per run",
    ]
    per_run = math.nan
    if wall and wall.get("runs"):
        per_hour = wall["runs"] * 3600.0 / wall["seconds"]
        per_run = wall["seconds"] * (wall.get("workers") or 1) / wall["runs"]
        lines.append(
            f"- the last `tubeclimb ablate` of this study ran {wall['runs']} runs "
            f"({wall['skipped']} already finished) in {wall['seconds'] / 60:.1f} min with "
            f"{wall['workers']} {wall['backend']} worker(s): {per_hour:.1f} runs/hour "
            "(training and held-out evaluations)"
        )
        if wall.get("load"):
            lines.append(
                f"- 1-minute load average at its start and end: {wall['load'][0]:.1f}, "
                f"{wall['load'][1]:.1f} on {wall.get('cpus')} CPUs (a shared machine)"
            )
    full = PROJECT_ROOT / "studies" / "full.yaml"
    if full.is_file() and not math.isnan(rate):
        from tubeclimb.config.base import load_yaml

        cfg = load_yaml(full)
        n_learned = sum(1 for a in cfg["agents"] if not (isinstance(a, dict) and "planner" in a))
        n_runs = n_learned * len(cfg["tasks"]) * len(cfg["seeds"])
        budget = float((cfg.get("budgets") or {}).get("default") or 80000)
        hours = n_runs * (budget / rate + overhead) / 3600.0
        lines += [
            f"- studies/full.yaml: {n_runs} learned runs x {budget:.0f} steps = "
            f"{n_runs * budget / 1e6:.1f} M env steps: about {hours:.0f} worker-hours at the "
            f"rate above (held-out evaluations extra; planners not counted)",
            f"- on this machine (2 workers): about {hours / 2:.0f} h; on a Ray cluster of N "
            f"nodes with c CPUs each (`--backend ray --address ADDR`): about "
            f"{hours:.0f} / (N c) h, e.g. {hours / 16:.1f} h on 4 nodes x 4 CPUs, as long as "
            f"N c <= {n_runs} (one run per CPU)",
        ]
        if not math.isnan(per_run):
            lines.append(
                f"- a run of this study took {per_run:.0f} s of worker time; the "
                "worker-hours above assume the per-step rate holds for 80 000-step runs"
            )
    return lines + [""]


def _rliable_version() -> str:
    from importlib.metadata import version

    return version("rliable")


def main_report(
    source: Path, markdown: Path | None, reps: int, echo: Callable[[str], None] = print
) -> ReportFiles:
    """What ``tubeclimb report`` does, then the paths it wrote."""
    files = build_report(source, markdown, reps=reps)
    echo(f"summary: {files.summary_dir}/ (runs.csv, curves.csv, summary.csv, study.json)")
    echo(f"page: {files.markdown}; figures: {len(files.figures)} PNG")
    return files
