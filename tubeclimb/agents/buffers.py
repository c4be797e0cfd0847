"""Replay buffer that also stores the action mask of every next state.

The masked double-Q target needs the valid actions of ``s'``. The environment puts the mask of
the state it has just reached in every ``step()`` info (``info["action_mask"]``); SB3 hands
``add()`` the infos of the step before the vectorised env's automatic reset, so at an episode
end this is the mask of the terminal state, matching the stored terminal observation.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

#: The info key the environment fills with the mask of the resulting state.
MASK_INFO_KEY = "action_mask"


class MaskableReplayBufferSamples(NamedTuple):
    """SB3's ``ReplayBufferSamples`` plus ``next_action_masks`` (B, N) bool."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    next_action_masks: th.Tensor


class MaskableReplayBuffer(ReplayBuffer):
    """``ReplayBuffer`` with a (buffer_size, n_envs, N) array of next-state masks."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
    ) -> None:
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError("MaskableReplayBuffer needs a Discrete action space")
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.n_actions = int(action_space.n)
        self.next_action_masks = np.ones(
            (self.buffer_size, self.n_envs, self.n_actions), dtype=bool
        )

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        # Written before super().add, which advances self.pos.
        self.next_action_masks[self.pos] = self.masks_from_infos(infos)
        super().add(obs, next_obs, action, reward, done, infos)

    def masks_from_infos(self, infos: list[dict[str, Any]]) -> np.ndarray:
        """(n_envs, N) bool from ``info["action_mask"]``; missing is an error, never all-True."""
        masks = np.empty((self.n_envs, self.n_actions), dtype=bool)
        for i, info in enumerate(infos):
            if MASK_INFO_KEY not in info:
                raise KeyError(
                    f"step() info has no {MASK_INFO_KEY!r}: a masked agent needs the "
                    "environment to report the mask of the resulting state in every step"
                )
            masks[i] = np.asarray(info[MASK_INFO_KEY], dtype=bool).reshape(self.n_actions)
        return masks

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None
    ) -> MaskableReplayBufferSamples:
        # Same draws and arrays as ReplayBuffer._get_samples (which hides its env indices),
        # plus the masks of the same rows.
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        if self.optimize_memory_usage:
            next_obs = self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :]
        else:
            next_obs = self.next_observations[batch_inds, env_indices, :]
        dones = self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
        return MaskableReplayBufferSamples(
            observations=self.to_torch(
                self._normalize_obs(self.observations[batch_inds, env_indices, :], env)
            ),
            actions=self.to_torch(self.actions[batch_inds, env_indices, :]),
            next_observations=self.to_torch(self._normalize_obs(next_obs, env)),
            dones=self.to_torch(dones.reshape(-1, 1)),
            rewards=self.to_torch(
                self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env)
            ),
            discounts=None,
            next_action_masks=th.as_tensor(
                self.next_action_masks[batch_inds, env_indices], device=self.device
            ),
        )
