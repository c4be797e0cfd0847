"""A short MD3QN run on the tiny real plate must learn it (well above random masked moves)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tubeclimb.env import TubeClimbEnv
from tubeclimb.experiments.envs import FixedEpisodes
from tubeclimb.experiments.evaluate import evaluate_run
from tubeclimb.experiments.train import train


def _random_masked_success(seed: int) -> float:
    env = FixedEpisodes(TubeClimbEnv("tiny"))
    rng = np.random.default_rng(seed)
    wins = []
    for _ in range(env.n_cases):
        env.reset()
        while True:
            action = rng.choice(np.flatnonzero(env.unwrapped.action_masks()))
            _, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                wins.append(info["is_success"])
                break
    return float(np.mean(wins))


def test_md3qn_learns_the_tiny_plate(runs_root: Path) -> None:
    # A CI-sized budget: 1,100 gradient steps. Each trains one leg's network (leg_batches), so
    # a network gets about 275 of them; a larger step size than the default task's makes up.
    overrides = [
        "replay_size=5000",
        "learning_starts=100",
        "eval_freq=600",
        "checkpoint_freq=1200",
        "learning_rate=0.002",
    ]
    result = train("md3qn", "tiny", seed=0, timesteps=1200, overrides=overrides, progress_bar=False)
    evaluation = evaluate_run(result.run_dir, which="final")
    summary = evaluation.summary
    random_rate = np.mean([_random_masked_success(seed) for seed in range(3)])
    assert summary["invalid_action_rate"] == 0.0
    assert summary["success_rate"] >= 0.9, f"{summary} (random masked: {random_rate:.2f})"
    assert random_rate <= 0.7
