"""``tubeclimb tune``: trials are recorded, a rerun continues the same study, bad input is one
line, and the objective orders trials by success rate, then overall score."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from tubeclimb.config.agent import AGENTS_DIR
from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.tune import (
    DOC_BEGIN,
    DOC_END,
    JOURNAL_FILE,
    best_trial,
    objective_value,
    tune,
    write_doc_table,
)

#: Shared by every test trial: a rollout short enough for CI on the tiny task.
FAST = ["n_steps=32", "batch_size=16", "n_epochs=1"]
BUDGET = 32


def small_space(trial: Any) -> dict[str, Any]:
    """Two keys, each range holding the agent file's value (3e-4 and 0.01)."""
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "ent_coef": trial.suggest_categorical("ent_coef", [0.0, 0.01, 0.03]),
    }


def run(study: Path, trials: int, lines: list[str], **kwargs: Any) -> list[dict[str, Any]]:
    return tune(
        "maskable_ppo",
        "tiny",
        trials,
        BUDGET,
        study,
        space=small_space,
        overrides=FAST,
        log=lines.append,
        **kwargs,
    )


def load_study(study: Path) -> Any:
    import optuna

    storage = optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(study / JOURNAL_FILE))
    )
    return optuna.load_study(study_name="maskable_ppo_tiny", storage=storage)


def test_tune_records_trials_and_a_rerun_continues_the_same_study(
    root: Path, tmp_path: Path
) -> None:
    from optuna.trial import TrialState

    study = tmp_path / "study"
    lines: list[str] = []
    records = run(study, 2, lines)
    files = sorted((study / "trials").glob("trial_*.json"))
    assert [f.name for f in files] == ["trial_000.json", "trial_001.json"]
    # Trial 0 is the agent file's own values (read here from the YAML itself).
    shipped = yaml.safe_load((AGENTS_DIR / "maskable_ppo.yaml").read_text("utf-8"))
    assert records[0]["params"] == {k: shipped[k] for k in ("learning_rate", "ent_coef")}
    for record in records:
        assert record["config"]["n_steps"] == 32 and record["num_timesteps"] == BUDGET
        assert record["config"]["learning_rate"] == record["params"]["learning_rate"]
        assert 0.0 <= record["success_rate"] <= 1.0 and record["n_cases"] == 10
        assert (Path(record["run_dir"]) / "final_model.zip").is_file()
    first_bytes = [f.read_bytes() for f in files]

    # A session killed during a trial leaves it running in the journal: the next session
    # runs its values again, and counts only finished trials.
    optuna_study = load_study(study)
    optuna_study.enqueue_trial({"learning_rate": 0.002, "ent_coef": 0.03})
    small_space(optuna_study.ask())  # drawn, never told: left running
    lines.clear()
    records = run(study, 3, lines)
    assert [r["number"] for r in records] == [0, 1, 3]
    assert records[2]["params"] == {"learning_rate": 0.002, "ent_coef": 0.03}
    assert [f.read_bytes() for f in files] == first_bytes  # the earlier trials were not rerun
    states = [t.state for t in load_study(study).trials]
    assert states == [
        TrialState.COMPLETE,
        TrialState.COMPLETE,
        TrialState.FAIL,
        TrialState.COMPLETE,
    ]
    assert any("running 1 more" in line for line in lines)

    lines.clear()
    assert len(run(study, 3, lines)) == 3  # already that large: nothing runs
    assert not any("running" in line for line in lines)
    assert len(load_study(study).trials) == 4
    assert "| 0 (default)" in (study / "trials.md").read_text("utf-8")


