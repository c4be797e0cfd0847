"""Checks of MD3QN's constructor flags: each meaningless combination is a one-line error.

The per-leg options shape the per-leg networks, so they need them; the mask slice must hold
one flag per action of a flat observation. Kept apart from the algorithm so that it reads as
what it changes against ``DQN``.
"""

from __future__ import annotations

from gymnasium import spaces

#: MD3QN flags that are also the policy's (network) options.
HEAD_FLAGS = ("dueling", "per_leg", "share_trunk", "swing_slice")


def check_leg_options(per_leg: bool, share_trunk: bool, leg_batches: bool | None) -> None:
    """``share_trunk`` and ``leg_batches`` shape the per-leg networks: meaningless without."""
    if not per_leg:
        for name, value in (("share_trunk", share_trunk), ("leg_batches", leg_batches)):
            if value:
                raise ValueError(f"{name}=True needs per_leg networks (per_leg is False here)")


def checked_mask_slice(
    mask_slice: tuple[int, int] | list[int] | None,
    observation_space: spaces.Space | None,
    action_space: spaces.Space | None,
) -> tuple[int, int] | None:
    """``mask_slice`` as a tuple (saving turns it into a list), checked against the spaces."""
    if mask_slice is None:
        return None
    start, stop = int(mask_slice[0]), int(mask_slice[1])
    if observation_space is None or action_space is None:  # loading without an env
        return start, stop
    shape = getattr(observation_space, "shape", None)
    n_actions = getattr(action_space, "n", None)
    if (
        not isinstance(observation_space, spaces.Box)
        or not shape
        or len(shape) != 1
        or n_actions is None
        or stop - start != int(n_actions)
        or start < 0
        or stop > shape[0]
    ):
        raise ValueError(
            f"mask_slice {mask_slice} must span the {n_actions} action flags of a flat Box "
            f"observation (observation space: {type(observation_space).__name__} of shape "
            f"{shape})"
        )
    return start, stop
