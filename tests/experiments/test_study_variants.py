"""Study task variants (``tasks: [{name, task, set}]``) and the held-out search budget."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from study_helpers import EXACT, write_study

from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.study import MARKER, load_study, plan_study, run_study

P2 = {"name": "tiny_p2", "task": "tiny", "set": {"reward.progress_weight": 2.0}}


def test_a_task_variant_is_written_checked_and_named(root: Path, tmp_path: Path) -> None:
    study = write_study(
        tmp_path, seeds=[0], timesteps=60, tasks=["tiny", P2], budgets={"tasks": {"tiny_p2": 40}}
    )
    plan = plan_study(study, tmp_path / "study")
    from tubeclimb.config.task import load_task
    from tubeclimb.experiments.envs import resolve_env

    variant, _ = load_task(tmp_path / "study" / "tasks" / "tiny_p2.yaml")
    assert variant.name == "tiny_p2"
    assert variant.reward.progress_weight == 2.0
    # The other reward keys are tiny's (envs/tasks/tiny.yaml: 0.05 and 0.05).
    assert variant.reward.centroid_base_weight == 0.05
    assert variant.reward.centroid_line_weight == 0.05
    assert [r.label for r in plan.runs] == ["md3qn/tiny_0", "md3qn/tiny_p2_0"]
    assert [r.timesteps for r in plan.runs] == [None, 40]  # budgets.tasks by the variant's name
    assert resolve_env(plan.runs[1].task).name == "tiny_p2"
    assert Path(plan.runs[1].run_dir).name == "tiny_p2_0"


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({"set": {"reward.progres_weight": 2.0}}, "reward.progres_weight: unknown key"),
        ({"set": {"reward.progress_weight": -1.0}}, "reward.progress_weight:"),
        ({"set": {"reward.progress_weight.x": 1}}, "reward.progress_weight is not a mapping"),
        ({"task": "nosuchtask"}, "task: --env nosuchtask"),
        ({"name": "tiny"}, "tasks.1: 'tiny' given twice"),
    ],
)
def test_a_bad_task_variant_is_a_one_line_error(
    tmp_path: Path, change: dict[str, object], expected: str
) -> None:
    study = write_study(tmp_path, seeds=[0], timesteps=60, tasks=["tiny", {**P2, **change}])
    with pytest.raises(ConfigError) as info:
        load_study(study)
    message = str(info.value)
    assert "\n" not in message and str(study) in message, message
    assert expected in message, message


def test_the_heldout_search_budget_reaches_the_planner(root: Path, tmp_path: Path) -> None:
    # The exact planner solves tiny's cases under the default budget; with one expanded node
    # per held-out case every search runs out: those cases fail as budget_exhausted.
    study = write_study(
        tmp_path,
        seeds=[0],
        timesteps=60,
        heldout={"eval_seeds": [5], "episodes": 2, "node_budget": 1, "time_budget_s": 5.0},
        agents=[EXACT],
    )
    out = tmp_path / "study"
    result = run_study(study, out, progress=False)
    assert [o.status for o in result.outcomes] == ["done"], result.outcomes
    run = out / "runs" / "exact" / "tiny_0"
    evaluations = json.loads((run / MARKER).read_text())["evaluations"]
    train = evaluations["train_task"]["metrics"]
    assert train["success_rate"] == 1.0 and train["budget_exhausted_rate"] == 0.0
    held = evaluations["tiny_evalseed5"]["metrics"]
    assert held["success_rate"] == 0.0 and held["budget_exhausted_rate"] == 1.0
    # The per-case rows: evaluate_planner's files under $TUBECLIMB_RUNS/planners/.
    with (root / "planners" / "exact" / "tiny_evalseed5" / "evaluation.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [r["termination_reason"] for r in rows] == ["budget_exhausted"] * 2
