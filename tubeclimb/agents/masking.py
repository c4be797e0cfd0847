"""Action-mask helpers shared by the policy (greedy choice), the algorithm (random choice) and the
double-Q target.

Convention (sb3-contrib's): a mask is a boolean array over the N actions, True = valid. A state
may have no valid action at all (a dead end); every helper says what it does then instead of
silently returning action 0 or producing ``-inf`` values that turn into NaN.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch as th
from gymnasium import spaces
from numpy.typing import NDArray


def masked_argmax(q_values: th.Tensor, masks: th.Tensor | None) -> th.Tensor:
    """Index of the best valid action per row of ``q_values`` (B, N).

    Invalid actions are set to ``-inf`` before the argmax, the "mask layer behind the output
    layer" of the paper. A row without any valid action falls back to the plain argmax: the
    caller then acts as the unmasked agent would (and the environment ends the episode), and
    target computations zero that row's value (see :func:`has_valid_action`).
    """
    if masks is None:
        return q_values.argmax(dim=1)
    masked = th.where(masks, q_values, -th.inf)
    return th.where(masks.any(dim=1), masked.argmax(dim=1), q_values.argmax(dim=1))


def masked_argmax_from_host(q_values: th.Tensor, masks: NDArray[np.bool_]) -> th.Tensor:
    """:func:`masked_argmax` for masks (B, N) held in host memory (acting): the same choice,
    with the any-valid test done on the host, so the common case is two torch ops, not five."""
    valid = masks.any(axis=1)
    choice = th.where(th.as_tensor(masks, device=q_values.device), q_values, -th.inf).argmax(1)
    if valid.all():
        return choice
    return th.where(th.as_tensor(valid, device=q_values.device), choice, q_values.argmax(dim=1))


def target_argmax(q_values: th.Tensor, masks: th.Tensor) -> th.Tensor:
    """(B, 1) index of the best valid action for a bootstrap target; any index at dead ends.

    The target path zeroes a dead end's value (:func:`has_valid_action`), so it needs no
    fallback choice there, only a finite value to multiply: the index falls on some action of
    the row (the all ``-inf`` row's argmax), whose Q-value is finite. Two kernels fewer than
    :func:`masked_argmax`, once per gradient step.
    """
    return th.where(masks, q_values, -th.inf).argmax(dim=1, keepdim=True)


def has_valid_action(masks: th.Tensor) -> th.Tensor:
    """(B, 1) float: 1 where the state has a valid action, 0 at dead ends."""
    return masks.any(dim=1, keepdim=True).to(th.float32)


def bootstrap_values(
    target_out: th.Tensor,
    chooser: th.Tensor,
    masks: th.Tensor | None,
    value_of: Callable[[th.Tensor, th.Tensor], th.Tensor],
) -> th.Tensor:
    """``value_of(target_out, a)`` (B, 1) at the chooser's greedy (masked) action ``a``; 0 at
    next states without a valid action (the double-Q and plain targets: ``chooser`` is the
    online or the target network's Q-values)."""
    if masks is None:
        return value_of(target_out, chooser.argmax(dim=1, keepdim=True))
    return value_of(target_out, target_argmax(chooser, masks)) * has_valid_action(masks)


def as_mask_tensor(
    masks: NDArray[np.bool_] | th.Tensor, n_actions: int, device: th.device
) -> th.Tensor:
    """Masks from numpy (any of (N,), (B, N), (B * N,)) as a (B, N) bool tensor on ``device``."""
    return th.as_tensor(masks, device=device).to(th.bool).reshape(-1, n_actions)


def sample_valid_action(space: spaces.Discrete, mask: NDArray[np.bool_] | None) -> int:
    """Uniform random action among the valid ones, drawn from ``space``'s own seeded generator.

    ``Discrete.sample(mask=...)`` needs an ``np.int8`` mask and returns ``space.start`` without
    a word when nothing is valid; here a dead end draws uniformly from all actions instead, the
    same fallback as :func:`masked_argmax`.
    """
    if mask is None or not mask.any():
        return int(space.sample())
    return int(space.sample(mask=mask.astype(np.int8)))
