"""Observation layout of the gait MDP (float32, one flat vector).

Index      Content                                                   Unit
0:2        goal relative to the base, base frame                     mm / pitch
2:4        cos(yaw), sin(yaw) of the base                            -
4:12       feet lf, rf, rb, lb relative to the base, base frame      mm / pitch (x, y per leg)
12:16      one-hot of the swing leg (lf, rf, rb, lb)                 -
16:16+N    landability flags of the N foot-points of the swing leg   0 / 1

The swing one-hot sits at the fixed :data:`SWING_ONEHOT` so per-leg Q-networks can route on it
without knowing N; the flags are always the tail, :data:`MASK_SLICE`. Distances are divided by
the pitch so the same network sizes suit every plate.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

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


def build_observation(
    base: NDArray[np.float64],
    yaw: float,
    goal: NDArray[np.float64],
    feet_xy: NDArray[np.float64],
    swing: int,
    mask: NDArray[np.bool_],
    pitch: float,
    distance_bound: float,
) -> NDArray[np.float32]:
    """The observation vector of one state (clipped into the space's distance bound).

    Sixteen numbers from five points: plain floats written in one assignment, since numpy's
    per-call overhead on arrays this small costs more than the arithmetic (the environment
    builds one per step).
    """
    obs = np.empty(MASK_START + mask.shape[0], dtype=np.float32)
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = float(base[0]), float(base[1])
    (gx, gy), feet = goal.tolist(), feet_xy.tolist()
    head: list[float] = []
    for x, y in ((gx, gy), (c, s), *feet):
        if len(head) == 2:  # the heading entries, (cos, sin) as they are
            head += (x, y)
            continue
        dx, dy = x - bx, y - by
        for v in ((c * dx + s * dy) / pitch, (-s * dx + c * dy) / pitch):
            # a comparison chain: builtin min/max calls cost more than the rest of the loop
            if v > distance_bound:
                v = distance_bound
            elif v < -distance_bound:
                v = -distance_bound
            head.append(v)
    head += (0.0, 0.0, 0.0, 0.0)
    head[SWING_ONEHOT.start + swing] = 1.0
    obs[:MASK_START] = head
    obs[MASK_START:] = mask
    return obs
