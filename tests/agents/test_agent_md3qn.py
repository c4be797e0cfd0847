"""MD3QN as an SB3 algorithm: parity with DQN, schedules, save/load, seeding, naming."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3 import DQN
from toy_env import ToyMaskedEnv

from tubeclimb.agents import MD3QN, VARIANTS, MD3QNPolicy, variant_name

SMALL = {"buffer_size": 2000, "batch_size": 16, "learning_starts": 100, "seed": 4}


def _params(model: MD3QN | DQN) -> list[th.Tensor]:
    return [p.detach().clone() for p in model.policy.parameters()]


def test_vanilla_flags_reproduce_sb3_dqn_bitwise() -> None:
    """A second implementation: SB3's own DQN, same seed, same settings."""
    settings = {**SMALL, "train_freq": 4, "target_update_interval": 50, "tau": 0.5}
    # MD3QN's policy defaults to the fused Adam; give SB3 the same optimizer settings.
    sb3_policy = {"optimizer_kwargs": {"fused": True}}
    sb3 = DQN(
        "MlpPolicy", ToyMaskedEnv(), exploration_fraction=0.5, policy_kwargs=sb3_policy, **settings
    ).learn(500)
    ours = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        exploration_fraction=0.5,
        dueling=False,
        double_q=False,
        use_masking=False,
        per_leg=False,
        **settings,
    ).learn(500)
    assert all(th.equal(a, b) for a, b in zip(_params(sb3), _params(ours), strict=True))


def test_same_seed_same_parameters_other_seed_differs() -> None:
    runs = [
        MD3QN("MlpPolicy", ToyMaskedEnv(), **{**SMALL, "seed": s}).learn(400) for s in (11, 11, 12)
    ]
    first, second, other = (_params(m) for m in runs)
    assert all(th.equal(a, b) for a, b in zip(first, second, strict=True))
    assert not all(th.equal(a, b) for a, b in zip(first, other, strict=True))


def test_save_load_restores_flags_and_predictions(tmp_path: Path) -> None:
    flags = {
        "dueling": False,
        "double_q": True,
        "use_masking": True,
        "share_trunk": True,
        "leg_batches": False,
    }
    model = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        exploration_decay=0.99,
        swing_slice=(12, 16),
        mask_slice=(16, 22),
        exploration_per_env=False,
        **SMALL,
        **flags,
    )
    model.learn(300)
    model.save(tmp_path / "m.zip")
    loaded = MD3QN.load(tmp_path / "m.zip", env=ToyMaskedEnv())
    for key in (
        "dueling",
        "double_q",
        "use_masking",
        "per_leg",
        "share_trunk",
        "leg_batches",
        "swing_slice",
        "mask_slice",
        "exploration_per_env",
        "exploration_decay",
    ):
        assert getattr(loaded, key) == getattr(model, key), key
    assert loaded.mask_slice == (16, 22) and loaded.exploration_per_env is False
    assert loaded.variant_name == "masked_double_dqn"
    assert loaded.policy.q_net.dueling is False and loaded.policy.q_net.share_trunk is True
    rng = np.random.default_rng(0)
    obs = rng.uniform(-1, 1, size=(64, 22)).astype(np.float32)
    obs[:, 12:16] = np.eye(4)[rng.integers(0, 4, 64)]
    masks = rng.random((64, 6)) < 0.5
    a1, _ = model.predict(obs, deterministic=True, action_masks=masks)
    a2, _ = loaded.predict(obs, deterministic=True, action_masks=masks)
    assert np.array_equal(a1, a2)
    with th.no_grad():
        q1 = model.q_net(th.as_tensor(obs))
        q2 = loaded.q_net(th.as_tensor(obs))
    assert th.equal(q1, q2)


def test_policy_alone_round_trips_its_head_options(tmp_path: Path) -> None:
    model = MD3QN("MlpPolicy", ToyMaskedEnv(), per_leg=False, dueling=True, **SMALL)
    model.policy.save(tmp_path / "policy.pth")
    policy = MD3QNPolicy.load(tmp_path / "policy.pth")
    assert policy.q_net.per_leg is False and policy.q_net.dueling is True
    obs = th.rand(5, 22)
    assert th.equal(policy.q_net(obs), model.policy.q_net(obs))


def test_conflicting_policy_kwargs_are_rejected() -> None:
    with pytest.raises(ValueError, match="dueling"):
        MD3QN("MlpPolicy", ToyMaskedEnv(), policy_kwargs={"dueling": False}, dueling=True)


