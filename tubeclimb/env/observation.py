"""Observation layout of the gait MDP (float32, one flat vector).

Index      Content                                                   Unit
0:2        goal relative to the base, base frame                     mm / pitch
2:4        cos(r), sin(r): the base yaw modulo the lattice symmetry  -
4:12       feet lf, rf, rb, lb relative to the base, base frame      mm / pitch (x, y per leg)
12:16      one-hot of the swing leg (lf, rf, rb, lb)                 -
16:16+N    landability flags of the N foot-points of the swing leg   0 / 1

The swing one-hot sits at the fixed :data:`SWING_ONEHOT` so per-leg Q-networks can route on it
without knowing N; the flags are always the tail, :data:`MASK_SLICE`. Distances are divided by
the pitch so the same network sizes suit every plate.

Everything is in the base frame, and of the yaw only its residual ``r`` (``yaw = k * step + r``,
:func:`tubeclimb.robot.headings.split_heading`) is shown: at every heading that is a symmetry of
the lattice the entries are (1, 0), as at yaw 0, so one policy serves all those headings (its
action ``i`` is yaw 0's offset ``i`` turned with the base). The compiled writer puts the yaw's
own cos and sin there; the environment then writes the residual's.

The environment writes the vector in compiled code
(:func:`tubeclimb.env.compiled.step.build_observation_nb`); its plain-Python definition is
:func:`tubeclimb.env.reference.build_observation`.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

GOAL_SLICE = slice(0, 2)
YAW_SLICE = slice(2, 4)
FEET_SLICE = slice(4, 12)
SWING_ONEHOT = slice(12, 16)
MASK_START = 16
MASK_SLICE = slice(MASK_START, None)


def observation_space(n_actions: int, distance_bound: float) -> spaces.Box:
    """Box of the layout above; ``distance_bound`` (pitches) bounds the goal and feet entries."""
    low = np.zeros(MASK_START + n_actions, dtype=np.float32)
    high = np.ones(MASK_START + n_actions, dtype=np.float32)
    for part in (GOAL_SLICE, FEET_SLICE):
        low[part], high[part] = -distance_bound, distance_bound
    low[YAW_SLICE] = -1.0
    return spaces.Box(low=low, high=high, dtype=np.float32)
