"""A masked gridworld written the way an sb3-contrib user would: ``action_masks()`` only.

Nothing of TubeClimb's layout: the observation is the agent's and the goal's cell, scaled to
[0, 1] (4 numbers, no swing one-hot, no flags), no ``info["action_mask"]``. The masks forbid
moves off the board and into walls. An invalid move is a no-op with a penalty (the episode
goes on), as in many envs that do not trust their agents; :class:`CountInvalid` counts them.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

#: right, up, left, down
MOVES = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], dtype=np.int64)


def grid_masks(
    cell: NDArray[np.int64], size: int, walls: frozenset[tuple[int, int]]
) -> NDArray[np.bool_]:
    """Valid moves from ``cell``: on the board and not into a wall."""
    targets = cell + MOVES
    return np.array(
        [0 <= x < size and 0 <= y < size and (int(x), int(y)) not in walls for x, y in targets]
    )


class MaskedGridEnv(gym.Env[NDArray[np.float32], np.int64]):
    """Reach the goal cell on a ``size`` x ``size`` board with a fixed wall segment."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012

    def __init__(self, size: int = 5, max_steps: int = 25) -> None:
        self.size = size
        self.max_steps = max_steps
        self.walls = frozenset({(2, 1), (2, 2), (2, 3)})
        self.observation_space = spaces.Box(0.0, 1.0, shape=(4,), dtype=np.float32)
        self.action_space = spaces.Discrete(len(MOVES))
        self.cell = np.zeros(2, dtype=np.int64)
        self.goal = np.zeros(2, dtype=np.int64)
        self.steps = 0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        free = [
            (x, y) for x in range(self.size) for y in range(self.size) if (x, y) not in self.walls
        ]
        start, goal = self.np_random.choice(len(free), size=2, replace=False)
        self.cell, self.goal = np.array(free[start]), np.array(free[goal])
        self.steps = 0
        return self._obs(), {}

    def step(
        self, action: np.int64 | int
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        self.steps += 1
        if self.action_masks()[int(action)]:
            self.cell = self.cell + MOVES[int(action)]
            reward = -0.05
        else:
            reward = -0.5
        terminated = bool(np.array_equal(self.cell, self.goal))
        reward += 1.0 if terminated else 0.0
        truncated = not terminated and self.steps >= self.max_steps
        return self._obs(), reward, terminated, truncated, {}

    def action_masks(self) -> NDArray[np.bool_]:
        return grid_masks(self.cell, self.size, self.walls)

    def _obs(self) -> NDArray[np.float32]:
        scale = self.size - 1
        return np.concatenate([self.cell, self.goal]).astype(np.float32) / scale


class CountInvalid(gym.Wrapper):
    """Counts the actions the wrapped env's ``action_masks()`` forbids, before stepping."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.invalid = 0
        self.steps = 0

    def step(self, action: Any) -> Any:
        self.steps += 1
        if not self.env.unwrapped.action_masks()[int(action)]:  # type: ignore[attr-defined]
            self.invalid += 1
        return self.env.step(action)

    def action_masks(self) -> NDArray[np.bool_]:
        return self.env.unwrapped.action_masks()  # type: ignore[attr-defined]
