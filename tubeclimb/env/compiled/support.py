"""The stable region of one landing and the stability margin: the compiled twins of
:mod:`tubeclimb.env.support` (one region per call) and ``tubeclimb.geometry.triangle_margin``.

A region is seven half-planes ``nrm . x <= off`` (the support rectangle, possibly cut by the
square around the feet's centre, and the support triangle shrunk by the threshold).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.jit import TOL, inline, no_refcount

FloatArray = NDArray[np.float64]


@inline
def in_region_nb(x: float, y: float, nrm: FloatArray, off: FloatArray) -> bool:
    for h in range(off.shape[0]):  # noqa: SIM110 (a loop compiles; a generator would not)
        if not x * nrm[h, 0] + y * nrm[h, 1] <= off[h] + TOL:
            return False
    return True


@no_refcount
def support_halfplanes_nb(
    sup: FloatArray,
    c: float,
    s: float,
    rect_margin: float,
    threshold: float,
    cx: float,
    cy: float,
    max_offset: float,
    use_centre: bool,
    nrm: FloatArray,
    off: FloatArray,
) -> None:
    """``support_halfplanes`` of one support triangle (3, 2) into ``nrm`` (7, 2), ``off`` (7,)."""
    x_lo = y_lo = np.inf
    x_hi = y_hi = -np.inf
    for v in range(3):
        px = sup[v, 0] * c + sup[v, 1] * s
        py = sup[v, 1] * c - sup[v, 0] * s
        x_lo, x_hi = min(x_lo, px), max(x_hi, px)
        y_lo, y_hi = min(y_lo, py), max(y_hi, py)
    x_lo, x_hi = x_lo + rect_margin, x_hi - rect_margin
    y_lo, y_hi = y_lo + rect_margin, y_hi - rect_margin
    if use_centre:
        hx = cx * c + cy * s
        hy = cy * c - cx * s
        x_lo, x_hi = max(x_lo, hx - max_offset), min(x_hi, hx + max_offset)
        y_lo, y_hi = max(y_lo, hy - max_offset), min(y_hi, hy + max_offset)
    nrm[0, 0], nrm[0, 1], off[0] = -c, -s, -x_lo
    nrm[1, 0], nrm[1, 1], off[1] = c, s, x_hi
    nrm[2, 0], nrm[2, 1], off[2] = s, -c, -y_lo
    nrm[3, 0], nrm[3, 1], off[3] = -s, c, y_hi
    e0x, e0y = sup[1, 0] - sup[0, 0], sup[1, 1] - sup[0, 1]
    e1x, e1y = sup[2, 0] - sup[0, 0], sup[2, 1] - sup[0, 1]
    area2 = e0x * e1y - e0y * e1x
    sign = 1.0 if area2 >= 0.0 else -1.0
    for e in range(3):
        w = (e + 1) % 3
        ox = (sup[w, 1] - sup[e, 1]) * sign
        oy = -(sup[w, 0] - sup[e, 0]) * sign
        length = max(math.hypot(ox, oy), 1e-12)
        nrm[4 + e, 0], nrm[4 + e, 1] = ox / length, oy / length
        off[4 + e] = (ox * sup[e, 0] + oy * sup[e, 1]) / length - threshold
    if abs(area2) < 1e-9:
        off[4] = -np.inf


@no_refcount
def project_onto_region_nb(
    d0: float, d1: float, nrm: FloatArray, off: FloatArray
) -> tuple[float, float, bool]:
    """``project_onto_region`` of one region: nearest KKT candidate (0, 1 or 2 active)."""
    h = off.shape[0]
    best = np.inf
    bx = by = np.nan
    for k in range(1 + h + h * (h - 1) // 2):
        if k == 0:
            x, y = d0, d1
        elif k <= h:
            i = k - 1
            sl = nrm[i, 0] * d0 + nrm[i, 1] * d1 - off[i]
            x, y = d0 - sl * nrm[i, 0], d1 - sl * nrm[i, 1]
        else:  # pairs (i, j), i < j, in combinations order
            r = k - 1 - h
            i = 0
            while r >= h - 1 - i:
                r -= h - 1 - i
                i += 1
            j = i + 1 + r
            det = nrm[i, 0] * nrm[j, 1] - nrm[i, 1] * nrm[j, 0]
            if abs(det) <= 1e-12:
                continue
            x = (off[i] * nrm[j, 1] - off[j] * nrm[i, 1]) / det
            y = (nrm[i, 0] * off[j] - nrm[j, 0] * off[i]) / det
        # The distance first: a candidate that cannot beat the best so far needs no
        # membership test (same winner: the first nearest member, as in the numpy route).
        dist = (x - d0) ** 2 + (y - d1) ** 2
        if not dist < best or not np.isfinite(x) or not in_region_nb(x, y, nrm, off):
            continue
        best, bx, by = dist, x, y
    return bx, by, np.isfinite(best)


@no_refcount
def snap_inside_nb(
    x: float,
    y: float,
    nrm: FloatArray,
    off: FloatArray,
    basis: FloatArray,
    inv: FloatArray,
    sub: float,
) -> tuple[float, float]:
    """``snap_inside`` of one point: the nearest refined-grid corner inside its region."""
    f0 = math.floor((x * inv[0, 0] + y * inv[0, 1]) * sub)
    f1 = math.floor((x * inv[1, 0] + y * inv[1, 1]) * sub)
    best = np.inf
    sx, sy = x, y
    for k in range(4):
        g0 = f0 + (k & 1)
        g1 = f1 + (k >> 1)
        px = (g0 * basis[0, 0] + g1 * basis[0, 1]) / sub
        py = (g0 * basis[1, 0] + g1 * basis[1, 1]) / sub
        if not in_region_nb(px, py, nrm, off):
            continue
        dist = math.sqrt((px - x) ** 2 + (py - y) ** 2)
        if dist < best:
            best, sx, sy = dist, px, py
    return sx, sy


@inline
def point_segment_distance_nb(
    px: float, py: float, ax: float, ay: float, bx: float, by: float
) -> float:
    """``tubeclimb.geometry.point_segment_distance`` of one point, same operation order."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    t = min(max((apx * abx + apy * aby) / max(abx * abx + aby * aby, 1e-12), 0.0), 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return math.sqrt(dx * dx + dy * dy)


@no_refcount
def triangle_margin_nb(px: float, py: float, tri: FloatArray) -> float:
    """``tubeclimb.geometry.triangle_margin`` of one point in one triangle (3, 2), mm."""
    x0, y0, x1, y1, x2, y2 = tri[0, 0], tri[0, 1], tri[1, 0], tri[1, 1], tri[2, 0], tri[2, 1]
    dist = min(
        min(
            point_segment_distance_nb(px, py, x0, y0, x1, y1),
            point_segment_distance_nb(px, py, x1, y1, x2, y2),
        ),
        point_segment_distance_nb(px, py, x2, y2, x0, y0),
    )
    area2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    sign = 1.0 if area2 > 0.0 else (-1.0 if area2 < 0.0 else 0.0)
    c0 = ((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * sign
    c1 = ((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * sign
    c2 = ((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * sign
    inside = c0 > 0.0 and c1 > 0.0 and c2 > 0.0 and abs(area2) > 1e-12
    return dist if inside else -dist
