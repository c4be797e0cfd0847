"""Replay buffers of MD3QN: per-leg sampling, and the action mask of every next state.

- :class:`LegReplayBuffer` remembers the swing leg of every stored transition and samples a
  batch of one leg's transitions: with the paper's four separate networks, the network of the
  leg that just moved learns from its own leg's experience (Algorithm 2's update per foot).
- :class:`MaskableReplayBuffer` adds the next-state masks that the masked double-Q target
  needs (:class:`MaskableDictReplayBuffer`: the same for ``Dict`` observations). They come in
  every ``add()`` as ``info["action_mask"]``: TubeClimb envs put the mask of the state just
  reached there themselves (SB3 hands ``add()`` the infos of the step before the vectorised
  env's automatic reset, so at an episode end this is the terminal state's mask, matching the
  stored terminal observation); for other envs :class:`tubeclimb.agents.MD3QN` fills it from
  their ``action_masks()`` (see ``MD3QN._store_transition``).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecNormalize

#: The info key the environment fills with the mask of the resulting state.
MASK_INFO_KEY = "action_mask"


class LegReplayBuffer(ReplayBuffer):
    """``ReplayBuffer`` that can sample the transitions of one swing leg.

    :param swing_slice: ``(start, stop)`` of the swing-leg one-hot in the observation; the leg
        of a transition is its state's. None: no legs recorded (plain SB3 sampling only).
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        swing_slice: tuple[int, int] | None = None,
    ) -> None:
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        if swing_slice is not None and optimize_memory_usage:
            raise ValueError("per-leg sampling does not support optimize_memory_usage")
        self.swing_slice = (
            None if swing_slice is None else (int(swing_slice[0]), int(swing_slice[1]))
        )
        self.legs = np.zeros((self.buffer_size, self.n_envs), dtype=np.int8)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        self._store_extras(obs, infos)  # before super().add, which advances self.pos
        super().add(obs, next_obs, action, reward, done, infos)

    def _store_extras(self, obs: np.ndarray, infos: list[dict[str, Any]]) -> None:
        """What this buffer keeps beside SB3's arrays, at row ``self.pos``: the legs."""
        if self.swing_slice is not None:
            start, stop = self.swing_slice
            self.legs[self.pos] = np.asarray(obs).reshape(self.n_envs, -1)[:, start:stop].argmax(1)

    def last_leg(self, env_index: int = 0) -> int:
        """The swing leg of the transition stored last by environment ``env_index``."""
        return int(self.legs[(self.pos - 1) % self.buffer_size, env_index])

    def sample(
        self, batch_size: int, env: VecNormalize | None = None, leg: int | None = None
    ) -> Any:
        """SB3's uniform sample; with ``leg``, uniform (with replacement) among that leg's
        stored transitions, all environments pooled."""
        if leg is None:
            return super().sample(batch_size, env=env)
        if self.swing_slice is None:
            raise ValueError("this buffer records no legs (built without swing_slice)")
        upper = self.buffer_size if self.full else self.pos
        flat = self._draw_leg(leg, upper * self.n_envs, batch_size)
        return self._get_samples(flat // self.n_envs, env=env, env_indices=flat % self.n_envs)

    def _draw_leg(self, leg: int, n_slots: int, batch_size: int) -> np.ndarray:
        """``batch_size`` flat slots (row * n_envs + env) drawn uniformly, with replacement,
        among the first ``n_slots`` that hold a transition of ``leg``.

        By rejection: uniform draws over all slots, kept where the leg matches, which is
        uniform over the matching ones. A leg holds about a quarter of the transitions, so a
        few hundred draws replace a scan of the whole buffer (50,000 slots) at every step;
        when they keep too few (a leg rarer than about 1 in 8), the scan decides.
        """
        legs = self.legs.reshape(-1)[:n_slots]
        draws = np.random.randint(0, n_slots, size=8 * batch_size)
        kept = draws[legs[draws] == leg][:batch_size]
        if len(kept) == batch_size:
            return kept
        slots = np.flatnonzero(legs == leg)
        if len(slots) == 0:
            raise ValueError(f"no stored transition of leg {leg} yet")
        return slots[np.random.randint(0, len(slots), size=batch_size)]

    def _get_samples(
        self,
        batch_inds: np.ndarray,
        env: VecNormalize | None = None,
        env_indices: np.ndarray | None = None,
    ) -> Any:
        """SB3's ``ReplayBuffer._get_samples`` (same draws when ``env_indices`` is None), the
        rows turned into tensors without a second copy (fancy indexing copied them already)."""
        if env_indices is None:
            env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        return self._samples_at(batch_inds, env_indices, env)

    def _samples_at(
        self, batch_inds: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None
    ) -> Any:
        """The samples of rows ``batch_inds`` of environments ``env_indices``."""
        return ReplayBufferSamples(*self._rows(batch_inds, env_indices, env))

    def _rows(
        self, batch_inds: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor, th.Tensor]:
        """(observations, actions, next observations, dones, rewards) of the rows, as tensors."""
        if self.optimize_memory_usage:
            next_obs = self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :]
        else:
            next_obs = self.next_observations[batch_inds, env_indices, :]
        dones = self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
        rewards = self.rewards[batch_inds, env_indices].reshape(-1, 1)
        return (
            self._fresh_to_torch(
                self._normalize_obs(self.observations[batch_inds, env_indices, :], env)
            ),
            self._fresh_to_torch(self.actions[batch_inds, env_indices, :]),
            self._fresh_to_torch(self._normalize_obs(next_obs, env)),
            self._fresh_to_torch(dones.reshape(-1, 1)),
            self._fresh_to_torch(self._normalize_reward(rewards, env)),
        )

    def _fresh_to_torch(self, array: np.ndarray | dict[str, np.ndarray]) -> th.Tensor:
        """``to_torch`` of an array no one else holds: the tensor may share its memory."""
        return th.as_tensor(array, device=self.device)


