"""Per-leg training: one leg's transitions per batch, one leg's network per gradient step."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.logger import Logger
from toy_env import ToyMaskedEnv

from tubeclimb.agents import MD3QN
from tubeclimb.agents.buffers import LegReplayBuffer, MaskableReplayBuffer
from tubeclimb.agents.targets import LazyLegTargets


def _filled_buffer(legs: list[int], n_envs: int = 1) -> LegReplayBuffer:
    """A buffer whose transition t (per env) has swing leg ``legs[t]`` and reward t."""
    obs_space = spaces.Box(-1.0, 1.0, shape=(20,), dtype=np.float32)
    buffer = LegReplayBuffer(
        len(legs), obs_space, spaces.Discrete(3), device="cpu", n_envs=n_envs, swing_slice=(12, 16)
    )
    for t, leg in enumerate(legs):
        obs = np.zeros((n_envs, 20), dtype=np.float32)
        obs[np.arange(n_envs), 12 + (leg + np.arange(n_envs)) % 4] = 1.0  # env e: one leg on
        buffer.add(
            obs,
            obs,
            np.zeros((n_envs, 1)),
            np.full(n_envs, float(t)),
            np.zeros(n_envs),
            [{} for _ in range(n_envs)],
        )
    return buffer


@pytest.mark.parametrize("share", [0.25, 0.02])  # rejection draws, and the scan fallback
def test_leg_samples_are_that_legs_rows_uniformly(share: float) -> None:
    rng = np.random.default_rng(0)
    legs = np.where(rng.random(4000) < share, 2, rng.choice([0, 1, 3], 4000)).tolist()
    buffer = _filled_buffer(legs)
    np.random.seed(0)
    rows = np.concatenate(
        [buffer.sample(64, leg=2).rewards.numpy().ravel().astype(int) for _ in range(300)]
    )
    expected = np.flatnonzero(np.array(legs) == 2)
    assert set(rows.tolist()) <= set(expected.tolist())
    counts = np.bincount(rows, minlength=len(legs))[expected]
    mean = len(rows) / len(expected)  # uniform: every row of leg 2 equally often, so the
    assert 0.8 < counts.std() / np.sqrt(mean) < 1.2  # counts scatter like Poisson ones
    early = np.isin(rows, expected[: len(expected) // 2]).mean()
    assert abs(early - (len(expected) // 2) / len(expected)) < 0.02  # old rows as often as new
    assert buffer.last_leg() == legs[-1]


def test_leg_samples_pool_environments() -> None:
    buffer = _filled_buffer([0, 1, 2, 3] * 50, n_envs=2)  # env 1's legs are env 0's plus one
    np.random.seed(1)
    sample = buffer.sample(256, leg=3)
    legs = sample.observations[:, 12:16].argmax(1)
    assert th.all(legs == 3)
    assert buffer.last_leg(0) == 3 and buffer.last_leg(1) == 0


def test_a_leg_without_transitions_is_an_error() -> None:
    with pytest.raises(ValueError, match="leg 1"):
        _filled_buffer([0, 2, 2, 0]).sample(8, leg=1)


def _model(**flags: object) -> MD3QN:
    model = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        buffer_size=500,
        learning_starts=64,
        batch_size=32,
        seed=3,
        **flags,
    )
    model.set_logger(Logger(folder=None, output_formats=[]))
    model.learn(200)
    return model


def test_a_gradient_step_moves_only_the_network_of_the_leg_stored_last() -> None:
    model = _model()
    assert isinstance(model.replay_buffer, MaskableReplayBuffer) and model.trains_per_leg
    for _ in range(4):  # several steps: Adam momentum must not move the other legs either
        leg = model.replay_buffer.last_leg()
        before = [[p.detach().clone() for p in net.parameters()] for net in model.q_net.q_net.legs]
        model.train(gradient_steps=1, batch_size=32)
        for k, net in enumerate(model.q_net.q_net.legs):
            moved = any(
                not th.equal(a, b) for a, b in zip(before[k], net.parameters(), strict=True)
            )
            assert moved == (k == leg), (k, leg)
        model.learn(1, reset_num_timesteps=False)  # the next foot moves


def test_mixed_batches_move_every_leg_present() -> None:
    model = _model(leg_batches=False)
    assert not model.trains_per_leg
    before = [[p.detach().clone() for p in net.parameters()] for net in model.q_net.q_net.legs]
    model.train(gradient_steps=1, batch_size=32)
    moved = [
        any(not th.equal(a, b) for a, b in zip(before[k], net.parameters(), strict=True))
        for k, net in enumerate(model.q_net.q_net.legs)
    ]
    assert all(moved)


def test_lazy_leg_targets_equal_step_by_step_soft_updates() -> None:
    """A random schedule of steps, leg updates (online weights change; flushed first, as the
    training step does) and reads: the lazy targets against soft updates of every target at
    every step, after every read."""
    th.manual_seed(0)
    rng = np.random.default_rng(0)
    online = [[th.randn(5, 3), th.randn(3)] for _ in range(4)]
    target = [[th.randn(5, 3), th.randn(3)] for _ in range(4)]
    eager = [[t.clone() for t in leg] for leg in target]
    lazy = LazyLegTargets(online, target, tau=0.05)
    reads = 0
    for _ in range(300):
        lazy.step()
        for k in range(4):  # target <- (1 - tau) target + tau online, every leg, every step
            for t, o in zip(eager[k], online[k], strict=True):
                t.mul_(0.95).add_(o, alpha=0.05)
        leg = int(rng.integers(4))
        lazy.flush([leg])  # the leg's online network is about to change
        for o in online[leg]:
            o.add_(0.1 * th.randn_like(o))
        if rng.random() < 0.5:
            read = int(rng.integers(4))
            lazy.flush([read])
            for t, e in zip(target[read], eager[read], strict=True):
                assert th.allclose(t, e, rtol=1e-5, atol=1e-6)
            reads += 1
    lazy.flush_all()
    for k in range(4):
        for t, e in zip(target[k], eager[k], strict=True):
            assert th.allclose(t, e, rtol=1e-5, atol=1e-6)
    assert reads > 100


def test_saving_writes_up_to_date_targets(tmp_path) -> None:  # noqa: ANN001
    model = _model()
    model.learn(5, reset_num_timesteps=False)
    assert any(model._lazy_targets.pending)  # type: ignore[union-attr]
    model.save(tmp_path / "m.zip")
    assert not any(model._lazy_targets.pending)  # type: ignore[union-attr]
    loaded = MD3QN.load(tmp_path / "m.zip")
    for a, b in zip(model.q_net_target.parameters(), loaded.q_net_target.parameters(), strict=True):
        assert th.equal(a, b)
