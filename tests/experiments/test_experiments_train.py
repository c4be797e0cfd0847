"""Run folders, resume, interrupt and evaluate on the toy env (a gymnasium id); CLI errors."""

from __future__ import annotations

import csv
import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest
import torch as th
import yaml
from experiments_helpers import FAST, TOY_ID

from tubeclimb.cli import main
from tubeclimb.experiments import callbacks as callbacks_module
from tubeclimb.experiments.evaluate import evaluate_run
from tubeclimb.experiments.train import TrainingInterrupted, train

RUN_FILES = {
    "config.yml",
    "args.yml",
    "command.txt",
    "meta.yml",
    "0.monitor.csv",
    "evaluations.npz",
    "best_model.zip",
    "final_model.zip",
    "checkpoints",
    "md3qn_1",
}


def _monitor_rows(run: Path) -> int:
    return len((run / "0.monitor.csv").read_text().splitlines()) - 2


def test_train_writes_the_run_folder_and_resume_continues(runs_root: Path) -> None:
    result = train("md3qn", TOY_ID, seed=3, timesteps=400, overrides=FAST, progress_bar=False)
    run = result.run_dir
    assert run == runs_root / "md3qn" / "ToyMasked-v0_3"
    assert {p.name for p in run.iterdir()} >= RUN_FILES
    config = yaml.safe_load((run / "config.yml").read_text())
    assert config["agent"]["learning_starts"] == 100 and config["seed"] == 3
    assert config["agent"]["total_timesteps"] == 400
    assert yaml.safe_load((run / "meta.yml").read_text())["seed"] == 3
    with np.load(run / "evaluations.npz") as data:
        assert data["timesteps"].tolist() == [200, 400]
        assert data["success_rate"].shape == (2,)
        assert np.allclose(data["success_rate"], data["successes"].mean(axis=1))
    rows_before = _monitor_rows(run)
    assert json.loads((run / "checkpoints" / "manifest.json").read_text())["num_timesteps"] == 400

    resumed = train("ignored", "ignored", resume=run, timesteps=600, progress_bar=False)
    assert resumed.num_timesteps == 600
    assert resumed.model.replay_buffer.size() == 600  # the buffer came back with the model
    assert _monitor_rows(run) > rows_before  # appended, not overwritten
    with np.load(run / "evaluations.npz") as data:
        assert data["timesteps"].tolist() == [200, 400, 600]
    assert yaml.safe_load((run / "config.yml").read_text())["agent"]["total_timesteps"] == 600
    assert sorted(p.name for p in run.glob("md3qn_*")) == ["md3qn_1"]  # one TensorBoard run


def test_interrupt_saves_a_checkpoint_that_resumes(
    runs_root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = callbacks_module.EpisodeMetricsCallback._on_step

    def interrupt_at_250(self: callbacks_module.EpisodeMetricsCallback) -> bool:
        if self.num_timesteps == 250:
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C
        return original(self)

    monkeypatch.setattr(callbacks_module.EpisodeMetricsCallback, "_on_step", interrupt_at_250)
    with pytest.raises(TrainingInterrupted) as info:
        train("md3qn", TOY_ID, seed=1, timesteps=400, overrides=FAST, progress_bar=False)
    run = info.value.run
    assert json.loads((run / "checkpoints" / "manifest.json").read_text())["num_timesteps"] == 250
    monkeypatch.setattr(callbacks_module.EpisodeMetricsCallback, "_on_step", original)
    assert train("x", "x", resume=run, progress_bar=False).num_timesteps == 400


def test_same_seed_gives_the_same_model(runs_root: Path) -> None:
    params = []
    for agent in ("md3qn", "md3qn"):
        result = train(
            agent, TOY_ID, seed=5, timesteps=300, overrides=FAST, progress_bar=False, overwrite=True
        )
        params.append([p.detach().clone() for p in result.model.policy.parameters()])
    assert all(th.equal(a, b) for a, b in zip(*params, strict=True))


def test_evaluate_saves_a_table_consistent_with_its_episodes(runs_root: Path) -> None:
    run = train("md3qn", TOY_ID, seed=0, timesteps=300, overrides=FAST, progress_bar=False).run_dir
    result = evaluate_run(run, episodes=6, which="final")
    with (run / "evaluation.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 6
    wins = np.mean([row["success"] == "True" for row in rows])
    assert result.summary["success_rate"] == pytest.approx(wins)
    saved = json.loads((run / "evaluation.json").read_text())
    assert saved["metrics"]["success_rate"] == pytest.approx(wins) and saved["masked"] is True


def test_maskable_ppo_baseline_runs(runs_root: Path) -> None:
    overrides = ["n_steps=128", "batch_size=32", "n_epochs=2", "eval_freq=256"]
    result = train(
        "maskable_ppo", TOY_ID, seed=0, timesteps=256, overrides=overrides, progress_bar=False
    )
    assert (result.run_dir / "final_model.zip").is_file()
    assert (
        evaluate_run(result.run_dir, episodes=3, which="final").summary["invalid_action_rate"] == 0
    )


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["train", "--agent", "md4qn"], "agent 'md4qn': not found"),
        (["train", "--env", TOY_ID, "--set", "nope=1"], "--set nope: unknown key"),
        (["train", "--env", "no_such_task"], "--env no_such_task: not a task name"),
        (["train", "--env", TOY_ID, "--set", "tau=2"], "tau: Input should be less than or equal"),
        (["train", "--resume", "/nonexistent/run"], "not a run folder"),
        (["evaluate", "/nonexistent/run"], "not a run folder"),
    ],
)
def test_cli_bad_input_is_one_line_exit_2(
    argv: list[str], expected: str, runs_root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expected in err and err.count("\n") == 1 and "Traceback" not in err


def test_cli_refuses_to_overwrite_a_run(
    runs_root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["train", "--env", TOY_ID, "--timesteps", "150", "--no-progress"]
    argv += [f"--set={pair}" for pair in FAST]
    assert main(argv) == 0
    assert main(argv) == 2
    assert "--resume" in capsys.readouterr().err
