"""Issue 8, item 2: a run killed (SIGKILL) or stopped (SIGTERM) and resumed ends with the same
artefacts as one that was never interrupted, bit for bit: final and best weights, evaluation
arrays, monitor rows (but their wall times) and replay buffer."""

from __future__ import annotations

import io
import json
import os
import random
import signal
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch as th
from tiny_runs import cli_process, monitor_lengths, read_manifest, tiny_argv, wait_for

from tubeclimb.cli import main
from tubeclimb.experiments.rng_state import EpisodeRecorder, capture, load_state, save_state
from tubeclimb.experiments.train import TrainingInterrupted, train

STEPS = 300


def _tensors(model_zip: Path) -> dict[str, np.ndarray]:
    with zipfile.ZipFile(model_zip) as archive:
        state = th.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)
    return {name: tensor.numpy() for name, tensor in state.items()}


def _arrays(npz: Path) -> dict[str, np.ndarray]:
    with np.load(npz, allow_pickle=False) as data:
        return {name: data[name] for name in data.files}


def _monitor_rows(run: Path) -> list[list[str]]:
    """The rows of ``0.monitor.csv`` without their wall time (column ``t``)."""
    lines = (run / "0.monitor.csv").read_text().splitlines()
    header = lines[1].split(",")
    keep = [i for i, name in enumerate(header) if name != "t"]
    return [[row.split(",")[i] for i in keep] for row in lines[1:]]


# The landability memo is a translation-invariant cache: an entry holds the targets of the state
# that filled it first, relative to its swing foot, so a table read from it can differ from a
# fresh one in the last bits (~1e-13 mm). A resumed process starts with a cold memo, so float64
# metrics of evaluation episodes (mm) can differ at that level while every action, weight and
# count is bit-identical. Evaluation metrics are therefore compared to 1e-9 (mm or ratio).
METRIC_ATOL = 1e-9


def _assert_same_arrays(
    left: dict[str, np.ndarray], right: dict[str, np.ndarray], what: str, atol: float = 0.0
) -> None:
    assert left.keys() == right.keys(), what
    for name in left:
        assert left[name].dtype == right[name].dtype, (what, name)
        if atol and left[name].dtype.kind == "f":  # metrics undefined in an evaluation: NaN
            close = np.allclose(left[name], right[name], rtol=0.0, atol=atol, equal_nan=True)
            assert close, (what, name)
            continue
        nan = left[name].dtype.kind in "fc"
        assert np.array_equal(left[name], right[name], equal_nan=nan), (what, name)


def _assert_same_run(run: Path, whole: Path, how: str) -> None:
    for model in ("final_model.zip", "best_model.zip"):
        _assert_same_arrays(_tensors(run / model), _tensors(whole / model), f"{how}: {model}")
    _assert_same_arrays(
        _arrays(run / "evaluations.npz"),
        _arrays(whole / "evaluations.npz"),
        f"{how}: evaluations.npz",
        atol=METRIC_ATOL,
    )
    assert _monitor_rows(run) == _monitor_rows(whole), how
    done, ref = read_manifest(run), read_manifest(whole)
    assert done["num_timesteps"] == ref["num_timesteps"] == STEPS
    assert done["episodes"] == ref["episodes"]
    _assert_same_arrays(
        _arrays(run / "checkpoints" / done["folder"] / "replay_buffer.npz"),
        _arrays(whole / "checkpoints" / ref["folder"] / "replay_buffer.npz"),
        f"{how}: replay buffer",
    )


def test_stopped_resumed_killed_and_resumed_again_matches_an_uninterrupted_run_exactly(
    root: Path, trained: Path
) -> None:
    """One run stopped by SIGTERM after its first checkpoint, resumed, killed by SIGKILL at a
    random step after its next checkpoint, resumed again: its artefacts are those of
    ``trained`` (the session's uninterrupted 300-step run, seed 0), bit for bit."""
    run = root / "md3qn" / "tiny_0"
    proc = cli_process(tiny_argv(0, STEPS), root)
    wait_for(lambda: (run / "checkpoints" / "manifest.json").is_file(), proc, 120)
    proc.send_signal(signal.SIGTERM)  # saved at the next step boundary
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    stopped_at = read_manifest(run)["num_timesteps"]
    assert 100 <= stopped_at < STEPS and read_manifest(run)["exact"]

    proc = cli_process(["train", "--resume", str(run), "--no-progress"], root)
    wait_for(lambda: read_manifest(run)["num_timesteps"] > stopped_at, proc, 120)
    episodes = len(monitor_lengths(run))
    extra = random.Random().randint(0, 4)  # the kill lands at any step after a checkpoint
    deadline = time.monotonic() + 60
    while len(monitor_lengths(run)) < episodes + extra and proc.poll() is None:
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.02)
    proc.kill()  # SIGKILL: no handler runs
    proc.communicate()
    killed_at = read_manifest(run)["num_timesteps"]
    assert stopped_at < killed_at <= STEPS and read_manifest(run)["exact"]
    if killed_at < STEPS:  # else the kill came after the end
        assert main(["train", "--resume", str(run), "--no-progress"]) == 0
    _assert_same_run(run, trained, f"stopped at {stopped_at}, killed after {killed_at}")


