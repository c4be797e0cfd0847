"""``tubeclimb report`` from summary files alone: CSV, Markdown page and PNG figures."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from tubeclimb.cli import main
from tubeclimb.experiments.report import write_csv


def _summary_files(folder: Path) -> None:
    runs, curves = [], []
    for seed in range(3):
        for entry, score, stride in (("md3qn", 2.0 + seed, 60.0), ("d3qn", 1.0 + seed, 80.0)):
            base = {"entry": entry, "agent": entry, "planner": "", "task": "tiny", "seed": seed}
            runs.append(
                {
                    **base,
                    "eval": "train",
                    "success_rate": 1.0,
                    "overall_score": score,
                    "stride_length_mm": stride,
                    "stability_rate": 0.5,
                    "steps_to_goal": 4.0,
                    "invalid_action_rate": 0.0,
                    "train_seconds": 10.0,
                    "timesteps": 100.0,
                    "steps_per_second": 20.0,
                    "steps_to_95": 50.0,
                }
            )
            runs.append({**base, "eval": "plug10", "success_rate": 0.5, "overall_score": score})
            for step in (50.0, 100.0):
                curves.append(
                    {
                        **base,
                        "timesteps": step,
                        "success_rate": step / 100.0,
                        "overall_score": score * step / 100.0,
                    }
                )
    write_csv(folder / "runs.csv", runs)
    write_csv(folder / "curves.csv", curves)
    (folder / "study.json").write_text(json.dumps({"study": {"name": "t"}}))


def test_report_regenerates_page_and_figures_from_summary_files(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    data = tmp_path / "results" / "data"
    data.mkdir(parents=True)
    _summary_files(data)
    page = tmp_path / "results.md"
    assert main(["report", str(data), "--markdown", str(page), "--reps", "200"]) == 0
    text = page.read_text()
    # mean of 2, 3, 4 = 3 with its bootstrap interval inside [2, 4]
    assert "| md3qn | 3 | 1 [1, 1] (IQM 1) | 3 [" in text
    # MD3QN against D3QN: score 100 (3 - 2) / 2 = +50 %, stride 100 (60 - 80) / 80 = -25 %
    assert "| tiny | 50 % [" in text and "-25 % [-25, -25]" in text
    assert "score higher yes, stride shorter yes, stability higher no" in text
    assert "plug10 success rate" in text and "## Run time" in text
    figures = sorted(p.name for p in (tmp_path / "results").glob("*.png"))
    assert "probability_of_improvement.png" in figures
    assert "curves_success_rate.png" in figures and "intervals_overall_score.png" in figures
    with (data / "summary.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    cell = next(
        r
        for r in rows
        if r["entry"] == "d3qn" and r["metric"] == "overall_score" and r["eval"] == "train"
    )
    assert float(cell["mean"]) == pytest.approx(2.0) and int(cell["n"]) == 3


def test_report_of_a_folder_without_runs_is_a_one_line_error(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(tmp_path) in err
