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

The parts: :mod:`~tubeclimb.experiments.report_data` (run folders to the summary files and
back), :mod:`~tubeclimb.experiments.report_stats` (rliable's estimates),
:mod:`~tubeclimb.experiments.report_figures` (PNG figures) and
:mod:`~tubeclimb.experiments.report_markdown` (the page). This module runs them in order and
keeps every public name importable from here.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tubeclimb.experiments.report_data import (
    CURVE_METRICS,
    HELDOUT_METRICS,
    METRIC_LABELS,
    RUN_KEYS,
    SUMMARY_FILES,
    collect,
    load_summary,
    monitor_rate,
    read_csv,
    steps_to_success,
    write_csv,
)
from tubeclimb.experiments.report_figures import _figures
from tubeclimb.experiments.report_markdown import _markdown
from tubeclimb.experiments.report_stats import (
    PAPER_BASELINE,
    PAPER_CLAIM,
    PAPER_METHOD,
    Estimate,
    estimate,
    paper_rows,
    probability_of_improvement,
    relative_change,
    summarize_rows,
)

__all__ = [
    "CURVE_METRICS",
    "HELDOUT_METRICS",
    "METRIC_LABELS",
    "PAPER_BASELINE",
    "PAPER_CLAIM",
    "PAPER_METHOD",
    "RUN_KEYS",
    "SUMMARY_FILES",
    "Estimate",
    "ReportFiles",
    "build_report",
    "collect",
    "estimate",
    "load_summary",
    "main_report",
    "monitor_rate",
    "paper_rows",
    "probability_of_improvement",
    "read_csv",
    "relative_change",
    "steps_to_success",
    "summarize_rows",
    "write_csv",
]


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
    runs, curves = _in_study_order(runs, study), _in_study_order(curves, study)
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


def _in_study_order(rows: list[dict[str, Any]], study: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows with their tasks in the study YAML's order (run folders are read sorted by path)."""
    tasks = (study.get("study") or {}).get("tasks") or []
    names = [t["name"] if isinstance(t, dict) else str(t) for t in tasks]

    def rank(row: dict[str, Any]) -> int:
        task = str(row.get("task"))
        return names.index(task) if task in names else len(names)

    return sorted(rows, key=rank)


def main_report(
    source: Path, markdown: Path | None, reps: int, echo: Callable[[str], None] = print
) -> ReportFiles:
    """What ``tubeclimb report`` does, then the paths it wrote."""
    files = build_report(source, markdown, reps=reps)
    echo(f"summary: {files.summary_dir}/ (runs.csv, curves.csv, summary.csv, study.json)")
    echo(f"page: {files.markdown}; figures: {len(files.figures)} PNG")
    return files
