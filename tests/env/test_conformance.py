"""gymnasium and stable-baselines3 conformance, and MaskablePPO training as the env is."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np

import tubeclimb.env as tenv
from tubeclimb.env import MASK_SLICE, SWING_ONEHOT, TubeClimbEnv


def test_gymnasium_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    env = TubeClimbEnv("tiny")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


def test_sb3_check_env_survives_random_unmasked_actions() -> None:
    from stable_baselines3.common.env_checker import check_env

    env = TubeClimbEnv("tiny")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, warn=False)
    # check_env steps random actions ignoring masks; invalid ones end the episode.
    env.reset(seed=0)
    bad = int(np.flatnonzero(~env.action_masks())[0])
    before = env.state
    obs, r, term, trunc, info = env.step(bad)
    assert term and not trunc and info["termination_reason"] == "invalid_action"
    assert r == -env.task.reward.invalid_action_penalty
    assert info["episode_metrics"]["invalid_actions"] == 1
    assert np.array_equal(env.state["feet_ij"], before["feet_ij"])
    assert np.array_equal(env.state["base"], before["base"])


def test_registered_ids_make_envs() -> None:
    assert "TubeClimb-v0" in tenv.REGISTERED_IDS
    env = gym.make("TubeClimb-tiny-v0")
    obs, info = env.reset(seed=1)
    assert obs.shape == env.observation_space.shape
    env2 = gym.make("TubeClimb-v0", config="envs/tasks/tiny.yaml")
    assert env2.observation_space.shape == env.observation_space.shape


def test_observation_layout() -> None:
    env = TubeClimbEnv("tiny")
    obs, info = env.reset(seed=4)
    assert np.array_equal(obs[MASK_SLICE], info["action_mask"].astype(np.float32))
    assert obs[SWING_ONEHOT].tolist() == [1.0, 0.0, 0.0, 0.0]
    mask = env.action_masks()
    obs, *_, info = env.step(int(np.flatnonzero(mask)[0]))
    assert obs[SWING_ONEHOT].tolist() == [0.0, 1.0, 0.0, 0.0]
    assert np.array_equal(obs[MASK_SLICE] > 0.5, info["action_mask"])
    assert env.observation_space.contains(obs)
    # goal relative to the base, base frame (yaw 0), in pitches
    st = env.state
    assert np.allclose(obs[0:2], (st["goal"] - st["base"]) / env.pitch, atol=1e-5)


def test_maskable_ppo_trains_without_invalid_actions() -> None:
    from sb3_contrib import MaskablePPO
    from stable_baselines3.common.callbacks import BaseCallback

    class CountInvalid(BaseCallback):
        invalid = 0
        steps = 0

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                self.steps += 1
                self.invalid += info.get("termination_reason") == "invalid_action"
            return True

    env = TubeClimbEnv("tiny")
    model = MaskablePPO(
        "MlpPolicy",
        env,
        n_steps=256,
        batch_size=64,
        n_epochs=2,
        seed=0,
        policy_kwargs={"net_arch": [64, 64]},
        device="cpu",
    )
    cb = CountInvalid()
    model.learn(total_timesteps=2048, callback=cb)
    assert cb.steps >= 2048
    assert cb.invalid == 0
