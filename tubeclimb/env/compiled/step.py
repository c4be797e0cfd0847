"""The per-step numbers of the environment in two compiled calls: the move's geometry (reward
inputs and metrics) and the observation vector.

The definitions live in plain Python: :mod:`tubeclimb.env.reference` (progress ``d``,
``d_max``, centroid distances, the observation vector; the meaning of each in
:mod:`tubeclimb.env.reward` and :mod:`tubeclimb.env.observation`),
:mod:`tubeclimb.env.metrics` (stride, deviation) and
:func:`tubeclimb.geometry.triangle_margin` (stability margin). This module computes the same
quantities with the same formulas; tests compare the two routes on many steps. Why compile
them: on this class of machine one line of interpreted Python costs ~0.1-0.3 us, and a step
needs ~150 such lines of small-vector arithmetic, which cost more than the whole landing mask
does. The reward *formula* (the weights applied to these inputs) stays in Python
(:func:`tubeclimb.env.reward.step_reward`), where a reader looks for it.

All lengths mm, plate frame.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.support import triangle_margin_nb

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Entries of :func:`step_geometry_nb`'s ``out``.
PROGRESS, D_MAX, MARGIN, L_CB, L_CL, DISTANCE, STRIDE = range(7)
N_NUMBERS = 7


@numba.njit(cache=True)
def step_geometry_nb(
    base: FloatArray,
    goal: FloatArray,
    fallback: FloatArray,
    start: FloatArray,
    feet_xy: FloatArray,
    swing: int,
    new_ij: IntArray,
    basis: FloatArray,
    target: FloatArray,
    leg_offsets: FloatArray,
    trajectory_step: float,
    out: FloatArray,
) -> FloatArray:
    """The numbers of one valid move into ``out`` (:data:`N_NUMBERS`), the swing foot's new
    centre into ``feet_xy``, and the base trajectory (K + 1, 2) followed by each new sample's
    deviation from the start-goal segment (K, in column 0 of K more rows): one array, since
    numba makes every array it returns at some cost.

    ``base``: the base before the move; ``feet_xy`` (4, 2): the feet before it, updated in
    place; the ``swing`` foot goes to hole ``new_ij``, whose centre is ``Lattice.to_xy``'s
    formula with the lattice ``basis`` (columns a1, a2); its support triangle for the next
    swing is the other three feet; ``target``: the base after the motion; ``leg_offsets``
    (K, 2): the swing leg's valid offsets (for ``d_max``); ``fallback``: the unit direction
    used when the base sits on the goal.
    """
    ox, oy = feet_xy[swing, 0], feet_xy[swing, 1]
    i, j = np.float64(new_ij[0]), np.float64(new_ij[1])
    feet_xy[swing, 0] = i * basis[0, 0] + j * basis[0, 1]
    feet_xy[swing, 1] = i * basis[1, 0] + j * basis[1, 1]
    feet_new = feet_xy
    next_swing = (swing + 1) % 4
    # motion_direction: from the base (before the move) to the goal
    dx, dy = goal[0] - base[0], goal[1] - base[1]
    norm = math.hypot(dx, dy)
    if norm < 1e-9:
        ux, uy = fallback[0], fallback[1]
    else:
        ux, uy = dx / norm, dy / norm
    nx, ny = feet_new[swing, 0], feet_new[swing, 1]
    out[PROGRESS] = (nx - ox) * ux + (ny - oy) * uy
    # max_progress: the largest displacement along u among the leg's valid offsets
    best = -np.inf
    for r in range(leg_offsets.shape[0]):
        best = max(best, leg_offsets[r, 0] * ux + leg_offsets[r, 1] * uy)
    if leg_offsets.shape[0] and best > 1e-9:
        out[D_MAX] = best
    else:
        longest = 1.0 if leg_offsets.shape[0] == 0 else 0.0
        for r in range(leg_offsets.shape[0]):
            longest = max(longest, math.hypot(leg_offsets[r, 0], leg_offsets[r, 1]))
        out[D_MAX] = max(longest, 1e-9)
    # the support triangle of the next swing, and the base after the motion
    tri = np.empty((3, 2))
    v = 0
    for leg in range(4):
        if leg != next_swing:
            tri[v, 0], tri[v, 1] = feet_new[leg, 0], feet_new[leg, 1]
            v += 1
    tx, ty = target[0], target[1]
    out[MARGIN] = triangle_margin_nb(tx, ty, tri)
    cx = ((tri[0, 0] + tri[1, 0]) + tri[2, 0]) / 3.0
    cy = ((tri[0, 1] + tri[1, 1]) + tri[2, 1]) / 3.0
    out[L_CB] = math.hypot(cx - tx, cy - ty)
    # point_line_distance of the centroid to the start-goal line
    ax, ay = start[0], start[1]
    lx, ly = goal[0] - ax, goal[1] - ay
    rx, ry = cx - ax, cy - ay
    line = math.hypot(lx, ly)
    out[L_CL] = math.hypot(rx, ry) if line < 1e-9 else abs(lx * ry - ly * rx) / line
    out[DISTANCE] = math.hypot(goal[0] - tx, goal[1] - ty)
    out[STRIDE] = math.hypot(nx - ox, ny - oy)
    # segment_samples: the straight trajectory, first sample the base, last the target
    sx, sy = tx - base[0], ty - base[1]
    n = max(1, math.ceil(math.sqrt(sx * sx + sy * sy) / trajectory_step - 1e-12))
    both = np.empty((2 * n + 1, 2))
    for i in range(n + 1):
        t = i / n
        both[i, 0] = base[0] + t * sx
        both[i, 1] = base[1] + t * sy
    both[n, 0], both[n, 1] = tx, ty
    # EpisodeMetrics._deviations of the new samples: distance to the start-goal segment
    den = max(lx * lx + ly * ly, 1e-12)
    for i in range(1, n + 1):
        px, py = both[i, 0] - ax, both[i, 1] - ay
        t = min(max((px * lx + py * ly) / den, 0.0), 1.0)
        ex, ey = px - t * lx, py - t * ly
        both[n + i, 0] = math.sqrt(ex * ex + ey * ey)
        both[n + i, 1] = 0.0
    return both


def split_trajectory(both: FloatArray) -> tuple[FloatArray, FloatArray]:
    """:func:`step_geometry_nb`'s array as (trajectory (K + 1, 2), deviations (K,)) views."""
    n = both.shape[0] // 2
    return both[: n + 1], both[n + 1 :, 0]


@numba.njit(cache=True)
def build_observation_nb(
    obs: NDArray[np.float32],
    base: FloatArray,
    c: float,
    s: float,
    goal: FloatArray,
    feet_xy: FloatArray,
    swing: int,
    mask: NDArray[np.bool_],
    pitch: float,
    bound: float,
) -> None:
    """:func:`tubeclimb.env.reference.build_observation` into ``obs`` (16 + N,), float32.

    ``c``, ``s``: cos and sin of the base yaw.
    """
    for p in range(5):
        x, y = (goal[0], goal[1]) if p == 0 else (feet_xy[p - 1, 0], feet_xy[p - 1, 1])
        dx, dy = x - base[0], y - base[1]
        col = 0 if p == 0 else 2 + 2 * p
        obs[col] = min(max((c * dx + s * dy) / pitch, -bound), bound)
        obs[col + 1] = min(max((-s * dx + c * dy) / pitch, -bound), bound)
    obs[2], obs[3] = c, s
    for k in range(4):
        obs[12 + k] = 1.0 if k == swing else 0.0
    for a in range(mask.shape[0]):
        obs[16 + a] = 1.0 if mask[a] else 0.0
