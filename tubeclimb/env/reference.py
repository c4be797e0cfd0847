"""The numpy references of the environment's compiled step, which only the tests call.

The environment computes a step's numbers and its observation in compiled code
(:mod:`tubeclimb.env.compiled.step`): on this class of machine one line of interpreted Python
costs ~0.1-0.3 us and a step needs ~150 of them. The definitions stay here, in plain numpy and
Python, the way JAX keeps ``lax_reference.py`` beside its primitives: a reader looks a
quantity up here, and the tests hold the compiled twins to these functions on many random
moves (``tests/env/test_fastpaths.py``). Nothing in the package calls them.

The other references (:mod:`tubeclimb.env.support`, :class:`tubeclimb.env.masks.LandingOracle`,
:class:`tubeclimb.env.episodes.EpisodeSampler`, :func:`tubeclimb.geometry.triangle_margin`)
are a route of their own as well (``compiled_masks: false``, and the fallback near keep-out
zones), so they stay where they are used.

All lengths mm, plate frame. The reward inputs are defined in :mod:`tubeclimb.env.reward`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.observation import MASK_START, SWING_ONEHOT

FloatArray = NDArray[np.float64]


def motion_direction(base: FloatArray, goal: FloatArray, fallback: FloatArray) -> FloatArray:
    """Unit vector from ``base`` to ``goal``; ``fallback`` (a unit vector) when they coincide.

    Plain floats: per step this is a 2-vector, for which numpy's call overhead is most of the
    cost.
    """
    dx, dy = float(goal[0]) - float(base[0]), float(goal[1]) - float(base[1])
    norm = math.hypot(dx, dy)
    if norm < 1e-9:
        return np.asarray(fallback, dtype=np.float64)
    return np.array([dx / norm, dy / norm])


def max_progress(offsets_xy: FloatArray, valid: NDArray[np.bool_], direction: FloatArray) -> float:
    """``d_max``: the largest displacement along ``direction`` among the leg's valid offsets (mm).

    If no valid offset moves forward at all (never on a sane workspace), the longest valid
    offset is used so the progress term stays bounded (1 mm without any valid offset).
    """
    along = offsets_xy[valid] @ direction
    if along.size and float(along.max()) > 1e-9:
        return float(along.max())
    lengths = np.linalg.norm(offsets_xy[valid], axis=-1) if along.size else np.ones(1)
    return float(max(lengths.max(), 1e-9))


def point_line_distance(point: FloatArray, line_a: FloatArray, line_b: FloatArray) -> float:
    """Distance (mm) from ``point`` to the infinite line through ``line_a`` and ``line_b``."""
    ax, ay = float(line_a[0]), float(line_a[1])
    dx, dy = float(line_b[0]) - ax, float(line_b[1]) - ay
    rx, ry = float(point[0]) - ax, float(point[1]) - ay
    norm = math.hypot(dx, dy)
    if norm < 1e-9:
        return math.hypot(rx, ry)
    return abs(dx * ry - dy * rx) / norm


def centroid_distances(
    support_tri: FloatArray, base: FloatArray, line_a: FloatArray, line_b: FloatArray
) -> tuple[float, float]:
    """``(l_cb, l_cl)`` in mm for the support triangle (3, 2) and the base after the motion."""
    (ax, ay), (bx, by), (cx, cy) = np.asarray(support_tri, dtype=np.float64).tolist()
    centroid = (((ax + bx) + cx) / 3.0, ((ay + by) + cy) / 3.0)
    l_cb = math.hypot(centroid[0] - float(base[0]), centroid[1] - float(base[1]))
    return l_cb, point_line_distance(centroid, line_a, line_b)  # type: ignore[arg-type]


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
