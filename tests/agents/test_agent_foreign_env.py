"""MD3QN with default arguments on a masked env this project did not write, and SB3's own
evaluation tools on a TubeClimb MD3QN."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from grid_env import CountInvalid, MaskedGridEnv, grid_masks
from gymnasium import spaces
from numpy.typing import NDArray
from sb3_contrib.common.maskable.evaluation import evaluate_policy as masked_evaluate_policy
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv
from toy_env import MASK_START, ToyMaskedEnv

from tubeclimb.agents import MD3QN
from tubeclimb.agents.buffers import MaskableReplayBuffer


def _vec(envs: list[CountInvalid]) -> DummyVecEnv:
    return DummyVecEnv([lambda e=e: Monitor(e) for e in envs])


def test_defaults_on_a_foreign_masked_env_never_take_an_invalid_action() -> None:
    envs = [CountInvalid(MaskedGridEnv()) for _ in range(2)]
    model = MD3QN("MlpPolicy", _vec(envs), buffer_size=2000, seed=3, target_update_interval=2)
    assert model.per_leg is False  # no swing one-hot in a 4-number observation
    assert isinstance(model.replay_buffer, MaskableReplayBuffer)
    model.learn(100)  # warm-up only (learning_starts=100)
    assert model._n_updates == 0 and sum(e.steps for e in envs) >= 100
    assert [e.invalid for e in envs] == [0, 0]
    model.learn(700, reset_num_timesteps=False)  # training, epsilon-greedy
    assert model._n_updates > 0
    assert [e.invalid for e in envs] == [0, 0]
    evaluation = CountInvalid(MaskedGridEnv())
    masked_evaluate_policy(model, Monitor(evaluation), n_eval_episodes=5)
    model.exploration_rate = 1.0  # stochastic evaluation: random among valid moves
    masked_evaluate_policy(model, Monitor(evaluation), n_eval_episodes=5, deterministic=False)
    assert evaluation.steps > 0 and evaluation.invalid == 0
    # The counter can fail: the same agent without masks does take invalid moves.
    unmasked = [CountInvalid(MaskedGridEnv()) for _ in range(2)]
    MD3QN(
        "MlpPolicy",
        _vec(unmasked),
        buffer_size=2000,
        seed=3,
        target_update_interval=2,
        use_masking=False,
    ).learn(300)
    assert sum(e.invalid for e in unmasked) > 0


def test_next_state_masks_come_from_action_masks_after_the_step() -> None:
    """Each stored next-state mask against the grid's rule applied to the stored next
    observation; all actions valid where the episode ended (the reset state's mask is all
    ``action_masks()`` can give then)."""
    env = MaskedGridEnv(max_steps=6)  # short episodes: truncations and terminations both
    model = MD3QN(
        "MlpPolicy", DummyVecEnv([lambda: env]), buffer_size=1000, seed=5, learning_starts=1000
    )
    model.learn(400)
    buffer = model.replay_buffer
    assert isinstance(buffer, MaskableReplayBuffer)
    n = buffer.pos
    cells = np.rint(buffer.next_observations[:n, 0, :2] * (env.size - 1)).astype(np.int64)
    ended = buffer.dones[:n, 0] > 0
    assert ended.sum() > 0 and buffer.timeouts[:n, 0].sum() > 0
    for row in range(n):
        expected = np.ones(4, bool) if ended[row] else grid_masks(cells[row], env.size, env.walls)
        assert np.array_equal(buffer.next_action_masks[row, 0], expected), row
    assert not buffer.next_action_masks[:n, 0][~ended].all()  # some moves were forbidden


def test_per_leg_asked_on_an_env_without_the_one_hot_is_a_one_line_error() -> None:
    with pytest.raises(ValueError, match="swing one-hot") as error:
        MD3QN("MlpPolicy", MaskedGridEnv(), per_leg=True)
    assert "\n" not in str(error.value)


def test_mask_slice_must_fit_the_spaces() -> None:
    with pytest.raises(ValueError, match="mask_slice") as error:
        MD3QN("MlpPolicy", MaskedGridEnv(), mask_slice=(0, 3))  # 4 actions, 3 flags
    assert "\n" not in str(error.value)


def test_sb3_evaluate_policy_on_tubeclimb_md3qn_plays_the_masked_episodes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SB3's ``evaluate_policy`` (no masks given) and sb3-contrib's masked one, on the tiny
    task's fixed episodes, with a briefly trained model loaded from its run folder."""
    from tubeclimb.env import MASK_START, TubeClimbEnv
    from tubeclimb.experiments.envs import FixedEpisodes
    from tubeclimb.experiments.train import train

    monkeypatch.setenv("TUBECLIMB_RUNS", str(tmp_path))
    overrides = [
        "replay_size=2000",
        "learning_starts=100",
        "eval_freq=10000",
        "checkpoint_freq=10000",
        "learning_rate=0.002",
    ]
    result = train("md3qn", "tiny", seed=0, timesteps=400, overrides=overrides, progress_bar=False)
    model = MD3QN.load(result.run_dir / "final_model.zip")
    n_actions = TubeClimbEnv("tiny").action_space.n
    assert model.mask_slice == (MASK_START, MASK_START + n_actions)  # saved with the model

    def episodes(evaluate: object, **kwargs: object) -> tuple[list[float], list[int]]:
        env = Monitor(FixedEpisodes(TubeClimbEnv("tiny")))
        rewards, lengths = evaluate(  # type: ignore[operator]
            model,
            env,
            n_eval_episodes=8,
            deterministic=True,
            return_episode_rewards=True,
            **kwargs,
        )
        return list(rewards), list(lengths)

    masked = episodes(masked_evaluate_policy, use_masking=True)
    assert episodes(evaluate_policy) == masked
    model.mask_slice = None  # without the flags, SB3's evaluation plays other episodes
    assert episodes(evaluate_policy) != masked


