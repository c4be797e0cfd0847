"""A short MD3QN run must learn the toy task (well above the random masked policy)."""

from __future__ import annotations

import numpy as np
from sb3_contrib.common.maskable.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from toy_env import ToyMaskedEnv

from tubeclimb.agents import MD3QN


def _success_rate(model: MD3QN | None, episodes: int, seed: int) -> float:
    """Masked greedy success on fresh toy episodes; ``None`` acts uniformly among valid moves."""
    env = ToyMaskedEnv(size=5, n_blocked=3, max_steps=20)
    if model is None:
        rng = np.random.default_rng(seed)
        wins = []
        for episode in range(episodes):
            env.reset(seed=seed + episode)
            while True:
                action = rng.choice(np.flatnonzero(env.action_masks()))
                _, _, terminated, truncated, info = env.step(action)
                if terminated or truncated:
                    wins.append(info["is_success"])
                    break
        return float(np.mean(wins))
    monitored = Monitor(env)
    monitored.reset(seed=seed)
    wins: list[bool] = []

    def record(local: dict, _: dict) -> None:
        if local["done"]:
            wins.append(bool(local["info"]["is_success"]))

    evaluate_policy(model, monitored, n_eval_episodes=episodes, callback=record)
    assert env.invalid_actions_taken == 0
    return float(np.mean(wins))


def test_md3qn_learns_the_toy_task() -> None:
    env = ToyMaskedEnv(size=5, n_blocked=3, max_steps=20)
    model = MD3QN(
        "MlpPolicy",
        env,
        learning_rate=2e-3,
        buffer_size=5000,
        learning_starts=100,
        batch_size=32,
        gamma=0.9,
        tau=0.01,
        exploration_decay=0.998,
        exploration_final_eps=0.05,
        seed=0,
    )
    model.learn(2000)
    assert env.invalid_actions_taken == 0
    random_rate = _success_rate(None, 100, seed=500)
    learned_rate = _success_rate(model, 100, seed=500)
    assert random_rate < 0.6
    assert learned_rate >= 0.9, f"learned {learned_rate:.2f} vs random {random_rate:.2f}"
