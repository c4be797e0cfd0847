"""Next-state masks for envs that follow sb3-contrib's protocol: ``action_masks()`` only.

The masked targets need the mask of every stored next state. TubeClimb envs report it in
``info["action_mask"]``; an env written for sb3-contrib only answers ``action_masks()``, which
after a step gives the masks of the states the envs are in now. For an env whose episode has
just ended the vectorised env has already reset it, so those are the reset state's masks and
the terminal state's mask is gone. In its place:

- the flags of the terminal observation at ``mask_slice``, when the observation has them;
- all actions valid otherwise. Where the episode terminated, any mask is as good: a terminal
  next state is not bootstrapped (the target is ``r + (1 - done) * ...`` with ``done`` 1). After
  a time-limit truncation SB3 bootstraps it (``done`` counts as 0 there); all-valid then makes
  the target the unmasked max of the next state's Q-values.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

from tubeclimb.agents.buffers import MASK_INFO_KEY


def infos_with_next_masks(
    infos: list[dict[str, Any]],
    dones: np.ndarray,
    current_masks: np.ndarray,
    mask_slice: tuple[int, int] | None,
    vec_normalize: VecNormalize | None = None,
) -> list[dict[str, Any]]:
    """Copies of a step's ``infos``, each with ``info["action_mask"]`` (kept where the env set
    it): ``current_masks`` (n_envs, N), the VecEnv's ``action_masks()`` after the step, for the
    envs still in their episode; the rule above for those whose episode ended."""
    current = np.asarray(current_masks, dtype=bool).reshape(len(infos), -1)
    filled = []
    for i, info in enumerate(infos):
        if MASK_INFO_KEY in info:
            filled.append(info)
            continue
        mask = current[i]
        if dones[i]:
            mask = np.ones_like(mask)
            terminal = info.get("terminal_observation")
            if mask_slice is not None and terminal is not None:
                if vec_normalize is not None:  # the flags as the env wrote them
                    terminal = vec_normalize.unnormalize_obs(terminal)
                mask = np.asarray(terminal)[mask_slice[0] : mask_slice[1]] > 0.5
        filled.append({**info, MASK_INFO_KEY: mask})
    return filled
