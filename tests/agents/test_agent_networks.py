"""Q-head: dueling aggregation, per-leg routing and gradients, shared trunk, SB3 parity."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.dqn.policies import QNetwork
from torch import nn

from tubeclimb.agents.networks import LegGroups, LegQHead, StackedLinear
from tubeclimb.agents.policies import MaskedQNetwork


def test_stacked_linear_copies_are_separate_maps() -> None:
    th.manual_seed(0)
    layer = StackedLinear(3, 4, 2)
    x = th.randn(3, 5, 4)
    out = layer(x)
    assert out.shape == (3, 5, 2)
    for k in range(3):
        expected = x[k] @ layer.weight[k] + layer.bias[k, 0]
        assert th.allclose(out[k], expected, atol=1e-6)
        assert th.allclose(layer.copy_forward(k, x[k]), expected, atol=1e-6)


def test_stacked_linear_initialised_like_nn_linear() -> None:
    th.manual_seed(0)
    layer = StackedLinear(4, 100, 50)
    bound = 1.0 / np.sqrt(100)
    assert layer.weight.abs().max() <= bound
    assert layer.weight.abs().max() > 0.9 * bound  # uniform, not a narrower distribution


def test_leg_groups_pack_and_unpack_round_trip() -> None:
    legs = th.tensor([2, 0, 2, 3, 2, 0])
    groups = LegGroups(legs, 4)
    x = th.arange(12.0).reshape(6, 2)
    packed = groups.pack(x)
    assert packed.shape == (4, 3, 2)  # leg 2 has the most rows: 3
    assert packed[1].abs().sum() == 0  # no row of leg 1: padding only
    assert packed[2, :3].tolist() == [[0.0, 1.0], [4.0, 5.0], [8.0, 9.0]]  # rows 0, 2, 4 in order
    assert th.equal(groups.unpack(packed), x)


def _identity_dueling_head() -> LegQHead:
    """Empty trunk and identity output layer, so the head's raw output is the features."""
    head = LegQHead(4, 3, [], nn.ReLU, dueling=True, n_legs=1, share_trunk=False)
    with th.no_grad():
        head.out.weight.copy_(th.eye(4))
        head.out.bias.zero_()
    return head


def test_dueling_aggregation_by_hand() -> None:
    head = _identity_dueling_head()
    # V = 2, A = (1, 3, 5), mean A = 3 -> Q = 2 + A - 3 = (0, 2, 4)
    features = th.tensor([[2.0, 1.0, 3.0, 5.0], [0.0, -1.0, 1.0, 0.0]])
    q = head(features, None)
    assert q.tolist() == [[0.0, 2.0, 4.0], [-1.0, 1.0, 0.0]]


def _leg_by_hand(head: LegQHead, k: int, x: th.Tensor) -> th.Tensor:
    first, out = head.trunk[0], head.out
    return th.tanh(x @ first.weight[k] + first.bias[k, 0]) @ out.weight[k] + out.bias[k, 0]


def test_per_leg_routing_uses_the_swing_leg_network_only() -> None:
    th.manual_seed(1)
    head = LegQHead(5, 3, [8], nn.Tanh, dueling=False, n_legs=4, share_trunk=False)
    x = th.randn(7, 5)
    legs = th.tensor([0, 1, 2, 3, 2, 0, 2])
    q = head(x, legs)
    for b, k in enumerate(legs.tolist()):
        expected = _leg_by_hand(head, k, x[b])
        assert th.allclose(q[b], expected, atol=1e-6)
        assert th.allclose(head(x[b : b + 1], legs[b : b + 1])[0], expected, atol=1e-6)
    with th.no_grad():  # changing leg 1's network changes only the rows of leg 1
        head.out.bias[1] += 10.0
    changed = (head(x, legs) != q).any(dim=1)
    assert changed.tolist() == [k == 1 for k in legs.tolist()]


def test_leg_gradients_come_from_their_own_rows_only() -> None:
    head = LegQHead(5, 3, [8], nn.ReLU, dueling=True, n_legs=4, share_trunk=False)
    head(th.randn(6, 5), th.tensor([0, 0, 2, 2, 2, 0])).sum().backward()
    for layer in (head.trunk[0], head.out):
        touched = [bool(layer.weight.grad[k].abs().sum() > 0) for k in range(4)]
        assert touched == [True, False, True, False]


def test_shared_trunk_has_one_trunk_and_per_leg_outputs() -> None:
    th.manual_seed(2)
    head = LegQHead(5, 3, [8, 8], nn.ReLU, dueling=True, n_legs=4, share_trunk=True)
    assert isinstance(head.trunk[0], nn.Linear) and isinstance(head.out, StackedLinear)
    x, legs = th.randn(5, 5), th.tensor([3, 1, 0, 1, 2])
    q = head(x, legs)
    hidden = head.trunk(x)
    for b, k in enumerate(legs.tolist()):
        raw = head.out.copy_forward(k, hidden[b : b + 1])
        assert th.allclose(q[b : b + 1], raw[:, :1] + raw[:, 1:] - raw[:, 1:].mean(), atol=1e-6)


def _obs_space(n_actions: int) -> spaces.Box:
    return spaces.Box(-1.0, 1.0, shape=(16 + n_actions,), dtype=np.float32)


def test_single_plain_network_is_sb3_qnetwork() -> None:
    space, actions = _obs_space(5), spaces.Discrete(5)
    th.manual_seed(7)
    ours = MaskedQNetwork(space, actions, FlattenExtractor(space), 21, dueling=False, per_leg=False)
    th.manual_seed(7)
    sb3 = QNetwork(space, actions, FlattenExtractor(space), 21)
    obs = th.rand(9, 21)
    assert th.equal(ours(obs), sb3(obs))


def test_masked_q_network_routes_on_the_observation_one_hot() -> None:
    space = _obs_space(5)
    net = MaskedQNetwork(space, spaces.Discrete(5), FlattenExtractor(space), 21, per_leg=True)
    obs = th.zeros(4, 21)
    obs[th.arange(4), 12 + th.tensor([3, 0, 2, 1])] = 1.0
    assert net.swing_leg(obs).tolist() == [3, 0, 2, 1]
    moved = MaskedQNetwork(
        space, spaces.Discrete(5), FlattenExtractor(space), 21, swing_slice=(0, 4)
    )
    obs2 = th.zeros(1, 21)
    obs2[0, 2] = 1.0
    assert moved.swing_leg(obs2).tolist() == [2]


def test_bad_swing_slice_is_rejected() -> None:
    space = _obs_space(5)
    with pytest.raises(ValueError, match="swing_slice"):
        MaskedQNetwork(space, spaces.Discrete(5), FlattenExtractor(space), 21, swing_slice=(19, 23))
