"""The stable desired base position: the paper's KKT problem plus the stability constraint.

The paper's desired base position is the point of the bounding rectangle of the three
supporting feet nearest the destination (section 4.2), and its only feasibility test is IK.
This MDP also requires the next support triangle to hold the base with a stability margin of
at least the threshold (a hard constraint: a toe pulled out of a hole while the base is outside
the triangle tips the robot). The bounding rectangle of a triangle is twice its area, so the
rectangle's nearest point is typically some 40 mm outside the stable region on the reference
robot, beyond any sensible local search. We therefore add the three edge constraints of the
triangle shrunk by the threshold to the same convex problem:

    minimise ||x - d||  s.t.  lo <= R(yaw)^T x <= hi          (rectangle, heading frame)
                              n_e . x <= n_e . v_e - t        (each triangle edge e)

It is solved in closed form by enumerating KKT active sets of size 0, 1 and 2 (seven
half-planes: 1 + 7 + 21 candidate points) and keeping the primal-feasible candidate nearest
``d``: in the plane the projection onto a non-empty convex polygon has at most two active
constraints, so it is among the candidates, and no feasible point is nearer. The base motion
planner then searches and plans the trajectory around this point.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
from numpy.typing import NDArray

from tubeclimb.planners.kkt import support_rectangles

FloatArray = NDArray[np.float64]

#: Slack (mm) when testing a candidate against the half-planes: absorbs rounding only.
REGION_TOL = 1e-9
_PAIRS = {h: np.array(list(combinations(range(h), 2)), dtype=np.int64) for h in (7,)}


def support_halfplanes(
    support_feet: FloatArray,
    yaw: float,
    rect_margin: float,
    threshold: float,
    centre: FloatArray | None = None,
    max_offset: float = np.inf,
) -> tuple[FloatArray, FloatArray]:
    """Half-planes ``normals . x <= offsets`` of the stable region, (C, 7, 2) and (C, 7).

    ``support_feet`` (C, 3, 2) in the plate frame, mm. Rows 0-3: the bounding rectangle of the
    feet (heading frame) shrunk by ``rect_margin`` (the planner's
    :func:`~tubeclimb.planners.kkt.support_rectangles`), intersected with the square of half-size
    ``max_offset`` around ``centre`` (C, 2) when given (two heading-aligned boxes intersect in a
    box); rows 4-6: the triangle's edges moved inward by ``threshold``. A degenerate (collinear)
    triangle gets an impossible constraint, so its region is empty.
    """
    feet = np.asarray(support_feet, dtype=np.float64)
    c, s = np.cos(yaw), np.sin(yaw)
    lo, hi, _ = support_rectangles(feet, yaw, rect_margin)  # (C, 2) heading frame
    x_lo, x_hi, y_lo, y_hi = lo[:, 0], hi[:, 0], lo[:, 1], hi[:, 1]
    if centre is not None and np.isfinite(max_offset):
        cx = centre[:, 0] * c + centre[:, 1] * s
        cy = centre[:, 1] * c - centre[:, 0] * s
        x_lo, x_hi = np.maximum(x_lo, cx - max_offset), np.minimum(x_hi, cx + max_offset)
        y_lo, y_hi = np.maximum(y_lo, cy - max_offset), np.minimum(y_hi, cy + max_offset)
    n_c = feet.shape[0]
    normals = np.empty((n_c, 7, 2))
    offsets = np.empty((n_c, 7))
    normals[:, 0:4] = np.array([[-c, -s], [c, s], [s, -c], [-s, c]])
    offsets[:, 0], offsets[:, 1], offsets[:, 2], offsets[:, 3] = -x_lo, x_hi, -y_lo, y_hi
    edge = np.roll(feet, -1, axis=1) - feet  # edges v0v1, v1v2, v2v0
    e0, e1 = feet[:, 1] - feet[:, 0], feet[:, 2] - feet[:, 0]
    area2 = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    sign = np.where(area2 >= 0.0, 1.0, -1.0)[:, None]
    ox, oy = edge[..., 1] * sign, -edge[..., 0] * sign  # outward normals
    length = np.maximum(np.hypot(ox, oy), 1e-12)
    normals[:, 4:, 0], normals[:, 4:, 1] = ox / length, oy / length
    offsets[:, 4:] = (ox * feet[..., 0] + oy * feet[..., 1]) / length - threshold
    offsets[np.abs(area2) < 1e-9, 4] = -np.inf
    return normals, offsets


def project_onto_region(
    destination: FloatArray, normals: FloatArray, offsets: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Nearest point (C, 2) of each region ``normals . x <= offsets`` to ``destination`` (2,).

    Returns the points and ``ok`` (C,): False where the region is empty (points are NaN).
    """
    d = np.asarray(destination, dtype=np.float64)
    n_c, n_h = offsets.shape
    nx, ny = normals[..., 0], normals[..., 1]
    with np.errstate(invalid="ignore"):
        slack = nx * d[0] + ny * d[1] - offsets  # (C, H): > 0 where d violates the constraint
        sx, sy = d[0] - slack * nx, d[1] - slack * ny  # projections onto each line
        i, j = _PAIRS[n_h][:, 0], _PAIRS[n_h][:, 1]
        det = nx[:, i] * ny[:, j] - ny[:, i] * nx[:, j]
        bad = np.abs(det) <= 1e-12
        det = np.where(bad, 1.0, det)
        px = (offsets[:, i] * ny[:, j] - offsets[:, j] * ny[:, i]) / det
        py = (nx[:, i] * offsets[:, j] - nx[:, j] * offsets[:, i]) / det
        px[bad] = np.nan
        cx = np.concatenate([np.full((n_c, 1), d[0]), sx, px], axis=1)  # (C, K)
        cy = np.concatenate([np.full((n_c, 1), d[1]), sy, py], axis=1)
        viol = cx[:, :, None] * nx[:, None, :] + cy[:, :, None] * ny[:, None, :]
        feasible = np.all(viol <= offsets[:, None, :] + REGION_TOL, axis=-1) & np.isfinite(cx)
        dist = np.where(feasible, (cx - d[0]) ** 2 + (cy - d[1]) ** 2, np.inf)
    best = np.argmin(dist, axis=1)
    rows = np.arange(n_c)
    ok = np.isfinite(dist[rows, best])
    out = np.stack([cx[rows, best], cy[rows, best]], axis=-1)
    out[~ok] = np.nan
    return out, ok