def test_the_resume_state_is_plain_json_and_arrays(tmp_path: Path, root: Path) -> None:
    """The state holds no pickle: JSON and an npz that loads with ``allow_pickle=False``."""
    from tubeclimb.config.agent import load_agent_config
    from tubeclimb.experiments.envs import make_train_env, resolve_env
    from tubeclimb.experiments.factory import build_model

    cfg = load_agent_config("md3qn", ["replay_size=100", "learning_starts=10"])
    env = make_train_env(resolve_env("tiny"), 1, 3, None)
    recorders = [EpisodeRecorder(e) for e in env.envs]
    env.envs = recorders  # type: ignore[assignment]
    model = build_model(cfg, env, 3)
    model.learn(30)
    state = capture(model, recorders, exact=True)
    save_state(state, tmp_path)
    json.loads((tmp_path / "resume_state.json").read_text())
    loaded = load_state(tmp_path)
    assert loaded.exact and loaded.data == json.loads(json.dumps(state.data))
    _assert_same_arrays(loaded.arrays, state.arrays, "state arrays")
    assert len(loaded.data["envs"][0]["actions"]) == len(recorders[0].actions)
    env.close()


def test_maskable_ppo_stopped_and_resumed_matches_an_uninterrupted_run(
    root: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On-policy: checkpoints (and the save of a stop) land between rollouts, after the
    update; the resumed run is then the uninterrupted one."""
    from tubeclimb.env import TubeClimbEnv

    overrides = ["n_steps=64", "batch_size=32", "n_epochs=2", "eval_freq=128", "checkpoint_freq=64"]

    def run(name: str) -> Path:
        train(
            "maskable_ppo",
            "tiny",
            seed=0,
            timesteps=256,
            overrides=overrides,
            progress_bar=False,
            runs_root=root / name,
        )
        return root / name / "maskable_ppo" / "tiny_0"

    whole = run("whole")
    original = TubeClimbEnv.step
    calls = {"n": 0, "at": random.Random().randint(70, 180)}

    def step_then_sigterm(self: TubeClimbEnv, action: int) -> object:
        calls["n"] += 1
        if calls["n"] == calls["at"]:
            os.kill(os.getpid(), signal.SIGTERM)
        return original(self, action)

    monkeypatch.setattr(TubeClimbEnv, "step", step_then_sigterm)
    with pytest.raises(TrainingInterrupted):
        run("stopped")
    monkeypatch.setattr(TubeClimbEnv, "step", original)
    stopped = root / "stopped" / "maskable_ppo" / "tiny_0"
    manifest = read_manifest(stopped)
    assert manifest["exact"] and manifest["num_timesteps"] % 64 == 0, manifest
    assert 0 < manifest["num_timesteps"] < 256
    train("", "", resume=stopped, progress_bar=False)
    for model in ("final_model.zip", "best_model.zip"):
        _assert_same_arrays(_tensors(stopped / model), _tensors(whole / model), model)
    _assert_same_arrays(
        _arrays(stopped / "evaluations.npz"),
        _arrays(whole / "evaluations.npz"),
        "evaluations.npz",
        atol=METRIC_ATOL,
    )
    assert _monitor_rows(stopped) == _monitor_rows(whole)


def test_an_episode_in_progress_is_rebuilt_from_its_start_and_actions(root: Path) -> None:
    """The recorder's state replays on a fresh env: same observation, same next steps."""
    from tubeclimb.experiments.envs import resolve_env
    from tubeclimb.experiments.rng_state import _from_json

    target = resolve_env("tiny")
    first = EpisodeRecorder(target.make())
    first.reset(seed=5)
    for _ in range(3):  # later episodes start from the generator, not from a seed
        done = False
        while not done:
            _, _, terminated, truncated, _ = first.step(
                int(np.flatnonzero(first.unwrapped.action_masks())[0])
            )
            done = terminated or truncated
        obs, _ = first.reset()
    for _ in range(2):
        obs, *_ = first.step(int(np.flatnonzero(first.unwrapped.action_masks())[-1]))
    saved = json.loads(json.dumps(first.state()))
    assert saved["start"]["seed"] is None and len(saved["actions"]) == 2
    second = EpisodeRecorder(target.make())
    actions = [np.asarray(a["value"], dtype=a["dtype"])[()] for a in saved["actions"]]
    second.arm(_from_json(saved["start"]), actions)
    rebuilt, _ = second.reset(seed=123)  # the seed a VecEnv may pass is ignored
    assert np.array_equal(rebuilt, obs)
    action = int(np.flatnonzero(first.unwrapped.action_masks())[0])
    assert np.array_equal(first.step(action)[0], second.step(action)[0])
    first.close()
    second.close()
