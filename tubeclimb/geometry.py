"""Planar geometry on numpy arrays (mm, rad), shared by the robot, planners and the env.

Everything here is vectorised over leading axes because the stance checker and the base
planner evaluate thousands of candidate poses per step; a Python loop per point would dominate
the run time. Points are float arrays of shape (..., 2); leading axes broadcast like numpy.
Frames: the plate frame (world) and the base frame (x forward, y left), related by the base
position ``base_xy`` in the plate frame and ``yaw``, the angle of base x in the plate frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

_EPS = 1e-12


def rot(yaw: ArrayLike) -> FloatArray:
    """Rotation matrices (..., 2, 2) for angles ``yaw`` (...) in rad (counter-clockwise)."""
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def to_base(xy: ArrayLike, base_xy: ArrayLike, yaw: ArrayLike) -> FloatArray:
    """Plate-frame points (..., 2) to the base frame: ``R(yaw)^T (xy - base_xy)``.

    ``base_xy`` (..., 2) and ``yaw`` (...) must broadcast against ``xy`` (..., 2) and
    ``xy[..., 0]``; the caller inserts axes (e.g. ``base[:, None]`` for per-leg feet).
    """
    d = np.asarray(xy, dtype=np.float64) - np.asarray(base_xy, dtype=np.float64)
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = d[..., 0], d[..., 1]
    return np.stack([c * x + s * y, -s * x + c * y], axis=-1)


def to_world(xy_base: ArrayLike, base_xy: ArrayLike, yaw: ArrayLike) -> FloatArray:
    """Base-frame points (..., 2) to the plate frame: ``base_xy + R(yaw) xy_base``."""
    p = np.asarray(xy_base, dtype=np.float64)
    yaw = np.asarray(yaw, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = p[..., 0], p[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1) + np.asarray(base_xy, dtype=np.float64)


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    """z component of the 2D cross product u x v."""
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def point_segment_distance(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Euclidean distance (...) from points ``p`` to segments ``a``-``b`` (all (..., 2)).

    A zero-length segment is treated as the point ``a``. Written on x/y components rather than
    ``sum(axis=-1)``: reductions over a length-2 axis are several times slower in numpy and
    this sits in the stance checker's inner loop.
    """
    p = np.asarray(p, dtype=np.float64)
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    abx, aby = b[..., 0] - a[..., 0], b[..., 1] - a[..., 1]
    apx, apy = p[..., 0] - a[..., 0], p[..., 1] - a[..., 1]
    den = abx * abx + aby * aby
    t = np.clip((apx * abx + apy * aby) / np.maximum(den, _EPS), 0.0, 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return np.sqrt(dx * dx + dy * dy)


def segments_intersect(
    a0: ArrayLike, a1: ArrayLike, b0: ArrayLike, b1: ArrayLike
) -> NDArray[np.bool_]:
    """Whether segments ``a0``-``a1`` and ``b0``-``b1`` (2D, (..., 2)) properly cross.

    Only proper crossings are detected here; touching and collinear overlap give distance 0
    in :func:`segment_segment_distance` through its endpoint terms anyway.
    """
    a0 = np.asarray(a0, dtype=np.float64)
    a1 = np.asarray(a1, dtype=np.float64)
    b0 = np.asarray(b0, dtype=np.float64)
    b1 = np.asarray(b1, dtype=np.float64)
    da = a1 - a0
    db = b1 - b0
    d1 = _cross(da, b0 - a0)
    d2 = _cross(da, b1 - a0)
    d3 = _cross(db, a0 - b0)
    d4 = _cross(db, a1 - b0)
    return (d1 * d2 < 0.0) & (d3 * d4 < 0.0)


def segment_segment_distance(
    a0: ArrayLike, a1: ArrayLike, b0: ArrayLike, b1: ArrayLike
) -> FloatArray:
    """Minimum distance (...) between 2D segments ``a0``-``a1`` and ``b0``-``b1`` ((..., 2)).

    In the plane the minimum over two segments is 0 if they cross, else it is attained at an
    endpoint of one of them, so four point-segment distances suffice (no iterative solver).
    """
    d = np.minimum(
        np.minimum(point_segment_distance(a0, b0, b1), point_segment_distance(a1, b0, b1)),
        np.minimum(point_segment_distance(b0, a0, a1), point_segment_distance(b1, a0, a1)),
    )
    return np.where(segments_intersect(a0, a1, b0, b1), 0.0, d)


def triangle_margin(point: ArrayLike, tri: ArrayLike) -> FloatArray:
    """Signed distance (...) from ``point`` (..., 2) to the boundary of ``tri`` (..., 3, 2).

    Positive inside (the distance to the nearest edge), negative outside (minus the distance to
    the triangle), zero on the boundary. Vertex order may be clockwise or counter-clockwise. A
    degenerate (zero-area) triangle has no inside, so every point gets ``-distance``. This is the
    stability margin of a support triangle when ``point`` is the base centre.
    """
    p = np.asarray(point, dtype=np.float64)
    t = np.asarray(tri, dtype=np.float64)
    v0, v1, v2 = t[..., 0, :], t[..., 1, :], t[..., 2, :]
    dist = np.minimum(
        np.minimum(point_segment_distance(p, v0, v1), point_segment_distance(p, v1, v2)),
        point_segment_distance(p, v2, v0),
    )
    area2 = _cross(v1 - v0, v2 - v0)
    sign = np.sign(area2)
    c0 = _cross(v1 - v0, p - v0) * sign
    c1 = _cross(v2 - v1, p - v1) * sign
    c2 = _cross(v0 - v2, p - v2) * sign
    inside = (c0 > 0.0) & (c1 > 0.0) & (c2 > 0.0) & (np.abs(area2) > _EPS)
    return np.where(inside, dist, -dist)


def point_rect_distance(p: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> FloatArray:
    """Distance (...) from points ``p`` (..., 2) to axis-aligned rectangles [lo, hi]; 0 inside."""
    p = np.asarray(p, dtype=np.float64)
    gap = np.maximum(np.maximum(np.asarray(lo) - p, p - np.asarray(hi)), 0.0)
    return np.sqrt(gap[..., 0] ** 2 + gap[..., 1] ** 2)


def segment_rect_distance(a: ArrayLike, b: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> FloatArray:
    """Distance (...) from segments ``a``-``b`` (..., 2) to axis-aligned rectangles [lo, hi].

    Zero when the segment touches or enters the rectangle. Otherwise the segment lies outside a
    convex set, so the minimum is attained against one of the four edges.
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    c00 = lo
    c11 = hi
    c10 = np.stack(np.broadcast_arrays(hi[..., 0], lo[..., 1]), axis=-1)
    c01 = np.stack(np.broadcast_arrays(lo[..., 0], hi[..., 1]), axis=-1)
    edges = ((c00, c10), (c10, c11), (c11, c01), (c01, c00))
    d = np.minimum.reduce([segment_segment_distance(a, b, e0, e1) for e0, e1 in edges])
    inside = (point_rect_distance(a, lo, hi) == 0.0) | (point_rect_distance(b, lo, hi) == 0.0)
    return np.where(inside, 0.0, d)
