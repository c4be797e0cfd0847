"""The PNG figures of ``tubeclimb report`` (matplotlib, rliable's plots).

Learning curves with 95 % bootstrap bands (``curves_<metric>.png``), rliable's
interval-estimate plots of the mean and IQM over tasks (``intervals_<metric>.png``) and the
probability of improvement of MD3QN over every other entry (``probability_of_improvement.png``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tubeclimb.experiments.report_data import CURVE_METRICS, METRIC_LABELS, _ordered
from tubeclimb.experiments.report_stats import _rng, _score_matrix, probability_of_improvement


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
