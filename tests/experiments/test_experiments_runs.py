"""Run folders that cannot hold stale results, exact resume, checkpoints as one unit, stops.

Most tests train the ``tiny`` task for a few hundred steps. The workspace caches are computed
once per session and shared by every run root (a fresh cache costs about 25 s).
"""

from __future__ import annotations

import csv
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from experiments_helpers import TOY_ID

from tubeclimb.cli import main
from tubeclimb.config.base import ConfigError
from tubeclimb.experiments import checkpoint as checkpoint_module
from tubeclimb.experiments.train import TrainingInterrupted, train

#: Small and frequent: 3 evaluations and 3 checkpoints in a 300-step run.
FAST_TINY = [
    "learning_starts=50",
    "replay_size=2000",
    "batch_size=32",
    "eval_freq=100",
    "checkpoint_freq=100",
    "learning_rate=2e-3",
]


@pytest.fixture(scope="session")
def shared_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("cache")


@pytest.fixture
def root(tmp_path: Path, shared_cache: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``$TUBECLIMB_RUNS`` for this test, its cache the session's."""
    path = tmp_path / "runs"
    path.mkdir()
    (path / "cache").symlink_to(shared_cache, target_is_directory=True)
    monkeypatch.setenv("TUBECLIMB_RUNS", str(path))
    return path


def _argv(seed: int, timesteps: int, *extra: str) -> list[str]:
    argv = ["train", "--env", "tiny", "--seed", str(seed), "--timesteps", str(timesteps),
            "--no-progress"]
    return argv + [f"--set={pair}" for pair in FAST_TINY] + list(extra)


def _cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    status = main(argv)
    return status, capsys.readouterr().err


def _one_line(err: str) -> bool:
    return err.count("\n") == 1 and err.startswith("tubeclimb") and "Traceback" not in err


def _subprocess(argv: list[str], root: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "TUBECLIMB_RUNS": str(root), "OMP_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "tubeclimb.cli", *argv], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _manifest(run: Path) -> dict:
    return json.loads((run / "checkpoints" / "manifest.json").read_text())


def _wait_for(condition: Callable[[], bool], proc: subprocess.Popen[str], limit: float) -> None:
    deadline = time.monotonic() + limit
    while not condition():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def _monitor(run: Path) -> list[int]:
    lines = (run / "0.monitor.csv").read_text().splitlines()[2:]
    return [int(line.split(",")[1]) for line in lines]


@pytest.fixture(scope="session")
def trained(tmp_path_factory: pytest.TempPathFactory, shared_cache: Path) -> Path:
    """A 300-step tiny run (3 evaluations, checkpoint at 300), to copy and damage."""
    runs = tmp_path_factory.mktemp("trained")
    (runs / "cache").symlink_to(shared_cache, target_is_directory=True)
    old = os.environ.get("TUBECLIMB_RUNS")
    os.environ["TUBECLIMB_RUNS"] = str(runs)
    try:
        assert main(_argv(0, 300)) == 0
    finally:
        if old is None:
            del os.environ["TUBECLIMB_RUNS"]
        else:
            os.environ["TUBECLIMB_RUNS"] = old
    return runs / "md3qn" / "tiny_0"


def _copy_run(trained: Path, root: Path) -> Path:
    run = root / "md3qn" / "tiny_0"
    shutil.copytree(trained, run)
    return run


# ----------------------------------------------------------------------------- item 1
def test_overwrite_leaves_nothing_of_the_previous_run(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy_run(trained, root)
    assert main(["evaluate", str(run), "--episodes", "2"]) == 0
    (run / "notes.txt").write_text("mine")
    before = {p.name for p in run.iterdir()}
    assert {"best_model.zip", "evaluations.npz", "evaluation.json"} <= before
    # 60 steps, no evaluation due (eval_freq 100): a fresh run has no best model.
    assert main(_argv(0, 60, "--overwrite")) == 0
    after = {p.name for p in run.iterdir()}
    assert after == {"config.yml", "args.yml", "command.txt", "meta.yml", "0.monitor.csv",
                     "final_model.zip", "checkpoints", "md3qn_1"}
    assert sum(_monitor(run)) <= 60
    assert not list(run.parent.glob(".*"))  # the previous run is gone, not hidden beside
    capsys.readouterr()
    status, err = _cli(["evaluate", str(run)], capsys)
    assert status == 2 and "no best model" in err and _one_line(err)


def test_failed_commands_leave_the_folder_as_it_was(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    run = _copy_run(trained, root)
    snapshot = {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()}

    status, err = _cli(["train", "--resume", str(run), "--timesteps", "200"], capsys)
    assert status == 2 and "already trained 300 steps of 200" in err and _one_line(err)

    from tubeclimb.config.base import ConfigError
    from tubeclimb.experiments import train as train_module

    def broken(*args: object, **kwargs: object) -> None:
        raise ConfigError("the environment cannot be built")

    monkeypatch.setattr(train_module, "make_train_env", broken)
    status, err = _cli(["train", "--resume", str(run), "--timesteps", "1000"], capsys)
    assert status == 2 and _one_line(err)
    status, err = _cli(_argv(0, 500, "--overwrite"), capsys)
    assert status == 2 and _one_line(err)
    assert {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()} == snapshot
    assert sorted(p.name for p in (root / "md3qn").iterdir()) == ["tiny_0"]

    status, err = _cli(_argv(1, 100), capsys)  # a failed first start leaves nothing
    assert status == 2 and _one_line(err)
    assert not (root / "md3qn" / "tiny_1").exists()


def test_evaluate_and_resume_use_the_task_stored_in_the_run(
    root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    task_file = root / "mytask.yaml"
    text = (Path(__file__).parents[2] / "envs" / "tasks" / "tiny.yaml").read_text()
    task_file.write_text(text.replace("name: tiny\n", "name: mytask\n"))
    argv = _argv(0, 200)
    argv[argv.index("tiny")] = str(task_file)
    assert main(argv) == 0
    run = root / "md3qn" / "mytask_0"
    assert main(["evaluate", str(run), "--model", "final"]) == 0
    stored = json.loads((run / "evaluation.json").read_text())
    # A task where no goal can be reached: success needs the base within 0 mm and 1 step.
    task_file.write_text(text.replace("name: tiny\n", "name: mytask\n")
                         .replace("max_steps: 30", "max_steps: 1"))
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
    episodes_before = len(_monitor(run))
    assert main(["train", "--resume", str(run), "--timesteps", "300", "--no-progress"]) == 0
    assert max(_monitor(run)[episodes_before:]) > 1


def _csv_steps(path: Path) -> list[int]:
    with path.open() as handle:
        return [int(row["steps"]) for row in csv.DictReader(handle)]


@pytest.mark.parametrize("flag", [["--env", "tiny"], ["--agent", "md3qn"], ["--seed", "0"],
                                  ["--set", "tau=0.1"]])
def test_resume_refuses_settings_of_a_new_run(
    flag: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    status, err = _cli(["train", "--resume", "/any/run", *flag], capsys)
    assert status == 2 and f"{flag[0]} cannot change a run being resumed" in err
    assert _one_line(err)


# ----------------------------------------------------------------------------- item 2
def test_sigkill_at_a_random_step_then_resume_ends_like_an_uninterrupted_run(root: Path) -> None:
    extra_episodes = random.Random().randint(0, 8)  # random: the kill lands at any step
    proc = _subprocess(_argv(0, 500), root)
    run = root / "md3qn" / "tiny_0"
    _wait_for(lambda: (run / "checkpoints" / "manifest.json").is_file(), proc, 120)
    episodes = len(_monitor(run))
    _wait_for(lambda: len(_monitor(run)) >= episodes + extra_episodes, proc, 60)
    proc.kill()  # SIGKILL: no handler runs
    proc.communicate()
    killed_at = _manifest(run)["num_timesteps"]
    assert 99 <= killed_at < 500
    status = main(["train", "--resume", str(run), "--no-progress"])
    assert status == 0, f"{extra_episodes} episodes after the first checkpoint, {killed_at}"
    with np.load(run / "evaluations.npz") as data:
        # the schedule of an uninterrupted 500-step run: every 100 steps, once each
        assert data["timesteps"].tolist() == [100, 200, 300, 400, 500], killed_at
        assert data["results"].shape == (5, 10)
    manifest = _manifest(run)
    assert manifest["num_timesteps"] == 500
    # every transition stored exactly once (the pool holds 2,000)
    buffer = json.loads((run / "checkpoints" / manifest["folder"] / "replay_buffer.json")
                        .read_text())
    assert buffer["rows"] == 500 and buffer["step"] == 500
    # the monitor logs each finished episode once: as many rows as the model counted, and
    # no more steps than it trained (the episodes cut by the kill and by the end are not logged)
    lengths = _monitor(run)
    assert len(lengths) == manifest["episodes"]
    assert 500 - 2 * 30 <= sum(lengths) <= 500
    assert (run / "best_model.zip").is_file()


def _damage_missing_buffer(folder: Path) -> str:
    (folder / "replay_buffer.npz").unlink()
    return "replay_buffer.npz: missing"


def _damage_truncated_buffer(folder: Path) -> str:
    data = (folder / "replay_buffer.npz").read_bytes()
    (folder / "replay_buffer.npz").write_bytes(data[: len(data) // 2])
    return "does not match the checkpoint"


def _damage_missing_model(folder: Path) -> str:
    (folder / "model.zip").unlink()
    return "model.zip: missing"


def _damage_foreign_model(folder: Path) -> str:
    (folder / "model.zip").write_bytes(b"PK\x03\x04 not really a zip")
    return "does not match the checkpoint"


@pytest.mark.parametrize(
    "damage",
    [_damage_missing_buffer, _damage_truncated_buffer, _damage_missing_model,
     _damage_foreign_model],
)
def test_a_missing_or_damaged_checkpoint_part_is_refused(
    damage: Callable[[Path], str], root: Path, trained: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    run = _copy_run(trained, root)
    expected = damage(run / "checkpoints" / _manifest(run)["folder"])
    status, err = _cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and expected in err and _one_line(err), err


def _rewrite_manifest(run: Path, **changes: object) -> None:
    manifest = _manifest(run)
    folder = run / "checkpoints" / manifest["folder"]
    manifest["files"] = {p.name: checkpoint_module._sha256(p) for p in folder.iterdir()}
    manifest.update(changes)
    (run / "checkpoints" / "manifest.json").write_text(json.dumps(manifest))


def test_parts_of_different_steps_are_refused_even_with_matching_hashes(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy_run(trained, root)
    folder = run / "checkpoints" / _manifest(run)["folder"]
    meta = json.loads((folder / "replay_buffer.json").read_text())
    meta["step"] = 199  # a buffer saved at another step
    (folder / "replay_buffer.json").write_text(json.dumps(meta))
    _rewrite_manifest(run)
    status, err = _cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and "replay buffer of step 199, checkpoint 300" in err and _one_line(err)
    _rewrite_manifest(run, num_timesteps=250)
    status, err = _cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and "model of step 300, checkpoint 250" in err and _one_line(err)


def test_a_crafted_replay_buffer_runs_no_code(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy_run(trained, root)
    folder = run / "checkpoints" / _manifest(run)["folder"]
    marker = root / "pwned"

    class Payload:
        def __reduce__(self) -> tuple:
            return (Path.touch, (marker,))

    with np.load(folder / "replay_buffer.npz") as data:
        arrays = {name: data[name] for name in data.files}
    arrays["rewards"] = np.array([Payload()], dtype=object)
    with (folder / "replay_buffer.npz").open("wb") as handle:
        np.savez(handle, **arrays)
    _rewrite_manifest(run)
    status, err = _cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and "unreadable replay buffer" in err and _one_line(err), err
    assert not marker.exists()


def test_sigterm_saves_a_checkpoint_that_resumes(root: Path) -> None:
    argv = _argv(0, 5000, "--set=checkpoint_freq=100000", "--set=eval_freq=100000")
    proc = _subprocess(argv, root)
    run = root / "md3qn" / "tiny_0"
    _wait_for(lambda: (run / "0.monitor.csv").is_file() and len(_monitor(run)) >= 3, proc, 120)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "SIGTERM: checkpoint saved, continue with: tubeclimb train --resume" in err
    step = _manifest(run)["num_timesteps"]  # periodic checkpoints never came due
    assert 0 < step < 5000
    assert len(_monitor(run)) == _manifest(run)["episodes"]
    assert checkpoint_module.read_checkpoint(run / "checkpoints").num_timesteps == step


def test_a_second_ctrl_c_during_the_save_leaves_a_whole_checkpoint(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    original = checkpoint_module.save_buffer

    def save_with_ctrl_c(*args: object, **kwargs: object) -> list[Path]:
        os.kill(os.getpid(), signal.SIGINT)  # in the middle of every save
        return original(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(checkpoint_module, "save_buffer", save_with_ctrl_c)
    with pytest.raises(TrainingInterrupted):
        train("md3qn", "tiny", seed=0, timesteps=400, overrides=FAST_TINY, progress_bar=False)
    run = root / "md3qn" / "tiny_0"
    saved = checkpoint_module.read_checkpoint(run / "checkpoints")
    assert saved.num_timesteps >= 99 and saved.has_buffer
    assert sorted(p.name for p in (run / "checkpoints").iterdir()) == [
        "manifest.json", saved.folder.name]


# ----------------------------------------------------------------------------- item 4
def test_non_finite_parameters_stop_training_with_a_checkpoint(
    root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A finite learning rate that passes validation and blows the weights up at once.
    status, err = _cli(_argv(0, 400, "--set=learning_rate=1e30"), capsys)
    assert status == 1 and _one_line(err), err
    assert "training failed at step" in err and ("nan" in err or "not finite" in err)
    run = root / "md3qn" / "tiny_0"
    step = _manifest(run)["num_timesteps"]
    assert 50 < step < 400 and f"at step {step}:" in err
    assert not (run / "final_model.zip").exists()


def test_an_error_in_the_middle_of_training_saves_a_checkpoint_first(
    root: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from tubeclimb.env import TubeClimbEnv

    original = TubeClimbEnv.step
    calls = {"n": 0}

    def failing_step(self: TubeClimbEnv, action: int) -> object:
        calls["n"] += 1
        if calls["n"] == 150:
            raise RuntimeError("no start region left on the plate")
        return original(self, action)

    monkeypatch.setattr(TubeClimbEnv, "step", failing_step)
    status, err = _cli(_argv(0, 400, "--set=eval_freq=100000"), capsys)
    assert status == 1 and _one_line(err), err
    assert "training failed at step 149: RuntimeError: no start region left" in err
    run = root / "md3qn" / "tiny_0"
    assert _manifest(run)["num_timesteps"] == 149  # the failed step is not counted
    assert "RuntimeError" in (run / "error.log").read_text()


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
    which: str, damage: str, expected: str, root: Path, trained: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    run = _copy_run(trained, root)
    target = {
        "best": run / "best_model.zip",
        "final": run / "final_model.zip",
        "last": run / "checkpoints" / _manifest(run)["folder"] / "model.zip",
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
        MD3QN("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, buffer_size=10,
              swing_slice=(SWING_ONEHOT.start, SWING_ONEHOT.stop)).save(target)
        env.close()
    status, err = _cli(["evaluate", str(run), "--model", which, "--episodes", "1"], capsys)
    assert status == 2 and expected in err and _one_line(err), err


def test_evaluate_on_an_env_with_another_action_count_is_one_line_exit_2(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _copy_run(trained, root)
    status, err = _cli(["evaluate", str(run), "--env", TOY_ID], capsys)
    assert status == 2 and f"--env {TOY_ID}: 6 actions, the model in best_model.zip has 340" in err
    assert _one_line(err)
    status, err = _cli(["evaluate", str(run), "--env", "CartPole-v1"], capsys)
    assert status == 2 and "--env CartPole-v1: 2 actions" in err and _one_line(err)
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
        status, err = _cli(argv, capsys)
    except SystemExit as exc:  # argparse's own errors
        status, err = int(exc.code or 0), capsys.readouterr().err
    assert status == 2 and expected in err and _one_line(err), err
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


def test_a_crafted_model_file_runs_no_code(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import base64
    import pickle
    import zipfile

    run = _copy_run(trained, root)
    marker = root / "pwned"

    class Payload:
        def __reduce__(self) -> tuple:
            return (Path.touch, (marker,))

    blob = base64.b64encode(pickle.dumps(Payload())).decode()
    model_file = run / "final_model.zip"
    with zipfile.ZipFile(model_file) as archive:
        parts = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(parts["data"])
    for key in ("exploration_schedule", "policy_class", "observation_space", "unknown_key"):
        data[key] = {":type:": "<class 'x'>", ":serialized:": blob}
    parts["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model_file, "w") as archive:
        for name, content in parts.items():
            archive.writestr(name, content)
    assert main(["evaluate", str(run), "--model", "final", "--episodes", "2"]) == 0
    assert not marker.exists()
    # the same file through SB3's own loader would have run it
    from tubeclimb.agents import MD3QN

    with pytest.raises(Exception):  # noqa: B017  (whatever fails after the payload ran)
        MD3QN.load(model_file)
    assert marker.exists()


def test_replay_buffer_round_trip_keeps_every_array_and_only_filled_rows(tmp_path: Path) -> None:
    from gymnasium import spaces

    from tubeclimb.agents.buffers import MaskableReplayBuffer  # 14 slots: 7 rows x 2 envs
    from tubeclimb.experiments.buffer_io import load_buffer, save_buffer

    obs_space = spaces.Box(-1.0, 1.0, (8,), dtype=np.float32)
    act_space = spaces.Discrete(5)

    def make() -> MaskableReplayBuffer:
        return MaskableReplayBuffer(14, obs_space, act_space, device="cpu", n_envs=2,
                                    swing_slice=(0, 4))

    rng = np.random.default_rng(0)
    for count, full in ((4, False), (11, True)):
        buffer = make()
        for _ in range(count):
            obs = rng.uniform(-1, 1, (2, 8)).astype(np.float32)
            masks = rng.random((2, 5)) < 0.5
            buffer.add(obs, obs[::-1].copy(), rng.integers(0, 5, (2, 1)), rng.random(2),
                       rng.random(2) < 0.2, [{"action_mask": m} for m in masks])
        assert buffer.full is full
        save_buffer(buffer, tmp_path, step=count * 2)
        with np.load(tmp_path / "replay_buffer.npz", allow_pickle=False) as data:
            assert data["observations"].shape == ((7 if full else 4), 2, 8)
            assert {"observations", "next_observations", "actions", "rewards", "dones",
                    "timeouts", "legs", "next_action_masks"} <= set(data.files)
        restored = make()
        load_buffer(restored, tmp_path, step=count * 2)
        assert (restored.pos, restored.full) == (buffer.pos, buffer.full)
        for name in ("observations", "next_observations", "actions", "rewards", "dones",
                     "legs", "next_action_masks"):
            assert np.array_equal(getattr(restored, name), getattr(buffer, name)), name
        with pytest.raises(ConfigError, match="buffer of step"):
            load_buffer(make(), tmp_path, step=count * 2 + 1)
