"""Run folders that cannot hold stale results; run-level bad inputs; TensorBoard extras.

The runs train the ``tiny`` task for a few hundred steps (:mod:`tiny_runs`).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import yaml
from experiments_helpers import TOY_ID
from tiny_runs import copy_run, monitor_lengths, one_line, read_manifest, run_cli, tiny_argv

from tubeclimb.cli import main


# ----------------------------------------------------------------------------- item 1
def test_overwrite_leaves_nothing_of_the_previous_run(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_run(trained, root)
    assert main(["evaluate", str(run), "--episodes", "2"]) == 0
    (run / "notes.txt").write_text("mine")
    before = {p.name for p in run.iterdir()}
    assert {"best_model.zip", "evaluations.npz", "evaluation.json"} <= before
    # 60 steps, no evaluation due (eval_freq 100): a fresh run has no best model.
    assert main(tiny_argv(0, 60, "--overwrite")) == 0
    after = {p.name for p in run.iterdir()}
    assert after == {
        "config.yml",
        "inputs.yml",
        "args.yml",
        "command.txt",
        "meta.yml",
        "0.monitor.csv",
        "final_model.zip",
        "checkpoints",
        "md3qn_1",
    }
    assert sum(monitor_lengths(run)) <= 60
    assert not list(run.parent.glob(".*"))  # the previous run is gone, not hidden beside
    capsys.readouterr()
    status, err = run_cli(["evaluate", str(run)], capsys)
    assert status == 2 and "no best model" in err and one_line(err)


def test_failed_commands_leave_the_folder_as_it_was(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    run = copy_run(trained, root)
    snapshot = {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()}

    status, err = run_cli(["train", "--resume", str(run), "--timesteps", "200"], capsys)
    assert status == 2 and "already trained 300 steps of 200" in err and one_line(err)

    from tubeclimb.config.base import ConfigError
    from tubeclimb.experiments import train as train_module

    def broken(*args: object, **kwargs: object) -> None:
        raise ConfigError("the environment cannot be built")

    monkeypatch.setattr(train_module, "make_train_env", broken)
    status, err = run_cli(["train", "--resume", str(run), "--timesteps", "1000"], capsys)
    assert status == 2 and one_line(err)
    status, err = run_cli(tiny_argv(0, 500, "--overwrite"), capsys)
    assert status == 2 and one_line(err)
    assert {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()} == snapshot
    assert sorted(p.name for p in (root / "md3qn").iterdir()) == ["tiny_0"]

    status, err = run_cli(tiny_argv(1, 100), capsys)  # a failed first start leaves nothing
    assert status == 2 and one_line(err)
    assert not (root / "md3qn" / "tiny_1").exists()


def test_evaluate_and_resume_use_the_task_stored_in_the_run(
    root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    task_file = root / "mytask.yaml"
    text = (Path(__file__).parents[2] / "envs" / "tasks" / "tiny.yaml").read_text()
    task_file.write_text(text.replace("name: tiny\n", "name: mytask\n"))
    argv = tiny_argv(0, 200)
    argv[argv.index("tiny")] = str(task_file)
    assert main(argv) == 0
    run = root / "md3qn" / "mytask_0"
    assert main(["evaluate", str(run), "--model", "final"]) == 0
    stored = json.loads((run / "evaluation.json").read_text())
    # A task where no goal can be reached: success needs the base within 0 mm and 1 step.
    task_file.write_text(
        text.replace("name: tiny\n", "name: mytask\n").replace("max_steps: 30", "max_steps: 1")
    )
    capsys.readouterr()
    assert main(["evaluate", str(run), "--model", "final"]) == 0
    again = json.loads((run / "evaluation.json").read_text())
    assert again["metrics"] == stored["metrics"]
    assert max(_csv_steps(run / "evaluation.csv")) > 1
    # The edited file, asked for explicitly, plays 1-step episodes and is saved beside.
    assert main(["evaluate", str(run), "--model", "final", "--env", str(task_file)]) == 0
    assert set(_csv_steps(run / "evaluation_mytask.csv")) == {1}
    assert json.loads((run / "evaluation.json").read_text()) == stored
    # Resume trains on the stored task too (its 30-step limit, not the file's 1).
    episodes_before = len(monitor_lengths(run))
    assert main(["train", "--resume", str(run), "--timesteps", "300", "--no-progress"]) == 0
    assert max(monitor_lengths(run)[episodes_before:]) > 1


def test_evaluate_and_resume_refuse_when_a_file_the_task_reads_changed(
    root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The stored task names its plate file by path: editing that file after training is a
    one-line refusal (exit 2) naming it, at evaluate and at --resume; restored, both work."""
    task = yaml.safe_load((Path(__file__).parents[2] / "envs" / "tasks" / "tiny.yaml").read_text())
    plate_file = root / "plates" / "tiny_plate.yaml"
    plate_file.parent.mkdir()
    plate_text = yaml.safe_dump(task["plate"])
    plate_file.write_text(plate_text)
    task.update(name="filetask", plate="plates/tiny_plate.yaml")  # relative to the task file
    task_file = root / "filetask.yaml"
    task_file.write_text(yaml.safe_dump(task))
    argv = tiny_argv(0, 200)
    argv[argv.index("tiny")] = str(task_file)
    assert main(argv) == 0
    run = root / "md3qn" / "filetask_0"
    inputs = yaml.safe_load((run / "inputs.yml").read_text())["sha256"]
    assert str(plate_file.resolve()) in inputs
    assert main(["evaluate", str(run), "--model", "final"]) == 0
    plate_file.write_text(plate_text.replace("16.87", "16.5"))  # a smaller hole diameter
    capsys.readouterr()
    for command in (
        ["evaluate", str(run), "--model", "final"],
        ["train", "--resume", str(run), "--timesteps", "300", "--no-progress"],
    ):
        status, err = run_cli(command, capsys)
        assert status == 2 and one_line(err), err
        assert f"{plate_file.resolve()}: changed since run" in err
    plate_file.unlink()
    status, err = run_cli(["evaluate", str(run), "--model", "final"], capsys)
    assert status == 2 and one_line(err) and "now missing" in err
    plate_file.write_text(plate_text)
    assert main(["evaluate", str(run), "--model", "final"]) == 0


