"""Exact resume, checkpoints as one unit, stops on signals and on failing training.

The runs train the ``tiny`` task for a few hundred steps (:mod:`tiny_runs`); the kill and
SIGTERM tests run the command in a subprocess.
"""

from __future__ import annotations

import json
import os
import random
import signal
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from tiny_runs import (
    FAST_TINY,
    cli_process,
    copy_run,
    monitor_lengths,
    one_line,
    read_manifest,
    run_cli,
    tiny_argv,
    wait_for,
)

from tubeclimb.cli import main
from tubeclimb.config.base import ConfigError
from tubeclimb.experiments import checkpoint as checkpoint_module
from tubeclimb.experiments.train import TrainingInterrupted, train


# ----------------------------------------------------------------------------- item 2
def test_sigkill_at_a_random_step_then_resume_ends_like_an_uninterrupted_run(root: Path) -> None:
    assert main(tiny_argv(1, 500)) == 0  # the uninterrupted run, another seed
    whole = root / "md3qn" / "tiny_1"
    with np.load(whole / "evaluations.npz") as data:
        whole_steps = data["timesteps"].tolist()
    extra_episodes = random.Random().randint(0, 8)  # random: the kill lands at any step
    proc = cli_process(tiny_argv(0, 500), root)
    run = root / "md3qn" / "tiny_0"
    wait_for(lambda: (run / "checkpoints" / "manifest.json").is_file(), proc, 120)
    episodes = len(monitor_lengths(run))
    wait_for(lambda: len(monitor_lengths(run)) >= episodes + extra_episodes, proc, 60)
    proc.kill()  # SIGKILL: no handler runs
    proc.communicate()
    killed_at = read_manifest(run)["num_timesteps"]
    assert 99 <= killed_at < 500
    status = main(["train", "--resume", str(run), "--no-progress"])
    assert status == 0, f"{extra_episodes} episodes after the first checkpoint, {killed_at}"
    with np.load(run / "evaluations.npz") as data:
        # the schedule of an uninterrupted 500-step run: every 100 steps, once each
        assert data["timesteps"].tolist() == whole_steps == [100, 200, 300, 400, 500], killed_at
        assert data["results"].shape == (5, 10)
    manifest = read_manifest(run)
    assert manifest["num_timesteps"] == read_manifest(whole)["num_timesteps"] == 500
    # every transition stored exactly once (the pool holds 2,000)
    buffer = json.loads(
        (run / "checkpoints" / manifest["folder"] / "replay_buffer.json").read_text()
    )
    assert buffer["rows"] == 500 and buffer["step"] == 500
    # the monitor logs each finished episode once: as many rows as the model counted, and
    # no more steps than it trained (the episodes cut by the kill and by the end are not logged)
    lengths = monitor_lengths(run)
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
    [
        _damage_missing_buffer,
        _damage_truncated_buffer,
        _damage_missing_model,
        _damage_foreign_model,
    ],
)
def test_a_missing_or_damaged_checkpoint_part_is_refused(
    damage: Callable[[Path], str],
    root: Path,
    trained: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    run = copy_run(trained, root)
    expected = damage(run / "checkpoints" / read_manifest(run)["folder"])
    status, err = run_cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and expected in err and one_line(err), err


def _rewrite_manifest(run: Path, **changes: object) -> None:
    manifest = read_manifest(run)
    folder = run / "checkpoints" / manifest["folder"]
    manifest["files"] = {p.name: checkpoint_module._sha256(p) for p in folder.iterdir()}
    manifest.update(changes)
    (run / "checkpoints" / "manifest.json").write_text(json.dumps(manifest))


def test_parts_of_different_steps_are_refused_even_with_matching_hashes(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_run(trained, root)
    folder = run / "checkpoints" / read_manifest(run)["folder"]
    meta = json.loads((folder / "replay_buffer.json").read_text())
    meta["step"] = 199  # a buffer saved at another step
    (folder / "replay_buffer.json").write_text(json.dumps(meta))
    _rewrite_manifest(run)
    status, err = run_cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and "replay buffer of step 199, checkpoint 300" in err and one_line(err)
    _rewrite_manifest(run, num_timesteps=250)
    status, err = run_cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and "model of step 300, checkpoint 250" in err and one_line(err)


def test_a_crafted_replay_buffer_runs_no_code(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = copy_run(trained, root)
    folder = run / "checkpoints" / read_manifest(run)["folder"]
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
    status, err = run_cli(["train", "--resume", str(run), "--timesteps", "400"], capsys)
    assert status == 2 and "unreadable replay buffer" in err and one_line(err), err
    assert not marker.exists()


def test_sigterm_saves_a_checkpoint_that_resumes(root: Path) -> None:
    argv = tiny_argv(0, 5000, "--set=checkpoint_freq=100000", "--set=eval_freq=100000")
    proc = cli_process(argv, root)
    run = root / "md3qn" / "tiny_0"
    started = lambda: (run / "0.monitor.csv").is_file() and len(monitor_lengths(run)) >= 3  # noqa: E731
    wait_for(started, proc, 120)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "SIGTERM: checkpoint saved, continue with: tubeclimb train --resume" in err
    step = read_manifest(run)["num_timesteps"]  # periodic checkpoints never came due
    assert 0 < step < 5000
    assert len(monitor_lengths(run)) == read_manifest(run)["episodes"]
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
        "manifest.json",
        saved.folder.name,
    ]


# ----------------------------------------------------------------------------- item 4
def test_non_finite_parameters_stop_training_with_a_checkpoint(
    root: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A finite learning rate that passes validation and blows the weights up at once.
    status, err = run_cli(tiny_argv(0, 400, "--set=learning_rate=1e30"), capsys)
    assert status == 1 and one_line(err), err
    assert "training failed at step" in err and ("nan" in err or "not finite" in err)
    run = root / "md3qn" / "tiny_0"
    step = read_manifest(run)["num_timesteps"]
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
    status, err = run_cli(tiny_argv(0, 400, "--set=eval_freq=100000"), capsys)
    assert status == 1 and one_line(err), err
    assert "training failed at step 149: RuntimeError: no start region left" in err
    run = root / "md3qn" / "tiny_0"
    assert read_manifest(run)["num_timesteps"] == 149  # the failed step is not counted
    assert "RuntimeError" in (run / "error.log").read_text()


# ------------------------------------------------------------------- files that run no code
def test_a_crafted_model_file_runs_no_code(
    root: Path, trained: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import base64
    import pickle
    import zipfile

    run = copy_run(trained, root)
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
        return MaskableReplayBuffer(
            14, obs_space, act_space, device="cpu", n_envs=2, swing_slice=(0, 4)
        )

    rng = np.random.default_rng(0)
    for count, full in ((4, False), (11, True)):
        buffer = make()
        for _ in range(count):
            obs = rng.uniform(-1, 1, (2, 8)).astype(np.float32)
            masks = rng.random((2, 5)) < 0.5
            buffer.add(
                obs,
                obs[::-1].copy(),
                rng.integers(0, 5, (2, 1)),
                rng.random(2),
                rng.random(2) < 0.2,
                [{"action_mask": m} for m in masks],
            )
        assert buffer.full is full
        save_buffer(buffer, tmp_path, step=count * 2)
        with np.load(tmp_path / "replay_buffer.npz", allow_pickle=False) as data:
            assert data["observations"].shape == ((7 if full else 4), 2, 8)
            assert {
                "observations",
                "next_observations",
                "actions",
                "rewards",
                "dones",
                "timeouts",
                "legs",
                "next_action_masks",
            } <= set(data.files)
        restored = make()
        load_buffer(restored, tmp_path, step=count * 2)
        assert (restored.pos, restored.full) == (buffer.pos, buffer.full)
        for name in (
            "observations",
            "next_observations",
            "actions",
            "rewards",
            "dones",
            "legs",
            "next_action_masks",
        ):
            assert np.array_equal(getattr(restored, name), getattr(buffer, name)), name
        with pytest.raises(ConfigError, match="buffer of step"):
            load_buffer(make(), tmp_path, step=count * 2 + 1)
