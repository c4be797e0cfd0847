"""Q-head: dueling aggregation, per-leg routing and gradients, shared trunk, SB3 parity."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.dqn.policies import QNetwork
from torch import nn

from tubeclimb.agents.networks import LegQHead
from tubeclimb.agents.policies import MaskedQNetwork


def test_leg_networks_are_separate_mlps_built_like_nn_linear() -> None:
    th.manual_seed(0)
    head = LegQHead(100, 50, [64, 64], nn.ReLU, dueling=True, n_legs=4, share_trunk=False)
    assert len(head.legs) == 4
    shapes = [tuple(p.shape) for p in head.legs[0].parameters()]
    assert shapes == [(64, 100), (64,), (64, 64), (64,), (51, 64), (51,)]  # V + 50 advantages
    first = [leg[0].weight for leg in head.legs]
    assert all(w.data_ptr() != first[0].data_ptr() for w in first[1:])  # own storage each
    bound = 1.0 / np.sqrt(100)
    assert max(float(w.detach().abs().max()) for w in first) <= bound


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
    first, out = head.legs[k][0], head.legs[k][2]
    return th.tanh(x @ first.weight.T + first.bias) @ out.weight.T + out.bias


def test_per_leg_routing_uses_the_swing_leg_network_only() -> None:
    th.manual_seed(1)
    head = LegQHead(5, 3, [8], nn.Tanh, dueling=False, n_legs=4, share_trunk=False)
    x = th.randn(7, 5)
    legs = np.array([0, 1, 2, 3, 2, 0, 2])
    q = head(x, legs)
    for b, k in enumerate(legs.tolist()):
        expected = _leg_by_hand(head, k, x[b])
        assert th.allclose(q[b], expected, atol=1e-6)
        assert th.allclose(head(x[b : b + 1], legs[b : b + 1])[0], expected, atol=1e-6)
    with th.no_grad():  # changing leg 1's network changes only the rows of leg 1
        head.legs[1][2].bias += 10.0
    changed = (head(x, legs) != q).any(dim=1)
    assert changed.tolist() == [k == 1 for k in legs.tolist()]


def test_leg_gradients_come_from_their_own_rows_only() -> None:
    head = LegQHead(5, 3, [8], nn.ReLU, dueling=True, n_legs=4, share_trunk=False)
    head(th.randn(6, 5), np.array([0, 0, 2, 2, 2, 0])).sum().backward()
    touched = [head.legs[k][0].weight.grad is not None for k in range(4)]
    assert touched == [True, False, True, False]  # untouched legs: no gradient at all


def test_shared_trunk_has_one_trunk_and_per_leg_outputs() -> None:
    th.manual_seed(2)
    head = LegQHead(5, 3, [8, 8], nn.ReLU, dueling=True, n_legs=4, share_trunk=True)
    assert isinstance(head.trunk[0], nn.Linear)
    assert all(len(leg) == 1 and isinstance(leg[0], nn.Linear) for leg in head.legs)
    x, legs = th.randn(5, 5), np.array([3, 1, 0, 1, 2])
    q = head(x, legs)
    hidden = head.trunk(x)
    for b, k in enumerate(legs.tolist()):
        raw = head.legs[k](hidden[b : b + 1])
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
    assert net.swing_legs_on_host(obs).tolist() == [3, 0, 2, 1]
    moved = MaskedQNetwork(
        space, spaces.Discrete(5), FlattenExtractor(space), 21, swing_slice=(0, 4)
    )
    obs2 = th.zeros(1, 21)
    obs2[0, 2] = 1.0
    assert moved.swing_legs_on_host(obs2).tolist() == [2]


def test_bad_swing_slice_is_rejected() -> None:
    space = _obs_space(5)
    with pytest.raises(ValueError, match="swing_slice"):
        MaskedQNetwork(space, spaces.Discrete(5), FlattenExtractor(space), 21, swing_slice=(19, 23))