@pytest.mark.parametrize("leg_batches", [True, False])  # per-leg lazy updates, and eager ones
def test_soft_update_every_target_update_interval_env_steps(leg_batches: bool) -> None:
    """No gradient step (learning_starts beyond the run), target zeroed: after m Polyak steps
    target = online * (1 - (1 - tau)^m), with m = floor(steps / interval)."""
    model = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        tau=0.5,
        target_update_interval=5,
        learning_starts=10_000,
        seed=0,
        leg_batches=leg_batches,
    )
    assert (model._lazy_targets is not None) == leg_batches
    with th.no_grad():
        for p in model.q_net_target.parameters():
            p.zero_()
    model.learn(23)
    model.flush_targets()  # lazy updates are applied when a target is read
    factor = 1.0 - 0.5**4
    for online, target in zip(
        model.q_net.parameters(), model.q_net_target.parameters(), strict=True
    ):
        assert th.allclose(target, online * factor, atol=1e-6)


def test_multiplicative_epsilon_decay_per_step_and_per_episode() -> None:
    model = MD3QN(
        "MlpPolicy", ToyMaskedEnv(), exploration_decay=0.9, exploration_final_eps=0.01, **SMALL
    )
    model.learn(30)
    assert model.exploration_rate == pytest.approx(max(0.01, 0.9**30))
    model.learn(200, reset_num_timesteps=False)
    assert model.exploration_rate == pytest.approx(0.01)
    per_episode = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        exploration_decay=0.9,
        exploration_decay_unit="episode",
        exploration_final_eps=0.0,
        **SMALL,
    )
    per_episode.learn(60)
    assert per_episode._episode_num > 0
    assert per_episode.exploration_rate == pytest.approx(0.9**per_episode._episode_num)


# The family as the literature names it (dueling, double, masks), written out by hand.
PAPER_NAMES = {
    (False, False, False): "dqn",
    (False, True, False): "double_dqn",
    (True, False, False): "dueling_dqn",
    (True, True, False): "d3qn",
    (True, True, True): "md3qn",
    (False, False, True): "masked_dqn",
    (True, False, True): "masked_dueling_dqn",
}


@pytest.mark.parametrize(("flags", "name"), PAPER_NAMES.items())
def test_variant_names_match_the_literature(flags: tuple[bool, bool, bool], name: str) -> None:
    dueling, double_q, use_masking = flags
    assert variant_name(dueling, double_q, use_masking) == name
    model = MD3QN(
        "MlpPolicy", ToyMaskedEnv(), dueling=dueling, double_q=double_q, use_masking=use_masking
    )
    assert model.variant_name == name
    # The name is backed by the behaviour: a dueling head has one output more (V beside the
    # advantages), and only masked variants store next-state masks.
    n = int(model.action_space.n)
    last = [m for m in model.q_net.modules() if isinstance(m, th.nn.Linear)][-1]
    assert last.out_features == n + int(dueling)
    assert hasattr(model.replay_buffer, "next_action_masks") == use_masking
    if name in VARIANTS:
        assert dict(VARIANTS[name]) == {
            "dueling": dueling,
            "double_q": double_q,
            "use_masking": use_masking,
        }


def test_tensorboard_run_name(tmp_path: Path) -> None:
    model = MD3QN("MlpPolicy", ToyMaskedEnv(), tensorboard_log=str(tmp_path), **SMALL)
    model.learn(50)
    assert (tmp_path / "md3qn_1").is_dir()


@pytest.mark.parametrize("flag", ["share_trunk", "leg_batches"])
def test_per_leg_options_without_per_leg_networks_are_one_line_errors(flag: str) -> None:
    with pytest.raises(ValueError, match=f"{flag}=True needs per_leg") as error:
        MD3QN("MlpPolicy", ToyMaskedEnv(), per_leg=False, **{flag: True})
    assert "\n" not in str(error.value)


def test_leg_batches_default_follows_per_leg() -> None:
    assert MD3QN("MlpPolicy", ToyMaskedEnv(), per_leg=False).leg_batches is False
    model = MD3QN("MlpPolicy", ToyMaskedEnv())  # the toy env carries the swing one-hot
    assert model.per_leg is True and model.leg_batches is True and model.trains_per_leg


def test_network_flags_are_algorithm_arguments_only() -> None:
    with pytest.raises(ValueError, match="set per_leg as an MD3QN argument"):
        MD3QN("MlpPolicy", ToyMaskedEnv(), policy_kwargs={"per_leg": True})


def test_a_config_with_a_rejected_flag_combination_is_a_config_error() -> None:
    """Through the experiments' factory (what ``tubeclimb train --set`` reaches): a one-line
    ``ConfigError`` (exit 2 on the command line), not a traceback."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from tubeclimb.config.agent import load_agent_config
    from tubeclimb.config.base import ConfigError
    from tubeclimb.experiments.factory import build_model

    cfg = load_agent_config("md3qn", ["per_leg=false", "leg_batches=true"])
    with pytest.raises(ConfigError, match="leg_batches=True needs per_leg") as error:
        build_model(cfg, DummyVecEnv([ToyMaskedEnv]), seed=0)
    assert "\n" not in str(error.value)