def test_a_rerun_with_other_settings_is_a_one_line_error(root: Path, tmp_path: Path) -> None:
    study = tmp_path / "study"
    study.mkdir()
    settings = {
        "agent": "maskable_ppo",
        "env": "tiny",
        "timesteps": 999,
        "seed": 0,
        "sampler_seed": 0,
        "set": FAST,
    }
    (study / "study.json").write_text(json.dumps(settings), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        run(study, 1, [])
    message = str(info.value)
    assert "\n" not in message and "study.json" in message and "timesteps 999 -> 32" in message
    assert not (study / JOURNAL_FILE).exists()


def test_a_rerun_after_the_agent_file_changed_outside_the_space_is_an_error(
    root: Path, tmp_path: Path
) -> None:
    """The trials take every key but the searched ones from the agent file: a study that
    continued after it changed would compare trials of two configs."""
    study = tmp_path / "study"
    with pytest.raises(ConfigError, match="nothing"):  # stops before training: settings only
        tune(
            "maskable_ppo",
            "tiny",
            1,
            BUDGET,
            study,
            space=small_space,
            overrides=FAST,
            log=_stop_at_first_trial,
        )
    saved = json.loads((study / "study.json").read_text("utf-8"))
    assert saved["fixed_config"]["n_steps"] == 32 and "learning_rate" not in saved["fixed_config"]
    with pytest.raises(ConfigError) as info:
        tune(
            "maskable_ppo",
            "tiny",
            1,
            BUDGET,
            study,
            space=small_space,
            overrides=[*FAST[:2], "n_epochs=2"],
            log=lambda _: None,
        )
    message = str(info.value)
    assert "\n" not in message and "fixed_config.n_epochs 1 -> 2" in message


def _stop_at_first_trial(line: str) -> None:
    if "running" in line:
        raise ConfigError("nothing")


def test_a_default_outside_the_space_is_a_one_line_error(root: Path, tmp_path: Path) -> None:
    def space(trial: Any) -> dict[str, Any]:
        return {"n_steps": trial.suggest_categorical("n_steps", [64, 128])}

    with pytest.raises(ConfigError, match=r"n_steps: 32 is outside the search space"):
        tune(
            "maskable_ppo",
            "tiny",
            1,
            BUDGET,
            tmp_path / "s",
            space=space,
            overrides=FAST,
            log=lambda _: None,
        )


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--agent", "md3qn", "--trials", "1"], "no search space for algo 'md3qn'"),
        (["--agent", "maskable_ppo", "--trials", "0"], "--trials 0: must be positive"),
        (
            ["--agent", "maskable_ppo", "--trials", "1", "--set", "n_stepz=3"],
            "--set n_stepz: unknown key",
        ),
    ],
)
def test_bad_tune_commands_are_one_line_errors(
    root: Path,
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    argv: list[str],
    expected: str,
) -> None:
    from tubeclimb.cli import main

    study = tmp_path / "study"
    status = main(["tune", "--env", "tiny", "--timesteps", "32", "--study-dir", str(study), *argv])
    err = capsys.readouterr().err.strip()
    assert status == 2 and "\n" not in err and expected in err
    assert not study.exists()


def test_objective_ranks_success_first_then_score() -> None:
    # One more success out of 20 outranks the best and worst scores there are.
    assert objective_value(0.55, -1e9, 20) > objective_value(0.50, 1e9, 20)
    # Same success: the higher score is better, and the success rate is nearly the value.
    assert objective_value(0.5, 3.0, 20) > objective_value(0.5, 2.0, 20)
    assert objective_value(0.5, 3.0, 20) == pytest.approx(0.5, abs=0.5 / 20)
    records = [
        {"number": 0, "success_rate": 0.5, "overall_score": 9.0},
        {"number": 1, "success_rate": 0.6, "overall_score": -4.0},
        {"number": 2, "success_rate": 0.6, "overall_score": -3.0},
    ]
    assert best_trial(records)["number"] == 2


def test_the_doc_table_replaces_only_its_block(tmp_path: Path) -> None:
    doc = tmp_path / "tuning.md"
    doc.write_text(
        f"# Title\n\nbefore\n\n{DOC_BEGIN}\nold table\n{DOC_END}\n\nafter\n", encoding="utf-8"
    )
    record = {
        "number": 0,
        "params": {"learning_rate": 0.001},
        "success_rate": 1.0,
        "overall_score": 2.5,
        "agent": "maskable_ppo",
        "env": "tiny",
        "timesteps": 64,
        "seed": 0,
        "set": [],
    }
    write_doc_table(doc, [record])
    text = doc.read_text("utf-8")
    assert text.startswith("# Title\n\nbefore\n\n") and text.endswith("\n\nafter\n")
    assert "old table" not in text and "| 0 (best) | 0.001 | 1.00 | 2.500 |" in text
