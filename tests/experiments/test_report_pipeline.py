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


def test_paper_direction_per_setting_names_the_settings_that_reproduce_each_sign(
    tmp_path: Path,
) -> None:
    # Two task variants: on tiny_a MD3QN beats D3QN the paper's three ways (score 3 vs 2, stride
    # 60 vs 80 mm, stability 0.6 vs 0.5) in fewer moves (4 vs 5: -20 %); on tiny_b it loses
    # all three (score 1 vs 2, stride 90 vs 80 mm, stability 0.4 vs 0.5).
    runs = []
    cases = {
        "tiny_a": {"md3qn": (3.0, 60.0, 0.6, 4.0), "d3qn": (2.0, 80.0, 0.5, 5.0)},
        "tiny_b": {"md3qn": (1.0, 90.0, 0.4, 5.0), "d3qn": (2.0, 80.0, 0.5, 5.0)},
    }
    for task, entries in cases.items():
        for entry, (score, stride, stability, steps) in entries.items():
            for seed in range(3):
                runs.append(
                    {
                        "entry": entry,
                        "agent": entry,
                        "planner": "",
                        "task": task,
                        "seed": seed,
                        "eval": "train",
                        "success_rate": 1.0,
                        "overall_score": score,
                        "stride_length_mm": stride,
                        "stability_rate": stability,
                        "steps_to_goal": steps,
                        "invalid_action_rate": 0.0,
                    }
                )
    data = tmp_path / "sweep" / "data"
    write_csv(data / "runs.csv", runs)
    # The study lists tiny_b first (the runs come a, b): the page keeps the study's order.
    tasks = [
        {"name": "tiny_b", "task": "tiny", "set": {"reward.centroid_base_weight": 1.0}},
        {"name": "tiny_a", "task": "tiny", "set": {"reward.progress_weight": 2.0}},
    ]
    study = {"study": {"name": "sweep", "tasks": tasks, "notes": ["See [other](other.md)."]}}
    (data / "study.json").write_text(json.dumps(study))
    page = tmp_path / "sweep.md"
    assert main(["report", str(data), "--markdown", str(page), "--reps", "200"]) == 0
    text = page.read_text()
    assert "See [other](other.md)." in text.splitlines()[4]  # the study's note, under the header
    assert "## Paper direction per setting" in text
    row_a = next(line for line in text.splitlines() if line.startswith("| tiny_a | `tiny` with"))
    assert "reward.progress_weight=2.0" in row_a and "| 1 / 1 | 0 / 0 | 3 of 3 |" in row_a
    assert text.index("| tiny_b | `tiny` with") < text.index("| tiny_a | `tiny` with")
    assert row_a.count("as the paper (95 % CI excludes 0)") == 3 and "| -20 % [-20, -20] |" in row_a
    row_b = next(line for line in text.splitlines() if line.startswith("| tiny_b | `tiny` with"))
    assert row_b.count("opposite (95 % CI excludes 0)") == 3 and "0 of 3" in row_b
    assert "- MD3QN shorter strides than D3QN (point estimate): tiny_a\n" in text
    assert "- all three of the paper's directions: tiny_a\n" in text


def test_planners_get_a_table_of_exhausted_search_budgets(tmp_path: Path) -> None:
    from tubeclimb.experiments.report import read_csv

    data = tmp_path / "results" / "data"
    data.mkdir(parents=True)
    _summary_files(data)
    runs = read_csv(data / "runs.csv")
    base = {"entry": "exact", "agent": "", "planner": "exact", "task": "tiny", "seed": 0}
    runs.append({**base, "eval": "train", "success_rate": 1.0, "budget_exhausted_rate": 0.0})
    # 2 of 5 held-out cases out of budget: each a failure of the exact planner
    runs.append({**base, "eval": "plug10", "success_rate": 0.6, "budget_exhausted_rate": 0.4})
    write_csv(data / "runs.csv", runs)
    study = {"study": {"name": "t", "heldout": {"node_budget": 5000, "time_budget_s": 10.0}}}
    (data / "study.json").write_text(json.dumps(study))
    page = tmp_path / "results.md"
    assert main(["report", str(data), "--markdown", str(page), "--reps", "200"]) == 0
    text = page.read_text()
    assert "exact search budget 5000 nodes / 10.0 s per case" in text
    after = text.split("exact search budget 5000 nodes")[1].split("\n\n")[1].splitlines()
    header, rows = after[0], after[2:]
    assert header == (
        "| agent | plug10 exact search out of budget (share of cases) "
        "| plug10 optimality gap (moves / optimum - 1) |"
    )
    assert len(rows) == 1 and rows[0].startswith("| exact | 0.4 [0.4, 0.4] (IQM 0.4) | n/a |")
