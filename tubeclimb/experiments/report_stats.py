"""The statistics of ``tubeclimb report``, all of them rliable's.

The mean and the interquartile mean (IQM) of some runs with 95 % stratified-bootstrap
intervals (:func:`estimate`, :func:`summarize_rows` for ``summary.csv``), the relative change
of MD3QN against D3QN the way the paper states it (:func:`relative_change`,
:func:`paper_rows`) and the probability of improvement (:func:`probability_of_improvement`).
The bootstrap is seeded: the same summary files give the same intervals.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from tubeclimb.experiments.report_data import (
    HELDOUT_METRICS,
    HELDOUT_SEARCH_METRICS,
    METRIC_LABELS,
    _ordered,
)

#: The baseline and method of the paper's claim.
PAPER_METHOD, PAPER_BASELINE = "md3qn", "d3qn"
#: What the paper reports for MD3QN against D3QN (section 5): the signs to reproduce.
PAPER_CLAIM = {"overall_score_pct": 6.27, "stride_length_mm_pct": -39.04, "stability_rate": 0.5802}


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
                metrics = (
                    tuple(METRIC_LABELS)
                    if name == "train"
                    else HELDOUT_METRICS + HELDOUT_SEARCH_METRICS
                )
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


def paper_rows(runs: list[dict[str, Any]], reps: int) -> list[dict[str, Any]]:
    """MD3QN against D3QN per task the way the paper states it: score and stride change (%),
    stability rates, each with its 95 % interval, and whether the signs match the paper's;
    also the changes (%) of the stability rate and of the steps to goal (the cost)."""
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
        steps = relative_change(
            values(PAPER_METHOD, "steps_to_goal"), values(PAPER_BASELINE, "steps_to_goal"), reps
        )
        stability = relative_change(
            values(PAPER_METHOD, "stability_rate"), values(PAPER_BASELINE, "stability_rate"), reps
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
                "steps_pct": steps,
                "stability_pct": stability,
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
