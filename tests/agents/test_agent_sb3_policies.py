"""MD3QN's three SB3 policies (Mlp, Cnn, MultiInput) with every head flag, and SB3's
``predict`` contract against SB3's own ``DQN``."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import DQN
from stable_baselines3.common.envs import FakeImageEnv, SimpleMultiObsEnv
from stable_baselines3.common.torch_layers import CombinedExtractor, NatureCNN
from stable_baselines3.dqn.policies import CnnPolicy, MultiInputPolicy
from toy_env import ToyMaskedEnv

from tubeclimb.agents import MD3QN
from tubeclimb.agents.buffers import MaskableDictReplayBuffer, MaskableReplayBuffer
from tubeclimb.agents.policies import MD3QNCnnPolicy, MD3QNMultiInputPolicy

OFF = {"dueling": False, "double_q": False, "use_masking": False, "per_leg": False}


class FixedMask(gym.Wrapper):
    """``action_masks()`` forbids the same actions in every state; counts the forbidden ones
    taken."""

    def __init__(self, env: gym.Env, forbidden: list[int]) -> None:
        super().__init__(env)
        assert isinstance(env.action_space, spaces.Discrete)
        self.mask = np.ones(int(env.action_space.n), dtype=bool)
        self.mask[forbidden] = False
        self.invalid = 0

    def step(self, action: Any) -> Any:
        self.invalid += int(not self.mask[int(action)])
        return self.env.step(action)

    def action_masks(self) -> np.ndarray:
        return self.mask.copy()


def _image_env() -> FixedMask:
    return FixedMask(FakeImageEnv(screen_height=36, screen_width=36, discrete=True), [0, 2, 5])


def _dict_env() -> FixedMask:
    return FixedMask(SimpleMultiObsEnv(random_start=True), [1])


SMALL: dict[str, Any] = {
    "buffer_size": 300,
    "learning_starts": 40,
    "batch_size": 8,
    "seed": 0,
    "policy_kwargs": {"features_extractor_kwargs": {"features_dim": 16}},
}


@pytest.mark.parametrize(
    ("policy", "make_env", "policy_class", "sb3_class", "extractor", "buffer_class"),
    [
        ("CnnPolicy", _image_env, MD3QNCnnPolicy, CnnPolicy, NatureCNN, MaskableReplayBuffer),
        (
            "MultiInputPolicy",
            _dict_env,
            MD3QNMultiInputPolicy,
            MultiInputPolicy,
            CombinedExtractor,
            MaskableDictReplayBuffer,
        ),
    ],
)
def test_cnn_and_multi_input_policies_with_dueling_double_and_masks(
    policy: str,
    make_env: Any,
    policy_class: type,
    sb3_class: type,
    extractor: type,
    buffer_class: type,
) -> None:
    env = make_env()
    kwargs = dict(SMALL)
    if policy == "MultiInputPolicy":  # CombinedExtractor sizes its parts itself
        kwargs["policy_kwargs"] = {"features_extractor_kwargs": {"cnn_output_dim": 16}}
    model = MD3QN(policy, env, dueling=True, double_q=True, use_masking=True, **kwargs)
    assert isinstance(model.policy, policy_class) and isinstance(model.policy, sb3_class)
    assert isinstance(model.q_net.features_extractor, extractor)
    assert model.per_leg is False and model.q_net.q_net.dueling is True
    model.learn(120)
    assert model._n_updates > 0
    wrapped = env  # SB3 wraps it (Monitor, VecEnv, image transposition) and steps it
    assert wrapped.invalid == 0  # warm-up and training
    buffer = model.replay_buffer
    assert isinstance(buffer, buffer_class)
    stored = buffer.next_action_masks[: buffer.pos, 0]  # type: ignore[union-attr]
    ended = buffer.dones[: buffer.pos, 0] > 0
    assert (~ended).sum() > 0
    assert (stored[~ended] == wrapped.mask).all()  # every next state: the env's fixed mask
    assert stored[ended].all()  # after an episode end: all valid (see MD3QN._store_transition)
    obs, _ = make_env().reset(seed=1)
    action, _ = model.predict(obs, deterministic=True, action_masks=wrapped.mask)
    assert isinstance(action, np.ndarray) and action.shape == ()
    assert wrapped.mask[int(action)]
    # the masked dueling double target runs on these observations
    batch = buffer.sample(8)
    values = model.next_state_values(batch.next_observations, batch.next_action_masks)
    assert values.shape == (8, 1) and th.isfinite(values).all()


@pytest.mark.parametrize("policy", ["CnnPolicy", "MultiInputPolicy"])
def test_per_leg_needs_a_flat_observation(policy: str) -> None:
    env = _image_env() if policy == "CnnPolicy" else _dict_env()
    with pytest.raises(ValueError, match="per_leg networks need a flat Box") as error:
        MD3QN(policy, env, per_leg=True, **{**SMALL, "policy_kwargs": None})
    assert "\n" not in str(error.value)


def test_masked_dict_buffer_returns_each_row_with_its_own_mask() -> None:
    space = spaces.Dict({"a": spaces.Box(0, 100, (1,)), "b": spaces.Box(0, 1, (2,))})
    buffer = MaskableDictReplayBuffer(50, space, spaces.Discrete(4), n_envs=2)
    for row in range(20):
        obs = {"a": np.array([[row], [row + 50]], np.float32), "b": np.zeros((2, 2), np.float32)}
        masks = [np.arange(4) == row % 4, np.arange(4) != (row + 50) % 4]  # env 0: one valid
        buffer.add(
            obs,
            obs,
            np.zeros((2, 1)),
            np.zeros(2),
            np.zeros(2),
            [{"action_mask": m} for m in masks],
        )
    sample = buffer.sample(64)
    keys = sample.observations["a"][:, 0].long().numpy()
    expected = np.array([np.arange(4) == k % 4 if k < 50 else np.arange(4) != k % 4 for k in keys])
    assert np.array_equal(sample.next_action_masks.numpy(), expected)
    assert (keys < 50).any() and (keys >= 50).any()  # both envs were drawn


def test_predict_is_dqn_predict_with_the_flags_off() -> None:
    """A second implementation: SB3's DQN with the same seed, weights and random streams
    gives the same actions, for one observation and for a batch, greedy and epsilon-greedy;
    the same types and shapes; the state handed back."""
    dqn = DQN("MlpPolicy", ToyMaskedEnv(), seed=2)
    ours = MD3QN("MlpPolicy", ToyMaskedEnv(), seed=2, exploration_per_env=False, **OFF)
    rng = np.random.default_rng(0)
    single = rng.uniform(-1, 1, 22).astype(np.float32)
    batch = rng.uniform(-1, 1, (5, 22)).astype(np.float32)
    state = (np.zeros(3),)
    runs = []
    for model in (dqn, ours):
        model.exploration_rate = 0.5
        np.random.seed(11)
        model.action_space.seed(11)
        out = []
        for step in range(60):
            obs = single if step % 2 else batch
            action, returned = model.predict(obs, state=state, deterministic=step % 3 == 0)
            assert returned is state
            out.append(action)
        runs.append(out)
    for a, b in zip(*runs, strict=True):
        assert type(a) is type(b) is np.ndarray
        assert a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
    assert {a.shape for a in runs[1]} == {(), (5,)}


def test_one_epsilon_coin_per_batch_without_exploration_per_env() -> None:
    """DQN's rule: a batch explores as a whole or not at all (greedy rows all agree here,
    since the observations are equal)."""
    model = MD3QN("MlpPolicy", ToyMaskedEnv(), seed=0, exploration_per_env=False, **OFF)
    model.exploration_rate = 0.5
    obs = np.zeros((200, 22), dtype=np.float32)
    greedy, _ = model.predict(obs, deterministic=True)
    outcomes = set()
    for _ in range(30):
        actions, _ = model.predict(obs)
        outcomes.add(bool(np.array_equal(actions, greedy)))
        if not np.array_equal(actions, greedy):
            assert (actions != greedy).sum() > 100  # the whole batch drew random actions
    assert outcomes == {True, False}