def test_the_files_of_a_task_include_a_plate_s_plugging_map_relative_to_the_plate() -> None:
    from tubeclimb.config.task import TaskConfig
    from tubeclimb.experiments.run_dir import task_input_files

    project = Path(__file__).parents[2]
    task = yaml.safe_load((project / "envs" / "tasks" / "sg_half.yaml").read_text())
    task["plate"] = "envs/plates/cpr1000_hot_mapped.yaml"
    files = task_input_files(TaskConfig.model_validate(task), project / "envs" / "tasks")
    assert files == [
        (project / "envs" / "robots" / "spibot.yaml").resolve(),
        (project / "envs" / "plates" / "cpr1000_hot_mapped.yaml").resolve(),
        (project / "envs" / "plugging" / "cpr1000_hot_sample.csv").resolve(),
    ]


def _csv_steps(path: Path) -> list[int]:
    with path.open() as handle:
        return [int(row["steps"]) for row in csv.DictReader(handle)]


@pytest.mark.parametrize(
    "flag", [["--env", "tiny"], ["--agent", "md3qn"], ["--seed", "0"], ["--set", "tau=0.1"]]
)
def test_resume_refuses_settings_of_a_new_run(
    flag: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    status, err = run_cli(["train", "--resume", "/any/run", *flag], capsys)
    assert status == 2 and f"{flag[0]} cannot change a run being resumed" in err
    assert one_line(err)


# ------------------------------------------------------------------- run-level bad inputs
@pytest.mark.parametrize(
    ("which", "damage", "expected"),
    [
        ("best", "truncate", "best_model.zip: not a model file"),
        ("best", "foreign", "best_model.zip: not a model file"),
        ("final", "other_agent", "final_model.zip: not a model of this run"),
        ("last", "truncate", "does not match the checkpoint"),
    ],
)
def test_a_damaged_or_foreign_model_is_one_line_exit_2(
    which: str,
    damage: str,
    expected: str,
    root: Path,
    trained: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    run = copy_run(trained, root)
    target = {
        "best": run / "best_model.zip",
        "final": run / "final_model.zip",
        "last": run / "checkpoints" / read_manifest(run)["folder"] / "model.zip",
    }[which]
    if damage == "truncate":
        target.write_bytes(target.read_bytes()[:5000])
    elif damage == "foreign":
        target.write_bytes((run / "config.yml").read_bytes())
    else:  # a valid SB3 file of another network: a model saved with other net_arch
        from tubeclimb.agents import MD3QN
        from tubeclimb.env import SWING_ONEHOT
        from tubeclimb.experiments.envs import make_eval_env, resolve_env

        env = make_eval_env(resolve_env("tiny"))
        MD3QN(
            "MlpPolicy",
            env,
            policy_kwargs={"net_arch": [8]},
            buffer_size=10,
            swing_slice=(SWING_ONEHOT.start, SWING_ONEHOT.stop),
        ).save(target)
        env.close()
    status, err = run_cli(["evaluate", str(run), "--model", which, "--episodes", "1"], capsys)
    assert status == 2 and expected in err and one_line(err), err


def test_evaluate_on_an_env_with_another_action_count_is_one_line_exit_2(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_run(trained, root)
    status, err = run_cli(["evaluate", str(run), "--env", TOY_ID], capsys)
    assert status == 2 and f"--env {TOY_ID}: 6 actions, the model in best_model.zip has 340" in err
    assert one_line(err)
    status, err = run_cli(["evaluate", str(run), "--env", "CartPole-v1"], capsys)
    assert status == 2 and "--env CartPole-v1: 2 actions" in err and one_line(err)
    assert not list(run.glob("evaluation.*")) + list(run.glob("evaluation_*"))


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["train", "--env", "CartPole-v1"], "--env CartPole-v1: a masked agent needs"),
        (["train", "--env", "tiny", "--seed", "-1"], "--seed -1: must be an integer in"),
        (["train", "--env", "tiny", "--seed", "4294967296"], "--seed 4294967296: must be"),
        (["train", "--seed", "x"], "argument --seed: invalid int value"),
    ],
)
def test_run_level_bad_inputs_are_one_line_exit_2(
    argv: list[str], expected: str, root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        status, err = run_cli(argv, capsys)
    except SystemExit as exc:  # argparse's own errors
        status, err = int(exc.code or 0), capsys.readouterr().err
    assert status == 2 and expected in err and one_line(err), err
    assert not (root / "md3qn").exists()


def test_tensorboard_gets_hparams_and_a_top_view_per_evaluation(trained: Path) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(trained / "md3qn_1"), size_guidance={"images": 0})
    events.Reload()
    images = events.Images("eval/top_view")
    assert [image.step for image in images] == [100, 200, 300]
    assert images[0].encoded_image_string.startswith(b"\x89PNG")
    config = yaml.safe_load((trained / "config.yml").read_text())
    plugin = events.PluginTagToContent("hparams")
    assert "_hparams_/session_start_info" in plugin
    text = plugin["_hparams_/session_start_info"].decode("latin-1")
    assert "agent/learning_rate" in text and "env/name" in text
    assert config["agent"]["learning_rate"] == 2e-3
