"""Helpers shared by the environment tests (imported by name: pytest puts this folder on the
path)."""

from __future__ import annotations

import numpy as np

from tubeclimb.env import TubeClimbEnv


def random_states(env: TubeClimbEnv, n: int, seed: int) -> list[tuple]:
    """States of seeded random masked episodes (plate, base mm, feet ij, swing, goal mm)."""
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    out = []
    for _ in range(n):
        st = env.state
        out.append((st["plate"], st["base"], st["feet_ij"], st["swing"], st["goal"]))
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(env.action_masks()))))
        if term or trunc:
            env.reset(seed=int(rng.integers(1 << 30)))
    return out
