"""Start placement and nominal holes: the compiled twins of ``EpisodeSampler.start_base``
and ``EpisodeSampler.free_holes`` (:mod:`tubeclimb.env.episodes`).

They use the mask's helpers (:mod:`.support`, :mod:`.stance`), so a start obeys the same
model as every step.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.jit import no_refcount
from tubeclimb.env.compiled.stance import feasible_nb
from tubeclimb.env.compiled.support import (
    project_onto_region_nb,
    snap_inside_nb,
    support_halfplanes_nb,
    triangle_margin_nb,
)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@numba.njit(cache=True)
def stable_start_nb(
    feet_xy: FloatArray,
    centre: FloatArray,
    c: float,
    s: float,
    threshold: float,
    basis: FloatArray,
    inv: FloatArray,
    sub: float,
    out: FloatArray,
) -> bool:
    """The start base of a stance before its stance check (``EpisodeSampler.start_base``'s
    placement) into ``out`` (2,).

    The nearest point to ``centre`` of the first swing's stable region (support triangle of
    feet 1-3 shrunk by ``threshold``, inside the feet's bounding rectangle), snapped to the
    refined lattice grid, and whether it exists and keeps margin >= threshold. All mm, plate
    frame; the same helpers as the mask (:mod:`.support`).
    """
    sup = np.ascontiguousarray(feet_xy[1:4])
    nrm = np.empty((7, 2))
    off = np.empty(7)
    support_halfplanes_nb(sup, c, s, 0.0, threshold, 0.0, 0.0, np.inf, False, nrm, off)
    px, py, ok = project_onto_region_nb(centre[0], centre[1], nrm, off)
    if not ok:
        return False
    px, py = snap_inside_nb(px, py, nrm, off, basis, inv, sub)
    out[0], out[1] = px, py
    return triangle_margin_nb(px, py, sup) >= threshold


@numba.njit(cache=True)
def start_base_nb(
    feet_xy: FloatArray,
    centre: FloatArray,
    c: float,
    s: float,
    threshold: float,
    basis: FloatArray,
    inv: FloatArray,
    sub: float,
    check: bool,
    legs: FloatArray,
    consts: FloatArray,
    table: NDArray[np.int16],
    split: IntArray,
    links: IntArray,
    out: FloatArray,
) -> bool:
    """:func:`stable_start_nb`, then (``check``) the stance at that base (:func:`feasible_nb`)."""
    if not stable_start_nb(feet_xy, centre, c, s, threshold, basis, inv, sub, out):
        return False
    if not check:
        return True
    work = np.empty((4, 6))
    return feasible_nb(out[0], out[1], c, s, feet_xy, legs, consts, table, split, links, work)


@no_refcount
def free_holes_nb(
    points: FloatArray,
    basis: FloatArray,
    inv: FloatArray,
    codes: NDArray[np.int8],
    lo: IntArray,
    out: IntArray,
) -> bool:
    """``EpisodeSampler.free_holes`` of the points ``points`` (4, 2) (mm): each
    point's nearest lattice point into ``out`` (4, 2) (``Lattice.nearest_ij``'s rule: the
    nearest corner of the cell holding it, the first in corner order on a tie), and whether
    they are four distinct free holes (code 0 in the :class:`~tubeclimb.env.masks.PlateCodes`
    grid ``codes`` with corner ``lo``)."""
    n0, n1 = codes.shape
    for p in range(points.shape[0]):
        x, y = points[p, 0], points[p, 1]
        i0 = np.int64(math.floor(x * inv[0, 0] + y * inv[0, 1]))
        j0 = np.int64(math.floor(x * inv[1, 0] + y * inv[1, 1]))
        best = np.inf
        for k in range(4):  # corners (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)
            i, j = i0 + (k & 1), j0 + (k >> 1)
            cx = i * basis[0, 0] + j * basis[0, 1]
            cy = i * basis[1, 0] + j * basis[1, 1]
            d2 = (cx - x) ** 2 + (cy - y) ** 2
            if d2 < best:
                best, out[p, 0], out[p, 1] = d2, i, j
    for p in range(points.shape[0]):
        for q in range(p):
            if out[p, 0] == out[q, 0] and out[p, 1] == out[q, 1]:
                return False
        u, v = out[p, 0] - lo[0], out[p, 1] - lo[1]
        if not (0 <= u < n0 and 0 <= v < n1) or codes[u, v] != 0:
            return False
    return True