class MaskableReplayBufferSamples(NamedTuple):
    """SB3's ``ReplayBufferSamples`` plus ``next_action_masks`` (B, N) bool."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    next_action_masks: th.Tensor


class MaskableReplayBuffer(LegReplayBuffer):
    """:class:`LegReplayBuffer` with a (buffer_size, n_envs, N) array of next-state masks."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        **kwargs: Any,
    ) -> None:
        """:class:`LegReplayBuffer`'s arguments (``device``, ``n_envs``, ``swing_slice``...)."""
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError("MaskableReplayBuffer needs a Discrete action space")
        super().__init__(buffer_size, observation_space, action_space, **kwargs)
        self.n_actions = int(action_space.n)
        self.next_action_masks = np.ones(
            (self.buffer_size, self.n_envs, self.n_actions), dtype=bool
        )

    def _store_extras(self, obs: np.ndarray, infos: list[dict[str, Any]]) -> None:
        super()._store_extras(obs, infos)
        self.next_action_masks[self.pos] = self.masks_from_infos(infos)

    def masks_from_infos(self, infos: list[dict[str, Any]]) -> np.ndarray:
        """(n_envs, N) bool from ``info["action_mask"]``; missing is an error, never all-True."""
        return masks_from_infos(infos, self.n_envs, self.n_actions)

    def _samples_at(
        self, batch_inds: np.ndarray, env_indices: np.ndarray, env: VecNormalize | None
    ) -> MaskableReplayBufferSamples:
        """:class:`LegReplayBuffer`'s samples plus the next-state masks of the same rows."""
        return MaskableReplayBufferSamples(
            *self._rows(batch_inds, env_indices, env),
            discounts=None,
            next_action_masks=self._fresh_to_torch(self.next_action_masks[batch_inds, env_indices]),
        )


class MaskableDictReplayBufferSamples(NamedTuple):
    """SB3's ``DictReplayBufferSamples`` plus ``next_action_masks`` (B, N) bool."""

    observations: dict[str, th.Tensor]
    actions: th.Tensor
    next_observations: dict[str, th.Tensor]
    dones: th.Tensor
    rewards: th.Tensor
    discounts: th.Tensor | None
    next_action_masks: th.Tensor


class MaskableDictReplayBuffer(DictReplayBuffer):
    """SB3's ``DictReplayBuffer`` with a (buffer_size, n_envs, N) array of next-state masks:
    masked targets for ``Dict`` observations (``MultiInputPolicy``). No per-leg sampling: the
    per-leg networks need a flat observation."""

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
        action_space: spaces.Space,
        **kwargs: Any,
    ) -> None:
        """``DictReplayBuffer``'s arguments (``device``, ``n_envs``, ...)."""
        if not isinstance(action_space, spaces.Discrete):
            raise ValueError("MaskableDictReplayBuffer needs a Discrete action space")
        super().__init__(buffer_size, observation_space, action_space, **kwargs)
        self.n_actions = int(action_space.n)
        self.next_action_masks = np.ones(
            (self.buffer_size, self.n_envs, self.n_actions), dtype=bool
        )

    def add(  # type: ignore[override]
        self,
        obs: dict[str, np.ndarray],
        next_obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        self.next_action_masks[self.pos] = masks_from_infos(infos, self.n_envs, self.n_actions)
        super().add(obs, next_obs, action, reward, done, infos)

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None
    ) -> MaskableDictReplayBufferSamples:
        """``DictReplayBuffer._get_samples`` (the same env-index draw), plus the masks of the
        same rows."""
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        obs = self._normalize_obs(
            {key: o[batch_inds, env_indices, :] for key, o in self.observations.items()}, env
        )
        next_obs = self._normalize_obs(
            {key: o[batch_inds, env_indices, :] for key, o in self.next_observations.items()}, env
        )
        assert isinstance(obs, dict) and isinstance(next_obs, dict)
        dones = self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
        rewards = self.rewards[batch_inds, env_indices].reshape(-1, 1)
        return MaskableDictReplayBufferSamples(
            observations={key: self.to_torch(o) for key, o in obs.items()},
            actions=self.to_torch(self.actions[batch_inds, env_indices]),
            next_observations={key: self.to_torch(o) for key, o in next_obs.items()},
            dones=self.to_torch(dones).reshape(-1, 1),
            rewards=self.to_torch(self._normalize_reward(rewards, env)),
            discounts=None,
            next_action_masks=self.to_torch(self.next_action_masks[batch_inds, env_indices]),
        )


def masks_from_infos(infos: list[dict[str, Any]], n_envs: int, n_actions: int) -> np.ndarray:
    """(n_envs, N) bool from ``info["action_mask"]``; missing is an error, never all-True."""
    masks = np.empty((n_envs, n_actions), dtype=bool)
    for i, info in enumerate(infos):
        if MASK_INFO_KEY not in info:
            raise KeyError(
                f"step() info has no {MASK_INFO_KEY!r}: a masked buffer needs the mask of the "
                "resulting state with every transition"
            )
        masks[i] = np.asarray(info[MASK_INFO_KEY], dtype=bool).reshape(n_actions)
    return masks
