"""Checks of MD3QN's constructor flags: each meaningless combination is a one-line error.

The head flags are MD3QN arguments, not policy kwargs; the per-leg options shape the per-leg
networks, so they need them; the mask slice must hold one flag per action of a flat
observation; the epsilon decay rate is a fraction. Kept apart from the algorithm so that it
reads as what it changes against ``DQN``.
"""

from __future__ import annotations

from typing import Any

from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from tubeclimb.agents.policies import DEFAULT_SWING_SLICE, check_swing_slice

#: MD3QN flags that are also the policy's (network) options.
HEAD_FLAGS = ("dueling", "per_leg", "share_trunk", "swing_slice")
#: The env attribute that declares where the observation holds the swing-leg one-hot,
#: ``(start, stop)`` (TubeClimb's envs set it). Read through ``VecEnv.get_attr``, so it reaches
#: the unwrapped env behind Monitor and other wrappers, in subprocesses too.
SWING_SLICE_ATTR = "swing_onehot_slice"


def declared_swing_slice(env: VecEnv | None) -> tuple[int, int] | None:
    """The swing one-hot slice every env of ``env`` declares, or None when one declares none.

    What ``per_leg=None`` turns on: a declaration, never a guess from the observation bounds
    (a foreign flat Box bounded to [0, 1] would pass any such guess). Envs that declare
    different slices cannot share one set of networks: a ``ValueError``.
    """
    if env is None or not env.has_attr(SWING_SLICE_ATTR):
        return None
    declared = env.get_attr(SWING_SLICE_ATTR)
    if any(value is None for value in declared):
        return None
    slices = {(int(value[0]), int(value[1])) for value in declared}
    if len(slices) != 1:
        raise ValueError(f"the envs declare different {SWING_SLICE_ATTR}: {sorted(slices)}")
    return slices.pop()


def checked_policy_kwargs(policy_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """A copy of ``policy_kwargs``, refused when it sets a head flag: the flags are set once,
    on the algorithm (and saved there)."""
    policy_kwargs = dict(policy_kwargs or {})
    for key in HEAD_FLAGS:
        if key in policy_kwargs:
            raise ValueError(
                f"policy_kwargs[{key!r}]: set {key} as an MD3QN argument, not a policy kwarg"
            )
    return policy_kwargs


def check_leg_options(per_leg: bool, share_trunk: bool, leg_batches: bool | None) -> None:
    """``share_trunk`` and ``leg_batches`` shape the per-leg networks: meaningless without."""
    if not per_leg:
        for name, value in (("share_trunk", share_trunk), ("leg_batches", leg_batches)):
            if value:
                raise ValueError(f"{name}=True needs per_leg networks (per_leg is False here)")


def check_exploration_decay(rate: float | None, unit: str) -> None:
    """The multiplicative epsilon decay: a rate in (0, 1] (or None, SB3's linear schedule),
    counted in env ``"step"``s or ``"episode"``s."""
    if rate is not None and not 0.0 < rate <= 1.0:
        raise ValueError(f"exploration_decay must be in (0, 1], got {rate}")
    if unit not in ("step", "episode"):
        raise ValueError(f"exploration_decay_unit must be 'step' or 'episode': {unit!r}")


def resolved_leg_options(
    per_leg: bool | None,
    swing_slice: tuple[int, int] | list[int] | None,
    share_trunk: bool,
    leg_batches: bool | None,
    env: VecEnv | None,
    observation_space: spaces.Space | None,
) -> tuple[bool, tuple[int, int], bool]:
    """``per_leg``, ``swing_slice`` and ``leg_batches`` with their defaults resolved, checked.

    ``per_leg=None``: on exactly where the env declares its one-hot
    (:func:`declared_swing_slice`); ``swing_slice=None``: the declared slice, else TubeClimb's
    ``(12, 16)``; ``leg_batches=None``: follows ``per_leg``. A loaded model has them all set
    already, so its env is not asked.
    """
    declared = None
    if per_leg is None or swing_slice is None:
        declared = declared_swing_slice(env)
    if swing_slice is None:
        swing_slice = DEFAULT_SWING_SLICE if declared is None else declared
    # save() stores tuples as lists; keep the slice a tuple so flags compare equal after load.
    resolved_slice = (int(swing_slice[0]), int(swing_slice[1]))
    if per_leg is None:
        per_leg = declared is not None
        check_leg_options(per_leg, share_trunk, leg_batches)
    if per_leg and observation_space is not None:
        check_swing_slice(resolved_slice, observation_space)
    return per_leg, resolved_slice, per_leg if leg_batches is None else leg_batches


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
