"""How MD3QN picks actions: masked epsilon-greedy over a batch, and the warm-up's random moves.

Kept apart from :mod:`tubeclimb.agents.md3qn` so that the algorithm reads as what it changes
against SB3's ``DQN``; these functions hold the choice itself and take everything they use as
arguments (no model), so each reads, and tests, alone. The random draws come in ``DQN``'s
order: the epsilon coins first, then the greedy pass, then one draw per exploring row.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from tubeclimb.agents.masking import sample_valid_action
from tubeclimb.agents.policies import MD3QNPolicy

Observation = np.ndarray | dict[str, np.ndarray]


def acting_masks(
    observation: Observation,
    action_masks: np.ndarray | None,
    use_masking: bool,
    mask_slice: tuple[int, int] | None,
) -> np.ndarray | None:
    """The masks an agent acts on: None unless ``use_masking`` (an unmasked variant acts as
    trained); the given ones, else the observation's flags at ``mask_slice`` (when set)."""
    if not use_masking:
        return None
    if action_masks is not None or mask_slice is None:
        return action_masks
    start, stop = mask_slice
    return np.asarray(observation)[..., start:stop] > 0.5


def epsilon_greedy(
    policy: MD3QNPolicy,
    action_space: spaces.Discrete,
    observation: Observation,
    state: tuple[np.ndarray, ...] | None,
    episode_start: np.ndarray | None,
    masks: np.ndarray | None,
    exploration_rate: float,
    per_env: bool,
) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
    """``DQN.predict``'s epsilon-greedy choice, with ``masks`` restricting both the greedy
    and the random move: an array of the action space's shape for one observation, (n,) for
    n. Random moves come from ``action_space``'s own seeded generator (the model's, which
    ``set_random_seed`` seeds). ``per_env``: one epsilon coin per observation; else one for
    the batch, as ``DQN``."""
    vectorized = policy.is_vectorized_observation(observation)
    n_batch = batch_size(observation) if vectorized else 1
    coins = np.random.rand(n_batch if per_env else 1)
    explore = np.broadcast_to(coins < exploration_rate, (n_batch,))
    if explore.all():
        actions = np.zeros(n_batch, dtype=np.int64)
    else:
        greedy, state = policy.predict(observation, state, episode_start, False, action_masks=masks)
        actions = np.asarray(greedy).reshape(n_batch)
    mask_rows = None if masks is None else np.asarray(masks, dtype=bool).reshape(n_batch, -1)
    for i in np.flatnonzero(explore):
        actions[i] = sample_valid_action(action_space, None if mask_rows is None else mask_rows[i])
    return (actions if vectorized else np.asarray(actions[0])), state


def warmup_actions(
    action_space: spaces.Discrete, masks: np.ndarray | None, n_envs: int
) -> np.ndarray:
    """Before ``learning_starts``: one uniform draw among each env's valid actions (all of
    them without masks), where SB3's DQN draws from the whole action space."""
    rows = [None if masks is None else masks[i] for i in range(n_envs)]
    return np.array([sample_valid_action(action_space, row) for row in rows])


def decayed_exploration_rate(initial: float, final: float, rate: float, count: int) -> float:
    """The paper's multiplicative epsilon decay, ``max(eps_min, eps_start * rate ** count)``,
    ``count`` being the env steps or episodes done so far: a function of the count alone, so a
    resumed run, whose count comes back with the model, continues where it stopped."""
    return float(max(final, initial * rate**count))


def batch_size(observation: Observation) -> int:
    """The number of observations in a vectorized observation (flat or ``Dict``)."""
    if isinstance(observation, dict):
        return int(next(iter(observation.values())).shape[0])
    return int(observation.shape[0])
