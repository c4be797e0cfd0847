"""The study engine: finished runs are skipped, interrupted runs resumed, bad input refused."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml
from study_helpers import EXACT, TrainSpy, write_study

import tubeclimb.experiments.train as train_module
from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.study import (
    MARKER,
    RunOutcome,
    RunSpec,
    load_study,
    plan_study,
    run_state,
    run_study,
)


@pytest.fixture
def spy(monkeypatch: pytest.MonkeyPatch) -> TrainSpy:
    counter = TrainSpy(train_module.train)
    monkeypatch.setattr(train_module, "train", counter)
    return counter


def test_restarting_a_finished_study_runs_nothing(
    root: Path, tmp_path: Path, spy: TrainSpy
) -> None:
    study = write_study(tmp_path, seeds=[0], timesteps=60)
    out = tmp_path / "study"
    first = run_study(study, out, progress=False)
    assert [o.status for o in first.outcomes] == ["done"], first.outcomes
    assert len(spy.calls) == 1
    run = out / "runs" / "md3qn" / "md3qn" / "tiny_0"
    marker = json.loads((run / MARKER).read_text())
    assert marker["evaluations"]["train_task"]["metrics"]["success_rate"] >= 0.0
    assert (run / "final_model.zip").is_file() and (run / "evaluation.json").is_file()
    meta = (out / "meta.yml").read_text()
    assert "git_commit" in meta and (out / "command.txt").is_file()
    second = run_study(study, out, progress=False)
    assert len(spy.calls) == 1  # no new training
    assert (out / "meta.yml").read_text() == meta  # the attempt that did the work
    assert second.outcomes == [] and second.skipped == ["md3qn/tiny_0"]


def test_an_interrupted_run_is_resumed_not_restarted(
    root: Path, tmp_path: Path, trained: Path, spy: TrainSpy
) -> None:
    # The shared 300-step run with its checkpoint at 300, its final model removed: what a
    # study killed between its last checkpoint and the end of training leaves behind.
    study = write_study(tmp_path, seeds=[0], timesteps=400)
    out = tmp_path / "study"
    run = out / "runs" / "md3qn" / "md3qn" / "tiny_0"
    shutil.copytree(trained, run, symlinks=True)
    (run / "final_model.zip").unlink()
    episodes_before = len((run / "0.monitor.csv").read_text().splitlines())
    assert run_state(run) == "resume"
    result = run_study(study, out, progress=False)
    assert [o.action for o in result.outcomes] == ["resume"], result.outcomes
    assert len(spy.calls) == 1 and spy.calls[0]["resume"] == run
    manifest = json.loads((run / "checkpoints" / "manifest.json").read_text())
    assert manifest["num_timesteps"] == 400  # continued from 300, not from 0
    assert len((run / "0.monitor.csv").read_text().splitlines()) > episodes_before
    assert run_state(run) == "finished"


def test_unknown_agent_task_and_duplicate_keys_are_one_line_errors(tmp_path: Path) -> None:
    study = write_study(tmp_path, seeds=[0], timesteps=60)
    text = study.read_text()
    cases = {
        "agents.0 (md3qn)": text.replace("name: md3qn", "name: md3qn\n  agent: nosuchagent"),
        "tasks.0": text.replace("- tiny", "- nosuchtask"),
        "duplicate key 'seeds'": text + "seeds: [1]\n",
        "budgets.default": text.replace("default: 60", "default: -5"),
        "agents.0.set": text.replace("batch_size: 16", "batch_size: 16\n    nosuchkey: 1"),
    }
    for key, body in cases.items():
        bad = tmp_path / "bad.yaml"
        bad.write_text(body)
        with pytest.raises(ConfigError) as info:
            load_study(bad)
        message = str(info.value)
        assert "\n" not in message and str(bad) in message, message
        assert key in message or (key == "agents.0.set" and "nosuchkey" in message), message


def test_heldout_tasks_are_written_into_the_study_folder(root: Path, tmp_path: Path) -> None:
    study = write_study(
        tmp_path, seeds=[0, 1], timesteps=60, heldout={"eval_seeds": [5], "plugging": [0.0, 0.1]}
    )
    plan = plan_study(study, tmp_path / "study")
    names = sorted(p.name for p in (tmp_path / "study" / "tasks").iterdir())
    assert names == ["tiny_evalseed5.yaml", "tiny_plug00.yaml", "tiny_plug10.yaml"]
    from tubeclimb.config.task import load_task

    plug10, _ = load_task(tmp_path / "study" / "tasks" / "tiny_plug10.yaml")
    assert plug10.plugging is not None and plug10.plugging.fraction == pytest.approx(0.1)
    seed5, _ = load_task(tmp_path / "study" / "tasks" / "tiny_evalseed5.yaml")
    assert seed5.evaluation.seed == 5 and seed5.plugging is None
    assert [r.label for r in plan.runs] == ["md3qn/tiny_0", "md3qn/tiny_1"]
    assert all(len(r.heldout) == 3 for r in plan.runs)
    assert (tmp_path / "study" / "study.yml").is_file()


def test_an_interrupted_run_stops_the_study(root: Path, tmp_path: Path) -> None:
    # Ctrl-C during the first of three runs (executed in this process): the run reports it
    # was interrupted (its checkpoint saved) and the study starts no further run.
    study = write_study(tmp_path, seeds=[0, 1, 2], timesteps=60)
    started: list[str] = []

    def runner(spec: RunSpec) -> RunOutcome:
        started.append(spec.label)
        return RunOutcome(spec.label, "interrupted", error="SIGINT: checkpoint saved")

    result = run_study(study, tmp_path / "study", progress=False, runner=runner)
    assert started == ["md3qn/tiny_0"] and result.interrupted


def test_a_planner_entry_is_evaluated_like_a_run(root: Path, tmp_path: Path, spy: TrainSpy) -> None:
    # The exact planner plays the fixed cases optimally: every case succeeds with a zero gap,
    # and nothing is trained.
    study = write_study(tmp_path, seeds=[0], timesteps=60, agents=[EXACT])
    out = tmp_path / "study"
    result = run_study(study, out, progress=False)
    assert [o.status for o in result.outcomes] == ["done"], result.outcomes
    assert spy.calls == []
    markers = list((out / "runs" / "exact").rglob(MARKER))
    assert len(markers) == 1
    metrics = json.loads(markers[0].read_text())["evaluations"]["train_task"]["metrics"]
    assert metrics["success_rate"] == 1.0
    assert metrics["optimality_gap"] == 0.0


def test_an_unknown_planner_is_one_line_before_anything_runs(
    root: Path, tmp_path: Path, spy: TrainSpy
) -> None:
    study = write_study(tmp_path, seeds=[0], timesteps=60)
    data = yaml.safe_load(study.read_text())
    data["agents"] = [{"name": "astar", "planner": "astar"}]
    study.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    with pytest.raises(ConfigError) as err:
        run_study(study, tmp_path / "study", progress=False)
    assert "\n" not in str(err.value) and "astar" in str(err.value)
    assert spy.calls == [] and not (tmp_path / "study" / "runs").exists()
