"""The training step's shortcuts against the plain computations they replace.

One Q-value per row from the raw outputs instead of the (B, N) table, the clipping that skips
multiplying by one, and the greedy choice with host-side masks: each against the textbook
expression or torch's own function.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import Logger
from torch import nn
from toy_env import ToyMaskedEnv

from tubeclimb.agents import MD3QN
from tubeclimb.agents.masking import masked_argmax, masked_argmax_from_host
from tubeclimb.agents.torch_speed import clip_grad_norm_, set_training_flags, soft_update


@pytest.mark.parametrize("dueling", [True, False])
@pytest.mark.parametrize("per_leg", [True, False])
def test_current_q_values_are_the_q_table_gather(dueling: bool, per_leg: bool) -> None:
    """Values and gradients of ``current_q_values`` against gathering the full Q-table."""
    model = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        buffer_size=500,
        learning_starts=64,
        batch_size=32,
        seed=5,
        dueling=dueling,
        per_leg=per_leg,
    )
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.learn(200)
    sample = model.replay_buffer.sample(32)  # type: ignore[union-attr]
    actions = sample.actions.long()
    grads = []
    for route in ("shortcut", "table"):
        model.policy.optimizer.zero_grad()
        if route == "shortcut":
            q = model.current_q_values(sample.observations, actions)
        else:
            q = model.q_net(sample.observations).gather(1, actions)
        q.square().sum().backward()
        grads.append((q.detach(), [p.grad.clone() for p in model.q_net.parameters()]))
    (q1, g1), (q2, g2) = grads
    assert th.allclose(q1, q2, rtol=1e-6, atol=1e-7)
    for a, b in zip(g1, g2, strict=True):
        assert th.allclose(a, b, rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("scale", [1e-3, 1e3])  # within bounds (no-op) and clipped
def test_clip_grad_norm_is_torchs(scale: float) -> None:
    th.manual_seed(0)
    params = [nn.Parameter(th.randn(4, 3)), nn.Parameter(th.randn(5)), nn.Parameter(th.randn(2))]
    for p in params[:2]:
        p.grad = th.randn_like(p) * scale
    twins = [nn.Parameter(p.detach().clone()) for p in params]
    for p, t in zip(params, twins, strict=True):
        t.grad = None if p.grad is None else p.grad.clone()
    ours = clip_grad_norm_(params, 10.0)
    theirs = th.nn.utils.clip_grad_norm_(twins, 10.0)
    assert th.equal(ours, theirs)
    for p, t in zip(params[:2], twins[:2], strict=True):
        assert th.equal(p.grad, t.grad)


def test_masked_argmax_from_host_is_masked_argmax() -> None:
    rng = np.random.default_rng(0)
    q = th.as_tensor(rng.normal(size=(50, 7)).astype(np.float32))
    q[3, 2] = q[3, 5] = q[3].max() + 1  # a tie: the first index wins in both
    masks = rng.random((50, 7)) < 0.4
    masks[3] = True
    masks[7] = False  # a dead end: plain argmax
    expected = masked_argmax(q, th.as_tensor(masks))
    assert th.equal(masked_argmax_from_host(q, masks), expected)
    assert th.equal(masked_argmax_from_host(q[:7], masks[:7] | True), q[:7].argmax(1))


def test_soft_update_is_sb3_polyak_update_to_the_bit() -> None:
    from stable_baselines3.common.utils import polyak_update

    gen = th.Generator().manual_seed(0)
    online = [th.randn(7, 5, generator=gen), th.randn(5, generator=gen)]
    target = [th.randn(7, 5, generator=gen), th.randn(5, generator=gen)]
    twins = [t.clone() for t in target]
    soft_update(online, target, 0.005)
    polyak_update(online, twins, 0.005)
    assert all(th.equal(a, b) for a, b in zip(target, twins, strict=True))


def test_set_training_flags_is_module_train() -> None:
    net = nn.Sequential(nn.Linear(3, 4), nn.BatchNorm1d(4), nn.Sequential(nn.Dropout(0.5)))
    twin = nn.Sequential(nn.Linear(3, 4), nn.BatchNorm1d(4), nn.Sequential(nn.Dropout(0.5)))
    for mode in (False, True, False):
        set_training_flags(list(net.modules()), mode)
        twin.train(mode)
        assert [m.training for m in net.modules()] == [m.training for m in twin.modules()]