def snap_inside(
    points: FloatArray,
    normals: FloatArray,
    offsets: FloatArray,
    lattice_basis: FloatArray,
    subdivisions: int,
) -> FloatArray:
    """Round points (C, 2) to the lattice grid refined ``subdivisions`` times, staying inside.

    The grid ``{(i a1 + j a2) / subdivisions}`` is invariant under lattice translations, so a
    snapped point has the same position relative to the feet wherever the robot stands: the
    relative state space becomes discrete and landability results can be memoised exactly.
    Of the four grid corners around a point the nearest one inside its region wins; a point
    whose region holds none of them (a region smaller than a grid cell) is left unsnapped.
    """
    inv = np.linalg.inv(lattice_basis)
    frac = points @ inv.T * subdivisions  # (C, 2)
    base = np.floor(frac)
    corners = base[:, None, :] + np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=np.float64)
    xy = corners @ lattice_basis.T / subdivisions  # (C, 4, 2)
    inside = in_region(xy, normals, offsets)
    dist = np.where(inside, np.linalg.norm(xy - points[:, None, :], axis=-1), np.inf)
    best = np.argmin(dist, axis=1)
    rows = np.arange(points.shape[0])
    return np.where(np.isfinite(dist[rows, best])[:, None], xy[rows, best], points)


def in_region(points: FloatArray, normals: FloatArray, offsets: FloatArray) -> NDArray[np.bool_]:
    """Whether points (C, M, 2) lie in their regions ``normals . x <= offsets`` ((C, H, 2),
    (C, H)), with the rounding slack of :func:`project_onto_region`: (C, M) bool.

    One formula for every membership test (projection, snapping, base-motion end points), so a
    point that one stage put inside a region is inside for the next stage too.
    """
    nx, ny = normals[:, None, :, 0], normals[:, None, :, 1]
    proj = points[..., 0, None] * nx + points[..., 1, None] * ny
    return np.all(proj <= offsets[:, None, :] + REGION_TOL, axis=-1)