def test_sb3_eval_callback_scores_the_masked_agent_as_it_acts(tmp_path: Path) -> None:
    """SB3's ``EvalCallback`` (which passes no masks) against sb3-contrib's masked evaluation
    of the same model on the same seeded episodes; the toy env holds its flags at 16:22."""
    model = MD3QN(
        "MlpPolicy",
        ToyMaskedEnv(),
        mask_slice=(MASK_START, MASK_START + 6),
        learning_starts=100,
        buffer_size=2000,
        seed=0,
    ).learn(600)
    model.learning_starts = 10**9  # the evaluation step below trains nothing afterwards

    def eval_env() -> tuple[DummyVecEnv, ToyMaskedEnv]:
        env = ToyMaskedEnv()
        vec = DummyVecEnv([lambda: Monitor(env)])
        vec.seed(7)
        return vec, env

    sb3_vec, sb3_env = eval_env()
    callback = EvalCallback(
        sb3_vec, n_eval_episodes=10, eval_freq=1, verbose=0, log_path=str(tmp_path)
    )
    model.learn(1, callback=callback, reset_num_timesteps=False)
    masked_vec, _ = eval_env()
    rewards, lengths = masked_evaluate_policy(
        model, masked_vec, n_eval_episodes=10, return_episode_rewards=True
    )
    assert callback.evaluations_results[0] == list(rewards)
    assert callback.evaluations_length[0] == list(lengths)
    assert sb3_env.invalid_actions_taken == 0


class FlatUnitBoxEnv(gym.Env[NDArray[np.float32], np.int64]):
    """A foreign env whose flat observation has 20 entries, all bounded to [0, 1]: entries
    12:16 could hold a one-hot by their bounds, but the env declares none."""

    def __init__(self) -> None:
        self.observation_space = spaces.Box(0.0, 1.0, shape=(20,), dtype=np.float32)
        self.action_space = spaces.Discrete(3)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        return np.zeros(20, dtype=np.float32), {}

    def step(
        self, action: np.int64
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        return np.zeros(20, dtype=np.float32), 0.0, True, False, {}

    def action_masks(self) -> NDArray[np.bool_]:
        return np.ones(3, dtype=bool)


def test_per_leg_default_is_off_on_a_flat_unit_box_that_declares_no_one_hot() -> None:
    model = MD3QN("MlpPolicy", DummyVecEnv([lambda: Monitor(FlatUnitBoxEnv())]))
    assert model.per_leg is False and model.leg_batches is False
    assert model.q_net.per_leg is False


def test_per_leg_default_is_on_where_the_env_declares_its_one_hot() -> None:
    """TubeClimb's env declares 12:16, read through the VecEnv behind the Monitor wrapper."""
    from tubeclimb.env import SWING_ONEHOT, TubeClimbEnv

    model = MD3QN("MlpPolicy", DummyVecEnv([lambda: Monitor(TubeClimbEnv("tiny"))]))
    assert model.per_leg is True and model.trains_per_leg
    assert model.swing_slice == (SWING_ONEHOT.start, SWING_ONEHOT.stop) == (12, 16)
    assert model.q_net.per_leg is True


def test_a_declared_swing_slice_is_the_one_routed_on() -> None:
    """A declaration elsewhere than the default 12:16 is what the networks and buffer use."""

    class Declared(FlatUnitBoxEnv):
        swing_onehot_slice = (2, 6)

    model = MD3QN("MlpPolicy", Declared())
    assert model.per_leg is True and model.swing_slice == (2, 6)
    assert model.q_net.swing_slice == (2, 6)
    assert model.replay_buffer.swing_slice == (2, 6)  # type: ignore[union-attr]
