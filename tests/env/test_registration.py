"""The envs are usable through gymnasium's and SB3's own tools by their plain ids.

``import tubeclimb`` registers them (checked in a fresh interpreter, where nothing else could
have), SB3's ``SubprocVecEnv`` workers find the plain id, and ``gymnasium.make_vec`` batches
the infos in both of its modes.
"""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import entry_points

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import SubprocVecEnv

import tubeclimb
from tubeclimb.config.base import PROJECT_ROOT

TASK_NAMES = sorted(p.stem for p in (PROJECT_ROOT / "envs" / "tasks").glob("*.yaml"))


def test_import_tubeclimb_registers_every_task_in_a_fresh_interpreter() -> None:
    script = (
        "import gymnasium, tubeclimb, sys\n"
        "ids = sorted(k for k in gymnasium.registry if k.startswith('TubeClimb'))\n"
        "print(' '.join(ids))\n"
        "print('tubeclimb.env' in sys.modules)\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True
    )
    ids, env_imported = done.stdout.split("\n")[:2]
    assert ids.split() == sorted(["TubeClimb-v0", *(f"TubeClimb-{n}-v0" for n in TASK_NAMES)])
    assert env_imported == "False"  # registration records entry points, nothing heavier


def test_gymnasium_entry_point_is_declared() -> None:
    plugins = {ep.name: ep.value for ep in entry_points(group="gymnasium.envs")}
    assert plugins.get("tubeclimb") == "tubeclimb:register_envs"
    assert tubeclimb.register_envs() == tubeclimb.REGISTERED_IDS  # idempotent


def _random_masked_actions(masks: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.choice(np.flatnonzero(m)) if m.any() else 0 for m in masks])


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_with_four_envs(mode: str) -> None:
    envs = gym.make_vec("TubeClimb-tiny-v0", num_envs=4, vectorization_mode=mode)
    try:
        obs, info = envs.reset(seed=3)
        assert obs.shape == (4, *envs.single_observation_space.shape)
        rng = np.random.default_rng(3)
        finished = 0
        moved = 0
        for _ in range(40):
            obs, reward, terminated, truncated, info = envs.step(
                _random_masked_actions(info["action_mask"], rng)
            )
            assert reward.shape == (4,) and np.all(np.isfinite(reward))
            bases = [state["base"] for state in envs.get_attr("state")]
            for k in np.flatnonzero(info.get("_base_trajectory", np.zeros(4, bool))):
                # Each env's own trajectory, of its own length, ending where its base now is.
                path = np.asarray(info["base_trajectory"][k], dtype=float)
                assert path.ndim == 2 and path.shape[1] == 2 and len(path) >= 2
                assert np.allclose(path[-1], bases[k])
                moved += 1
            finished += int(np.sum(terminated | truncated))
        assert moved > 0 and finished > 0
    finally:
        envs.close()


def test_plain_id_in_subproc_vec_env_workers() -> None:
    """SB3's default start method on Linux is forkserver: its workers start from a fresh
    interpreter, where only the ``tubeclimb`` preload can have registered the id."""
    venv = SubprocVecEnv(
        [lambda: gym.make("TubeClimb-tiny-v0") for _ in range(2)], start_method="forkserver"
    )
    try:
        obs = venv.reset()
        assert obs.shape == (2, *venv.observation_space.shape)
        masks = venv.env_method("action_masks")
        assert all(m.any() for m in masks)
        assert venv.get_attr("spec")[0].id == "TubeClimb-tiny-v0"
    finally:
        venv.close()
