"""A small masked grid walk shaped like TubeClimb, so the agents can be tested in seconds.

The observation has the real environment's layout (see ``tubeclimb/env/observation.py``):
goal relative to the robot (2), cos/sin yaw (2), four "feet" relative to the robot (8, constant
here), the swing-leg one-hot (4) at ``12:16`` and the N landability flags at ``16:16+N``. The
swing leg cycles lf, rf, rb, lb as in the paper; each leg may not use one of the moves (the
move whose index equals the leg), so the per-leg networks have something leg-specific to learn.

A move is landable when its target cell is on the board and not blocked. A state without a
landable move ends the episode (failure), as in the real environment; an invalid move costs
``invalid_penalty`` and ends the episode. ``info["action_mask"]`` is the mask of the resulting
state in every step, and ``info["episode_metrics"]`` summarises the episode at its end.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

#: Moves (cells): right, up, left, down, long right, long up.
OFFSETS = np.array([[1, 0], [0, 1], [-1, 0], [0, -1], [2, 0], [0, 2]], dtype=np.int64)
SWING_ONEHOT = slice(12, 16)
MASK_START = 16


class ToyMaskedEnv(gym.Env[NDArray[np.float32], np.int64]):
    """Walk from a random start to a random goal on a ``size`` x ``size`` board with blocks."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012
    #: Declared as TubeClimb's envs do: MD3QN's ``per_leg=None`` turns per-leg networks on.
    swing_onehot_slice = (SWING_ONEHOT.start, SWING_ONEHOT.stop)

    def __init__(
        self,
        size: int = 6,
        n_blocked: int = 4,
        max_steps: int = 30,
        invalid_penalty: float = -1.0,
    ) -> None:
        self.size = size
        self.n_blocked = n_blocked
        self.max_steps = max_steps
        self.invalid_penalty = invalid_penalty
        self.n_actions = len(OFFSETS)
        dim = MASK_START + self.n_actions
        # The real env's bounds: the one-hot and the flags in [0, 1], the rest in [-2, 2].
        low = np.full(dim, -2.0, dtype=np.float32)
        high = np.full(dim, 2.0, dtype=np.float32)
        low[SWING_ONEHOT.start :], high[SWING_ONEHOT.start :] = 0.0, 1.0
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Discrete(self.n_actions)
        self.pos = np.zeros(2, dtype=np.int64)
        self.goal = np.zeros(2, dtype=np.int64)
        self.blocked = np.zeros((size, size), dtype=bool)
        self.swing = 0
        self.steps = 0
        self.episode_return = 0.0
        self.episode_invalid = 0
        #: Every invalid action ever taken in this env (tests assert it stays 0 for masked agents).
        self.invalid_actions_taken = 0

    # ----------------------------------------------------------------- MDP
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        self.swing = 0
        while True:  # redraw until the start has a landable move, as the real env does
            cells = self.np_random.permutation(self.size * self.size)[: 2 + self.n_blocked]
            xy = np.stack([cells % self.size, cells // self.size], axis=1)
            self.pos, self.goal = xy[0].copy(), xy[1].copy()
            self.blocked[:] = False
            self.blocked[xy[2:, 0], xy[2:, 1]] = True
            if self.action_masks().any():
                break
        self.steps = 0
        self.episode_return = 0.0
        self.episode_invalid = 0
        return self._obs(), {"action_mask": self.action_masks()}

    def step(
        self, action: np.int64 | int
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        action = int(action)
        info: dict[str, Any] = {}
        if not self.action_masks()[action]:
            self.invalid_actions_taken += 1
            self.episode_invalid += 1
            reward, terminated, success = self.invalid_penalty, True, False
        else:
            before = np.abs(self.goal - self.pos).sum()
            self.pos = self.pos + OFFSETS[action]
            after = np.abs(self.goal - self.pos).sum()
            success = bool(after == 0)
            reward = -0.1 + 0.25 * float(before - after) + (1.0 if success else 0.0)
            self.swing = (self.swing + 1) % 4
            self.steps += 1
            terminated = success or not self.action_masks().any()
        truncated = not terminated and self.steps >= self.max_steps
        self.episode_return += reward
        info["action_mask"] = self.action_masks()
        if terminated or truncated:
            info["is_success"] = success
            info["episode_metrics"] = {
                "success": success,
                "steps": self.steps,
                "overall_return": self.episode_return,
                "invalid_actions": self.episode_invalid,
            }
        return self._obs(), reward, terminated, truncated, info

    def action_masks(self) -> NDArray[np.bool_]:
        """Landable moves of the current swing leg (True = valid), the sb3-contrib convention."""
        target = self.pos + OFFSETS
        inside = np.all((target >= 0) & (target < self.size), axis=1)
        mask = inside.copy()
        mask[inside] = ~self.blocked[target[inside, 0], target[inside, 1]]
        mask[self.swing] = False  # each leg lacks one move
        return mask

    def _obs(self) -> NDArray[np.float32]:
        obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        obs[0:2] = (self.goal - self.pos) / self.size
        obs[2] = 1.0
        obs[4:12] = (0.5, 0.5, 0.5, -0.5, -0.5, -0.5, -0.5, 0.5)
        obs[SWING_ONEHOT.start + self.swing] = 1.0
        obs[MASK_START:] = self.action_masks()
        return obs
