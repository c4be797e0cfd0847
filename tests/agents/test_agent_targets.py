"""Bootstrap targets and greedy / random choice against small Q tables computed by hand."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from sb3_contrib.common.maskable.evaluation import evaluate_policy
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv
from torch import nn
from toy_env import ToyMaskedEnv

from tubeclimb.agents import MD3QN, VARIANTS
from tubeclimb.agents.buffers import MaskableReplayBuffer


class FixedQ(nn.Module):
    """Stands in for a Q-network: returns the same table whatever the batch contains."""

    def __init__(self, table: list[list[float]]) -> None:
        super().__init__()
        self.table = th.tensor(table)

    def forward(self, obs: th.Tensor) -> th.Tensor:
        return self.table[: obs.shape[0]].clone()


ONLINE = [
    [1.0, 9.0, 3.0, 0.0, 0.0, 0.0],
    [5.0, 2.0, 8.0, 0.0, 0.0, 0.0],
    [4.0, 4.0, 4.0, 4.0, 4.0, 4.0],
]
TARGET = [
    [10.0, 20.0, 5.0, 0.0, 0.0, 0.0],
    [40.0, 50.0, 60.0, 0.0, 0.0, 0.0],
    [70.0, 80.0, 90.0, 0.0, 0.0, 0.0],
]
MASKS = [
    [True, False, True, False, False, False],
    [True, True, False, False, False, False],
    [False] * 6,
]

# Worked by hand from the tables above.
#  double + mask: online argmax among valid: row0 -> 2 (3 > 1), row1 -> 0 (5 > 2); target 5, 40;
#                 row2 has no valid action -> 0.
#  double, no mask: online argmax 1, 2, 0 -> target 20, 60, 70.
#  mask, no double: target max among valid: max(10, 5) = 10, max(40, 50) = 50, dead end 0.
#  vanilla: target max 20, 60, 90.
EXPECTED = {
    (True, True): [5.0, 40.0, 0.0],
    (True, False): [20.0, 60.0, 70.0],
    (False, True): [10.0, 50.0, 0.0],
    (False, False): [20.0, 60.0, 90.0],
}


def _model(**flags: object) -> MD3QN:
    return MD3QN("MlpPolicy", ToyMaskedEnv(), buffer_size=100, learning_starts=0, seed=0, **flags)


def _set_linear_q(network: nn.Module, table: list[list[float]]) -> None:
    """Make a single-network, non-dueling, hidden-layer-free Q-network output ``table[i]``
    for the observation ``e_i`` (the i-th unit vector): weight column i is row i."""
    out = network.q_net.out  # type: ignore[union-attr]
    with th.no_grad():
        out.weight.zero_()
        out.bias.zero_()
        out.weight[:, : len(table)] = th.tensor(table).T


@pytest.mark.parametrize(("double_q", "use_masking"), list(EXPECTED))
def test_next_state_values_by_hand(double_q: bool, use_masking: bool) -> None:
    model = _model(
        double_q=double_q,
        use_masking=use_masking,
        dueling=False,
        per_leg=False,
        policy_kwargs={"net_arch": []},
    )
    _set_linear_q(model.q_net, ONLINE)
    _set_linear_q(model.q_net_target, TARGET)
    next_obs = th.eye(22)[:3]
    with th.no_grad():  # the tables are what the networks compute
        assert model.q_net(next_obs).tolist() == ONLINE
        assert model.q_net_target(next_obs).tolist() == TARGET
    values = model.next_state_values(next_obs, th.tensor(MASKS))
    assert values.shape == (3, 1)
    assert values.squeeze(1).tolist() == EXPECTED[(double_q, use_masking)]


def test_train_target_with_dead_end_next_states_is_reward_and_finite() -> None:
    """Every next state a dead end: target = r exactly, no NaN from -inf * 0."""
    model = _model(gamma=0.9, batch_size=8, learning_rate=1e-3)
    model.set_logger(Logger(folder=None, output_formats=[]))
    buffer = model.replay_buffer
    assert isinstance(buffer, MaskableReplayBuffer)
    obs = np.zeros((1, 22), dtype=np.float32)
    obs[0, 12] = 1.0
    for i in range(8):
        infos = [{"action_mask": np.zeros(6, dtype=bool)}]
        buffer.add(obs, obs, np.array([i % 6]), np.array([float(i)]), np.array([0.0]), infos)
    captured: dict[str, th.Tensor] = {}
    original = model.next_state_values

    def spy(*args: object) -> th.Tensor:
        captured["values"] = original(*args)  # type: ignore[arg-type]
        return captured["values"]

    model.next_state_values = spy  # type: ignore[method-assign]
    model.train(gradient_steps=3, batch_size=8)
    assert th.equal(captured["values"], th.zeros(8, 1))
    assert all(th.isfinite(p).all() for p in model.policy.parameters())


def _with_fixed_policy_q(model: MD3QN, table: list[float], batch: int) -> None:
    fixed = FixedQ([table] * batch)
    model.policy.q_net.forward = fixed.forward  # type: ignore[method-assign]


def test_greedy_choice_is_masked_argmax() -> None:
    model = _model()
    _with_fixed_policy_q(model, [9.0, 1.0, 7.0, 3.0, 8.0, 2.0], 2)
    obs = np.zeros((2, 22), dtype=np.float32)
    masks = np.array([[False, True, True, True, False, True], [False] * 5 + [True]])
    actions, _ = model.predict(obs, deterministic=True, action_masks=masks)
    assert actions.tolist() == [2, 5]
    unmasked = _model(use_masking=False)
    _with_fixed_policy_q(unmasked, [9.0, 1.0, 7.0, 3.0, 8.0, 2.0], 2)
    actions, _ = unmasked.predict(obs, deterministic=True, action_masks=masks)
    assert actions.tolist() == [0, 0]  # an unmasked agent ignores the masks


def test_single_observation_predict_returns_a_scalar_action() -> None:
    model = _model()
    _with_fixed_policy_q(model, [9.0, 1.0, 7.0, 3.0, 8.0, 2.0], 1)
    mask = np.array([False, True, True, True, False, True])
    action, _ = model.predict(np.zeros(22, dtype=np.float32), deterministic=True, action_masks=mask)
    assert action.shape == () and int(action) == 2


def test_random_choice_only_among_valid_actions() -> None:
    model = _model()
    model.exploration_rate = 1.0
    obs = np.zeros((50, 22), dtype=np.float32)
    masks = np.zeros((50, 6), dtype=bool)
    masks[:, [1, 4]] = True
    seen = set()
    for _ in range(10):
        actions, _ = model.predict(obs, action_masks=masks)
        seen.update(actions.tolist())
    assert seen == {1, 4}


def test_epsilon_coin_is_drawn_per_environment() -> None:
    model = _model()
    _with_fixed_policy_q(model, [0.0, 0.0, 0.0, 9.0, 0.0, 0.0], 400)
    model.exploration_rate = 0.5
    obs = np.zeros((400, 22), dtype=np.float32)
    masks = np.ones((400, 6), dtype=bool)
    actions, _ = model.predict(obs, action_masks=masks)
    not_greedy = int((actions != 3).sum())
    # each row explores with p = 0.5 and then misses action 3 with p = 5/6: about 167 of 400.
    # One coin for the batch (SB3) would give 0 or about 333.
    assert 120 < not_greedy < 215


def test_vectorised_warm_up_training_and_evaluation_take_no_invalid_action() -> None:
    envs = [ToyMaskedEnv(size=5, n_blocked=6, max_steps=20) for _ in range(2)]
    vec = DummyVecEnv([lambda e=e: e for e in envs])
    model = MD3QN(
        "MlpPolicy",
        vec,
        learning_starts=300,
        buffer_size=2000,
        batch_size=16,
        target_update_interval=2,
        seed=1,
    )
    model.learn(900)
    assert model.num_timesteps >= 900
    assert [e.invalid_actions_taken for e in envs] == [0, 0]
    eval_env = ToyMaskedEnv(size=5, n_blocked=6, max_steps=20)
    evaluate_policy(model, Monitor(eval_env), n_eval_episodes=10)
    model.exploration_rate = 1.0  # stochastic evaluation explores among valid actions only
    evaluate_policy(model, Monitor(eval_env), n_eval_episodes=10, deterministic=False)
    assert eval_env.invalid_actions_taken == 0
    # the same settings without masks do take invalid actions: the check above can fail
    envs_unmasked = [ToyMaskedEnv(size=5, n_blocked=6, max_steps=20) for _ in range(2)]
    vec2 = DummyVecEnv([lambda e=e: e for e in envs_unmasked])
    flags = {**VARIANTS["d3qn"]}
    MD3QN(
        "MlpPolicy",
        vec2,
        learning_starts=300,
        buffer_size=2000,
        target_update_interval=2,
        seed=1,
        **flags,
    ).learn(300)
    assert sum(e.invalid_actions_taken for e in envs_unmasked) > 0


def test_buffer_next_masks_match_the_next_observation_flags() -> None:
    env = ToyMaskedEnv(size=5, n_blocked=6, max_steps=20)
    model = MD3QN("MlpPolicy", env, learning_starts=100, buffer_size=1000, seed=2)
    model.learn(300)
    buffer = model.replay_buffer
    assert isinstance(buffer, MaskableReplayBuffer)
    n = buffer.pos
    flags = buffer.next_observations[:n, 0, 16:] > 0.5  # the toy env puts the flags in obs
    assert np.array_equal(buffer.next_action_masks[:n, 0], flags)
    assert buffer.dones[:n].sum() > 0  # terminal transitions were checked too


def test_buffer_without_mask_in_info_fails_loudly() -> None:
    model = _model()
    obs = np.zeros((1, 22), dtype=np.float32)
    with pytest.raises(KeyError, match="action_mask"):
        model.replay_buffer.add(obs, obs, np.array([0]), np.array([0.0]), np.array([0.0]), [{}])  # type: ignore[union-attr]
