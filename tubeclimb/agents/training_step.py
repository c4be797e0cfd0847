"""What one MD3QN gradient step computes: the batch, the bootstrap values and the TD loss.

Kept apart from :mod:`tubeclimb.agents.md3qn` so that the algorithm reads as what it changes
against SB3's ``DQN``; like :mod:`tubeclimb.agents.acting`, these functions take everything
they use as arguments (no model). ``MD3QN.train`` runs the loop around them (learning rate,
optimizer, gradient clipping, logging) and its methods ``next_state_values`` and
``current_q_values`` are what :func:`td_loss` calls, so a subclass or a test can replace
either on the model.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize
from torch.nn import functional as F

from tubeclimb.agents.buffers import LegReplayBuffer
from tubeclimb.agents.masking import bootstrap_values
from tubeclimb.agents.policies import MaskedQNetwork
from tubeclimb.agents.targets import LazyLegTargets


def next_state_values(
    target: MaskedQNetwork,
    online: MaskedQNetwork | None,
    next_observations: th.Tensor,
    masks: th.Tensor | None,
    lazy_targets: LazyLegTargets | None,
) -> th.Tensor:
    """Bootstrap values (B, 1) of the next states.

    ``online`` given (double Q): its (masked) argmax, valued by ``target``; None: the target
    network's own (masked) max. ``masks`` None: no masking. Next states without a valid action
    are worth 0. With per-leg networks, the online and target networks route the rows once,
    together; ``lazy_targets``, when the Polyak steps wait per leg, brings the targets of the
    legs read up to date first.
    """
    legs = target.swing_legs_on_host(next_observations)
    if lazy_targets is not None and legs is not None:
        lazy_targets.flush(np.unique(legs))
    target_raw = target.raw(next_observations, legs)
    if online is None:
        chooser = target.q_net.aggregate(target_raw)
    else:
        chooser = online(next_observations, legs)
    return bootstrap_values(target_raw, chooser, masks, target.q_net.aggregate_at)


def td_loss(
    replay_data: Any,
    leg: int | None,
    gamma: float,
    next_values: Callable[[th.Tensor, th.Tensor | None], th.Tensor],
    current_values: Callable[[th.Tensor, th.Tensor, int | None], th.Tensor],
) -> th.Tensor:
    """SB3's DQN loss of one batch: the smooth L1 distance between ``current_values`` of the
    stored actions and the TD targets ``r + (1 - done) * discount * next_values`` (no
    gradient through the targets). ``leg``: the batch's swing leg, when it is one leg's."""
    # For n-step replay, the discount is gamma**n (smaller after an early termination).
    discounts = replay_data.discounts if replay_data.discounts is not None else gamma
    next_masks = getattr(replay_data, "next_action_masks", None)
    with th.no_grad():
        next_q_values = next_values(replay_data.next_observations, next_masks)
        target_q_values = replay_data.rewards + (1 - replay_data.dones) * discounts * next_q_values
    current_q_values = current_values(replay_data.observations, replay_data.actions.long(), leg)
    return F.smooth_l1_loss(current_q_values, target_q_values)


def sample_batch(
    buffer: ReplayBuffer | None,
    batch_size: int,
    vec_normalize_env: VecNormalize | None,
    env_index: int | None,
) -> tuple[Any, int | None]:
    """SB3's uniform sample, and None; with an ``env_index`` (per-leg training), a batch of
    the transitions of the leg stored last in that environment, and that leg (the caller lets
    environments take turns when there are several)."""
    if env_index is None:
        return buffer.sample(batch_size, env=vec_normalize_env), None  # type: ignore[union-attr]
    assert isinstance(buffer, LegReplayBuffer)
    leg = buffer.last_leg(env_index)
    return buffer.sample(batch_size, env=vec_normalize_env, leg=leg), leg
