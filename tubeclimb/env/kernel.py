"""The compiled mask: stages 1-3 (array lookups), 4-6 (landing check, stable desired point,
base motion) and the result arrays of :class:`tubeclimb.env.masks.LandingTable`.

The numpy route (:meth:`tubeclimb.env.masks.LandingOracle._numpy_geometry` over
:class:`~tubeclimb.env.fastcheck.TableFeasibility`, :mod:`tubeclimb.env.support` and
:meth:`~tubeclimb.planners.base_motion.BaseMotionPlanner.plan_batch`) needs ~10^2 numpy calls of
a few microseconds each per step, whatever the work; the environment must run thousands of
steps per second. This module is the same computation as one numba function per state, one
candidate foot-point after another, stopping each at its first failing test:

- stance feasibility: the table lookups and exact leg-leg test of ``TableFeasibility.feasible``;
- the stable region and its nearest point to the destination (``support_halfplanes``,
  ``project_onto_region``), snapped to the refined lattice grid (``snap_inside``);
- the planner's rule with per-candidate desired points, the region as end-point test and grid
  tie-break: the straight path to the desired point, else the admissible grid candidates in
  order, each end point tested, then its straight trajectory; the first whose every sample is
  feasible wins (``straight_trajectory`` spacing).

Every formula is written in the numpy route's operation order, so the results agree with it to
the last bit or so (the tests compare whole tables on many states). It holds for the stance
tables only: near keep-out zones the environment takes the numpy route for stages 4-6, whose
checker knows them. Stages 1-3 and the final arrays (:func:`table_kernel`, :func:`hit_kernel`)
are compiled too: in numpy they cost a dozen small array calls per step, more than a memo hit's
whole useful work. Compiled once per machine (``cache=True``).
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Reason codes written by the kernel (the values of :class:`tubeclimb.env.masks.Reason`).
OUT_OF_WORKSPACE = 1
NO_HOLE = 2
OCCUPIED = 5
LANDING_INFEASIBLE = 6
NO_STABLE_REGION = 7
NO_BASE_MOTION = 8
#: Rounding slack of every half-plane and rectangle membership test, mm (as in the numpy route).
_TOL = 1e-9

#: The decorator of every function that allocates nothing: compiled without numba's reference
#: counting. With it, each inlined call of a helper taking arrays (``stance_ok`` and the like,
#: called ~500 times per state) increfs and decrefs every array argument with atomic
#: instructions, which measured 65 % of the kernel's time; these functions only read their
#: arrays and write into scratch the caller allocated, so no count is needed. Arrays are made
#: in the few functions that keep plain ``numba.njit`` (:func:`table_kernel` and the starts).
no_refcount = numba.njit(cache=True, _nrt=False)
#: Rows (of 2) of :func:`geometry_kernel`'s scratch: support triangle (3), half-plane normals
#: (7), their offsets (7, first column), the stance test's work rows (4 x 6 = 12 rows of 2).
SCRATCH_ROWS = 29


@numba.njit(cache=True, inline="always")
def _seg_dist(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Squared distance of point p to segment a-b (``geometry.point_segment_distance``, squared)."""
    sx, sy = bx - ax, by - ay
    t = ((px - ax) * sx + (py - ay) * sy) / max(sx * sx + sy * sy, 1e-12)
    t = min(max(t, 0.0), 1.0)
    gx = px - ax - t * sx
    gy = py - ay - t * sy
    return gx * gx + gy * gy


#: Columns of the per-leg parameter rows (``legs`` (4, 10)): hip x, y; link 1, 2; knee sign;
#: lower hip limit; table origin x, y (all mm, rad); corner cell of the cropped table.
_HX, _HY, _L1, _L2, _KS, _QLO, _OX, _OY, _CI, _CJ = range(10)
#: Table value of a cell that is not certainly feasible (extents are clipped to +-32000).
INFEASIBLE = -32768
#: Entries of ``consts``: table cell (mm), table size, link clearance (mm), split gap (0.1 mm),
#: whether some leg pair is not split by the base y axis (1.0 / 0.0), 1 / cell when that is
#: exact (the cell a power of two: then ``x * (1 / cell) == x / cell`` bit for bit), else 0.
_CELL, _SIZE, _CLEAR, _GAP, _OTHER, _INV_CELL = range(6)


def exact_reciprocal(x: float) -> float:
    """``1 / x`` when multiplying by it equals dividing by ``x`` exactly (x a power of two,
    away from overflow), else 0.0 (the kernel then divides)."""
    mantissa, _ = math.frexp(x)
    return 1.0 / x if x > 0.0 and mantissa == 0.5 and math.isfinite(1.0 / x) else 0.0


@numba.njit(cache=True, inline="always")
def stance_ok(bx: float, by: float, c: float, s: float, feet: FloatArray, legs: FloatArray,
              consts: FloatArray, table: NDArray[np.int16],
              split: IntArray, links: IntArray, work: FloatArray, first: int = 0) -> bool:
    """``TableFeasibility.feasible`` of one stance: base (bx, by), feet (4, 2), plate frame.

    ``table`` (4, W0, W1) is :func:`stance_table`: the leg's x extent where its cell is
    certainly feasible, :data:`INFEASIBLE` elsewhere, cropped to the feasible cells' box.
    ``split`` (S, 2) are the leg pairs culled by their x extents, ``links`` (K, 4) the link
    pairs (leg a, link of a, leg b, link of b) of the exact test; ``work`` (4, 6) is scratch
    (foot in the base frame, extent, knee), passed in because an allocation per call would
    cost more than the test. Arguments are plain arrays, not tuples: unpacking a tuple of
    arrays costs reference counting on every call. The legs are looked up from ``first`` on
    (the verdict does not depend on the order): the mask starts with the swing leg, the only
    one that moved, so a rejected landing is seen after one lookup instead of up to four.
    """
    cell = consts[_CELL]
    inv_cell = consts[_INV_CELL]
    size = np.int64(consts[_SIZE])
    n0, n1 = table.shape[1], table.shape[2]
    for k in range(4):
        leg = (first + k) & 3
        x = feet[leg, 0] - bx
        y = feet[leg, 1] - by
        fx = c * x + s * y
        fy = -s * x + c * y
        if inv_cell > 0.0:
            u, w = (fx - legs[leg, _OX]) * inv_cell, (fy - legs[leg, _OY]) * inv_cell
        else:
            u, w = (fx - legs[leg, _OX]) / cell, (fy - legs[leg, _OY]) / cell
        i = min(max(np.int64(math.floor(u)), 0), size - 1)
        j = min(max(np.int64(math.floor(w)), 0), size - 1)
        i -= np.int64(legs[leg, _CI])
        j -= np.int64(legs[leg, _CJ])
        if i < 0 or j < 0 or i >= n0 or j >= n1:
            return False
        e = table[leg, i, j]
        if e == INFEASIBLE:
            return False
        work[leg, 0], work[leg, 1], work[leg, 2] = fx, fy, e
    if links.shape[0] == 0:
        return True
    close = consts[_OTHER] != 0.0
    for p in range(split.shape[0]):
        a, b = split[p, 0], split[p, 1]
        if np.int32(work[a, 2]) - np.int32(work[b, 2]) < consts[_GAP]:
            close = True
    if not close:
        return True
    return not _legs_collide(legs, consts, links, work)


def stance_table(certain: NDArray[np.bool_], extent: NDArray[np.int16]
                 ) -> tuple[NDArray[np.int16], IntArray]:
    """``TableFeasibility``'s two per-leg rasters as one, cropped: (table, corners (4, 2)).

    The rasters span each hip's whole reach box (4 x 1124^2 cells, 15 MB for the default
    robot), of which a ninth is feasible. One int16 per cell (the extent, :data:`INFEASIBLE`
    where the cell is not certainly feasible) over the box of feasible cells is a sixth of
    that (2.4 MB, mostly cache-resident) and one lookup per leg instead of two: ~10% off the
    kernel. Cells outside the box are infeasible, as before. (The exact leg-leg test runs on a
    few percent of the stances in practice; its knees are closed-form, see :func:`_knees`.)
    """
    boxes = []
    for leg in range(certain.shape[0]):
        ix, iy = np.nonzero(certain[leg])
        if len(ix) == 0:
            boxes.append((0, 0, 0, 0))
        else:
            boxes.append((int(ix.min()), int(iy.min()), int(ix.max()) + 1, int(iy.max()) + 1))
    n0 = max(max(b[2] - b[0] for b in boxes), 1)
    n1 = max(max(b[3] - b[1] for b in boxes), 1)
    table = np.full((certain.shape[0], n0, n1), INFEASIBLE, dtype=np.int16)
    for leg, (i0, j0, i1, j1) in enumerate(boxes):
        sub = np.where(certain[leg, i0:i1, j0:j1], extent[leg, i0:i1, j0:j1], INFEASIBLE)
        table[leg, : i1 - i0, : j1 - j0] = sub
    return table, np.array([b[:2] for b in boxes], dtype=np.int64)


#: Half-width (mm) of the band around the clearance in which a link distance from the
#: closed-form knees is not trusted to fall on the same side as the reference route's: such a
#: stance is decided again with the reference (trigonometric) knees. The two knees agree to
#: ~1e-12 mm where the closed form applies (:data:`_MIN_H2`), so the band is generous.
_TIE = 1e-6
#: Smallest (h / link 1)^2 of a closed-form knee: below it the leg is nearly stretched (or
#: folded), the knee's offset from the hip-foot line is ill-conditioned, and the
#: trigonometric route is taken, as the reference does.
_MIN_H2 = 1e-4


@no_refcount
def _legs_collide(legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray) -> bool:
    """The exact leg-leg test of ``TableFeasibility._collide`` for the feet in ``work``.

    Knees in closed form (:func:`_knees`), capsule centre-line distances; a stance with a
    distance within :data:`_TIE` of the clearance, or a leg the closed form does not serve, is
    decided with the reference knees (:func:`_knees_trig`), so the verdict is the reference's.
    A separate, not inlined function: with this code inlined, the table lookups before it ran
    six times slower.
    """
    if not _knees(legs, work):
        _knees_trig(legs, work)
        return _links_collide(legs, consts, links, work)
    tie = _links_tie(legs, consts, links, work)
    if tie == 0:
        return False
    if tie == 1:
        return True
    _knees_trig(legs, work)
    return _links_collide(legs, consts, links, work)


@numba.njit(cache=True, inline="always")
def _knees(legs: FloatArray, work: FloatArray) -> bool:
    """Knees into ``work[:, 4:6]`` by intersecting the two link circles, no trigonometry.

    With d the hip-foot distance and u its direction, the knee is hip + a u - k h perp(u),
    a = (L1^2 - L2^2 + d^2) / (2 d), h = sqrt(L1^2 - a^2), perp the +90 degree rotation and k
    the knee sign (the IK's branch: q2 = k |q2| puts the knee on the clockwise side of the
    hip-foot line for k > 0). False when some leg is unreachable or ill-conditioned
    (:data:`_MIN_H2`): the caller then takes the trigonometric route.
    """
    for leg in range(4):
        l1, l2 = legs[leg, _L1], legs[leg, _L2]
        dx, dy = work[leg, 0] - legs[leg, _HX], work[leg, 1] - legs[leg, _HY]
        r2 = dx * dx + dy * dy
        if r2 <= 0.0:
            return False
        d = math.sqrt(r2)
        a = (l1 * l1 - l2 * l2 + r2) / (2.0 * d)
        h2 = l1 * l1 - a * a
        if not h2 >= _MIN_H2 * l1 * l1:
            return False
        h = math.sqrt(h2) * legs[leg, _KS]
        ux, uy = dx / d, dy / d
        work[leg, 4] = legs[leg, _HX] + a * ux + h * uy
        work[leg, 5] = legs[leg, _HY] + a * uy - h * ux
    return True


@no_refcount
def _knees_trig(legs: FloatArray, work: FloatArray) -> None:
    """Knees into ``work[:, 4:6]`` as the reference computes them: IK (no margins), then FK."""
    for leg in range(4):
        l1, l2 = legs[leg, _L1], legs[leg, _L2]
        dx, dy = work[leg, 0] - legs[leg, _HX], work[leg, 1] - legs[leg, _HY]
        r2 = dx * dx + dy * dy
        cq = (r2 - l1**2 - l2**2) / (2.0 * l1 * l2)
        q2 = legs[leg, _KS] * math.acos(min(max(cq, -1.0), 1.0))
        q1 = math.atan2(dy, dx) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        q1 = legs[leg, _QLO] + (q1 - legs[leg, _QLO]) % (2.0 * np.pi)  # ``wrap_into``
        r = math.sqrt(r2)
        if not (r <= l1 + l2 and r >= abs(l1 - l2)):
            q1 = 0.0  # unreachable: numpy's nan_to_num of the NaN angle
        work[leg, 4] = legs[leg, _HX] + l1 * math.cos(q1)
        work[leg, 5] = legs[leg, _HY] + l1 * math.sin(q1)


@numba.njit(cache=True, inline="always")
def _link_distance(legs: FloatArray, work: FloatArray, links: IntArray, k: int) -> float:
    """Centre-line distance of link pair ``k`` (0 when the segments cross)."""
    a, la, b, lb = links[k, 0], links[k, 1], links[k, 2], links[k, 3]
    # link 0 runs hip -> knee, link 1 knee -> foot
    p0x, p0y = _joint(legs, work, a, la)
    p1x, p1y = _joint(legs, work, a, la + 1)
    q0x, q0y = _joint(legs, work, b, lb)
    q1x, q1y = _joint(legs, work, b, lb + 1)
    d2 = min(
        min(_seg_dist(p0x, p0y, q0x, q0y, q1x, q1y), _seg_dist(p1x, p1y, q0x, q0y, q1x, q1y)),
        min(_seg_dist(q0x, q0y, p0x, p0y, p1x, p1y), _seg_dist(q1x, q1y, p0x, p0y, p1x, p1y)),
    )
    dist = math.sqrt(d2)
    dpx, dpy, dqx, dqy = p1x - p0x, p1y - p0y, q1x - q0x, q1y - q0y
    c1 = dpx * (q0y - p0y) - dpy * (q0x - p0x)
    c2 = dpx * (q1y - p0y) - dpy * (q1x - p0x)
    c3 = dqx * (p0y - q0y) - dqy * (p0x - q0x)
    c4 = dqx * (p1y - q0y) - dqy * (p1x - q0x)
    if c1 * c2 < 0.0 and c3 * c4 < 0.0:
        dist = 0.0
    return dist


@no_refcount
def _links_collide(legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray
                   ) -> bool:
    """Some link pair closer than the clearance, with the knees in ``work``."""
    for k in range(links.shape[0]):  # noqa: SIM110 (a loop compiles; a generator would not)
        if _link_distance(legs, work, links, k) < consts[_CLEAR]:
            return True
    return False


@no_refcount
def _links_tie(legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray) -> int:
    """1 if some link pair is clearly closer than the clearance, 0 if none comes within
    :data:`_TIE` of it, -1 otherwise (undecided: a tie)."""
    clear = consts[_CLEAR]
    tie = False
    for k in range(links.shape[0]):
        dist = _link_distance(legs, work, links, k)
        if dist < clear - _TIE:
            return 1
        if dist < clear + _TIE:
            tie = True
    return -1 if tie else 0


@numba.njit(cache=True, inline="always")
def _joint(legs: FloatArray, work: FloatArray, leg: int, point: int) -> tuple[float, float]:
    """Hip (0), knee (1) or foot (2) of a leg in the base frame, from ``work``."""
    if point == 0:
        return legs[leg, _HX], legs[leg, _HY]
    if point == 1:
        return work[leg, 4], work[leg, 5]
    return work[leg, 0], work[leg, 1]


@no_refcount
def _path_ok(bx: float, by: float, ex: float, ey: float, step: float, c: float, s: float,
             feet: FloatArray, legs: FloatArray, consts: FloatArray,
             table: NDArray[np.int16], split: IntArray,
             links: IntArray, work: FloatArray, first: int, end_known: bool) -> bool:
    """Every sample of ``straight_trajectory(base, end, step)`` feasible (end included).

    The caller has checked the first sample (the base itself: the landing stance) and, with
    ``end_known``, the last. The rest are tested from the end back toward the start: a path
    fails where it leaves the feasible region, which it enters at the known-good start, so
    the far samples fail soonest. The verdict is that of testing them all in any order.
    """
    dx, dy = ex - bx, ey - by
    n = max(1, np.int64(math.ceil(math.sqrt(dx * dx + dy * dy) / step - 1e-12)))
    for i in range(n - 1 if end_known else n, 0, -1):
        t = i / n
        if t >= 1.0:
            px, py = ex, ey
        else:
            px, py = bx + t * dx, by + t * dy
        if not stance_ok(px, py, c, s, feet, legs, consts, table, split, links, work, first):
            return False
    return True


@numba.njit(cache=True, inline="always")
def _inside(x: float, y: float, nrm: FloatArray, off: FloatArray) -> bool:
    for h in range(off.shape[0]):  # noqa: SIM110 (a loop compiles; a generator would not)
        if not x * nrm[h, 0] + y * nrm[h, 1] <= off[h] + _TOL:
            return False
    return True


@no_refcount
def _halfplanes(sup: FloatArray, c: float, s: float, rect_margin: float, threshold: float,
                cx: float, cy: float, max_offset: float, use_centre: bool,
                nrm: FloatArray, off: FloatArray) -> None:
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
def _project(d0: float, d1: float, nrm: FloatArray, off: FloatArray) -> tuple[float, float, bool]:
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
        if not dist < best or not np.isfinite(x) or not _inside(x, y, nrm, off):
            continue
        best, bx, by = dist, x, y
    return bx, by, np.isfinite(best)


@no_refcount
def _snap(x: float, y: float, nrm: FloatArray, off: FloatArray, basis: FloatArray,
          inv: FloatArray, sub: float) -> tuple[float, float]:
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
        if not _inside(px, py, nrm, off):
            continue
        dist = math.sqrt((px - x) ** 2 + (py - y) ** 2)
        if dist < best:
            best, sx, sy = dist, px, py
    return sx, sy


@no_refcount
def geometry_kernel(
    base: FloatArray, feet_xy: FloatArray, swing: int, dest: FloatArray, idx: IntArray,
    offsets_xy: FloatArray, c: float, s: float, sup_params: Any, planner_params: Any,
    legs: FloatArray, consts: FloatArray, table: NDArray[np.int16],
    split: IntArray, links: IntArray,
    reasons: NDArray[np.int8], desired: FloatArray, target: FloatArray,
    feet: FloatArray, scratch: FloatArray,
) -> None:
    """Stages 4-6 for candidates ``idx``: fill ``reasons``, ``desired`` and ``target`` (N, ...).

    ``sup_params``: (rect_margin, threshold, max_offset, use_centre, nominal_offset (2,),
    basis (2, 2), inverse basis, subdivisions); ``planner_params``: (margin, grid offsets
    (P, 2) heading frame in ring order, trajectory_step); ``legs`` ... ``links``: the stance
    tables and robot (:func:`stance_ok`). All mm, plate frame. ``feet`` (4, 2) and
    ``scratch`` (:data:`SCRATCH_ROWS`, 2) are the caller's work space (this function allocates
    nothing, see :data:`no_refcount`).
    """
    rect_margin, threshold, max_offset, use_centre, nominal, basis, inv, sub = sup_params
    margin, grid, step = planner_params
    bx, by = base[0], base[1]
    nxt = (swing + 1) % 4
    for leg in range(4):
        feet[leg, 0], feet[leg, 1] = feet_xy[leg, 0], feet_xy[leg, 1]
    sup = scratch[0:3]
    nrm = scratch[3:10]
    off = scratch[10:17, 0]
    work = scratch[17:29].reshape((4, 6))

    for q in range(idx.shape[0]):
        a = idx[q]
        feet[swing, 0] = feet_xy[swing, 0] + offsets_xy[a, 0]
        feet[swing, 1] = feet_xy[swing, 1] + offsets_xy[a, 1]
        if not stance_ok(bx, by, c, s, feet, legs, consts, table, split, links, work, swing):
            reasons[a] = LANDING_INFEASIBLE
            continue
        v = 0
        for leg in range(4):
            if leg != nxt:
                sup[v, 0], sup[v, 1] = feet[leg, 0], feet[leg, 1]
                v += 1
        cx = (((feet[0, 0] + feet[1, 0]) + feet[2, 0]) + feet[3, 0]) / 4.0 - nominal[0]
        cy = (((feet[0, 1] + feet[1, 1]) + feet[2, 1]) + feet[3, 1]) / 4.0 - nominal[1]
        _halfplanes(sup, c, s, rect_margin, threshold, cx, cy, max_offset, use_centre, nrm, off)
        px, py, ok = _project(dest[0], dest[1], nrm, off)
        if not ok:
            reasons[a] = NO_STABLE_REGION
            continue
        px, py = _snap(px, py, nrm, off, basis, inv, sub)
        desired[a, 0], desired[a, 1] = px, py
        # The planner: rectangle of the support feet (heading frame), then the search.
        lo0 = lo1 = np.inf
        hi0 = hi1 = -np.inf
        for w in range(3):
            u0 = c * sup[w, 0] + s * sup[w, 1]
            u1 = -s * sup[w, 0] + c * sup[w, 1]
            lo0, hi0 = min(lo0, u0), max(hi0, u0)
            lo1, hi1 = min(lo1, u1), max(hi1, u1)
        lo0, lo1, hi0, hi1 = lo0 + margin, lo1 + margin, hi0 - margin, hi1 - margin
        reasons[a] = NO_BASE_MOTION
        if hi0 < lo0 or hi1 < lo1:
            continue
        # Every path starts at the landing stance, feasible (checked above): the planner's
        # START_INFEASIBLE cannot occur, and no path needs its first sample tested again.
        if (_inside(px, py, nrm, off)
                and stance_ok(px, py, c, s, feet, legs, consts, table, split, links, work, swing)
                and _path_ok(bx, by, px, py, step, c, s, feet, legs, consts, table, split,
                             links, work, swing, True)):
            reasons[a] = 0
            target[a, 0], target[a, 1] = px, py
            continue
        d0 = c * px + s * py
        d1 = -s * px + c * py
        for g in range(grid.shape[0]):
            u0, u1 = d0 + grid[g, 0], d1 + grid[g, 1]
            if not (lo0 - _TOL <= u0 <= hi0 + _TOL and lo1 - _TOL <= u1 <= hi1 + _TOL):
                continue
            ex = c * u0 - s * u1
            ey = s * u0 + c * u1
            if not _inside(ex, ey, nrm, off) or not stance_ok(
                    ex, ey, c, s, feet, legs, consts, table, split, links, work, swing):
                continue
            if _path_ok(bx, by, ex, ey, step, c, s, feet, legs, consts, table, split,
                        links, work, swing, True):
                reasons[a] = 0
                target[a, 0], target[a, 1] = ex, ey
                break


@numba.njit(cache=True, inline="always")
def _point_seg(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """``tubeclimb.geometry.point_segment_distance`` of one point, same operation order."""
    abx, aby = bx - ax, by - ay
    apx, apy = px - ax, py - ay
    t = min(max((apx * abx + apy * aby) / max(abx * abx + aby * aby, 1e-12), 0.0), 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return math.sqrt(dx * dx + dy * dy)


@no_refcount
def triangle_margin_of(px: float, py: float, tri: FloatArray) -> float:
    """``tubeclimb.geometry.triangle_margin`` of one point in one triangle (3, 2), mm."""
    x0, y0, x1, y1, x2, y2 = tri[0, 0], tri[0, 1], tri[1, 0], tri[1, 1], tri[2, 0], tri[2, 1]
    dist = min(min(_point_seg(px, py, x0, y0, x1, y1), _point_seg(px, py, x1, y1, x2, y2)),
               _point_seg(px, py, x2, y2, x0, y0))
    area2 = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0)
    sign = 1.0 if area2 > 0.0 else (-1.0 if area2 < 0.0 else 0.0)
    c0 = ((x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)) * sign
    c1 = ((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) * sign
    c2 = ((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) * sign
    inside = c0 > 0.0 and c1 > 0.0 and c2 > 0.0 and abs(area2) > 1e-12
    return dist if inside else -dist


@numba.njit(cache=True)
def start_base_kernel(feet_xy: FloatArray, centre: FloatArray, c: float, s: float,
                      threshold: float, basis: FloatArray, inv: FloatArray, sub: float,
                      out: FloatArray) -> bool:
    """The start base of a stance (``EpisodeSampler.stance_at``'s placement) into ``out`` (2,).

    The nearest point to ``centre`` of the first swing's stable region (support triangle of
    feet 1-3 shrunk by ``threshold``, inside the feet's bounding rectangle), snapped to the
    refined lattice grid, and whether it exists and keeps margin >= threshold. All mm, plate
    frame; the same helpers as the mask (:func:`_halfplanes`, :func:`_project`, :func:`_snap`).
    """
    sup = np.ascontiguousarray(feet_xy[1:4])
    nrm = np.empty((7, 2))
    off = np.empty(7)
    _halfplanes(sup, c, s, 0.0, threshold, 0.0, 0.0, np.inf, False, nrm, off)
    px, py, ok = _project(centre[0], centre[1], nrm, off)
    if not ok:
        return False
    px, py = _snap(px, py, nrm, off, basis, inv, sub)
    out[0], out[1] = px, py
    return triangle_margin_of(px, py, sup) >= threshold


@numba.njit(cache=True)
def start_stance_kernel(feet_xy: FloatArray, centre: FloatArray, c: float, s: float,
                        threshold: float, basis: FloatArray, inv: FloatArray, sub: float,
                        check: bool, legs: FloatArray, consts: FloatArray,
                        table: NDArray[np.int16], split: IntArray, links: IntArray,
                        out: FloatArray) -> bool:
    """:func:`start_base_kernel`, then (``check``) the stance at that base (:func:`stance_ok`)."""
    if not start_base_kernel(feet_xy, centre, c, s, threshold, basis, inv, sub, out):
        return False
    if not check:
        return True
    work = np.empty((4, 6))
    return stance_ok(out[0], out[1], c, s, feet_xy, legs, consts, table, split, links, work)


@no_refcount
def nominal_holes_kernel(points: FloatArray, basis: FloatArray, inv: FloatArray,
                         codes: NDArray[np.int8], lo: IntArray, out: IntArray) -> bool:
    """``EpisodeSampler.nominal_holes`` of the nominal feet ``points`` (4, 2) (mm): each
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


@no_refcount
def plate_kernel(feet_ij: IntArray, swing: int, offsets: IntArray, codes: NDArray[np.int8],
                 lo: IntArray, plate: NDArray[np.int8]) -> None:
    """Stage 2: the plate's own code of every target hole into ``plate`` (N,), from the
    :class:`tubeclimb.env.masks.PlateCodes` grid ``codes`` with corner ``lo`` (NO_HOLE off it)."""
    n0, n1 = codes.shape
    u0, v0 = feet_ij[swing, 0] - lo[0], feet_ij[swing, 1] - lo[1]
    for a in range(offsets.shape[0]):
        u, v = u0 + offsets[a, 0], v0 + offsets[a, 1]
        plate[a] = codes[u, v] if 0 <= u < n0 and 0 <= v < n1 else NO_HOLE


@no_refcount
def screen_kernel(
    feet_ij: IntArray, swing: int, offsets: IntArray, valid: NDArray[np.bool_],
    codes: NDArray[np.int8], lo: IntArray, rel: NDArray[np.int8], plate: NDArray[np.int8],
) -> None:
    """Stages 1-3 of every candidate: ``rel`` (N,) the workspace and occupancy codes (the
    memoised, plate-independent part), ``plate`` (N,) the plate's codes (:func:`plate_kernel`).

    The numpy route spends ~10 array calls of a few microseconds each on what is one pass here.
    """
    plate_kernel(feet_ij, swing, offsets, codes, lo, plate)
    fi, fj = feet_ij[swing, 0], feet_ij[swing, 1]
    for a in range(offsets.shape[0]):
        if not valid[a]:
            rel[a] = OUT_OF_WORKSPACE
            continue
        ci, cj = fi + offsets[a, 0], fj + offsets[a, 1]
        occupied = offsets[a, 0] == 0 and offsets[a, 1] == 0
        for leg in range(4):
            if leg != swing and feet_ij[leg, 0] == ci and feet_ij[leg, 1] == cj:
                occupied = True
        rel[a] = OCCUPIED if occupied else 0


@numba.njit(cache=True)
def todo_indices(rel: NDArray[np.int8], plate: NDArray[np.int8], skip_blocked: bool) -> IntArray:
    """Candidates that reach the geometric stages (plate-blocked ones skipped if asked)."""
    idx = np.empty(rel.shape[0], dtype=np.int64)
    k = 0
    for a in range(rel.shape[0]):
        if rel[a] == 0 and not (skip_blocked and plate[a] != 0):
            idx[k] = a
            k += 1
    return idx[:k]


@numba.njit(cache=True, inline="always")
def _final_reason(rel: int, plate: int) -> int:
    """The plate's code comes after the workspace in the reason order, before the rest."""
    return plate if plate != 0 and rel != OUT_OF_WORKSPACE else rel


@no_refcount
def finish_kernel(rel: NDArray[np.int8], plate: NDArray[np.int8], raw_target: FloatArray,
                  reasons: NDArray[np.int8], mask: NDArray[np.bool_], target: FloatArray) -> int:
    """Final ``reasons``, ``mask`` and ``target`` (``raw_target`` where landable, else NaN)
    from the relative reasons and the plate's codes; returns the number of landable actions."""
    count = 0
    for a in range(rel.shape[0]):
        r = _final_reason(rel[a], plate[a])
        reasons[a] = r
        mask[a] = r == 0
        if r == 0:
            target[a, 0], target[a, 1] = raw_target[a, 0], raw_target[a, 1]
            count += 1
        else:
            target[a, 0] = target[a, 1] = np.nan
    return count


@no_refcount
def state_key(base: FloatArray, goal: FloatArray, feet_ij: IntArray, swing: int,
              basis: FloatArray, inv: FloatArray, near_goal: float, bins: int, sub: float,
              far: float, key_scale: float, key_shift: float, dest: FloatArray, ref: FloatArray
              ) -> tuple[int, int, int, int, int, int, int, int, int, int, int, int, int, int]:
    """``LandingOracle.destination`` into ``dest`` (2,), the swing foot's centre into ``ref``
    (2,), and ``LandingOracle._memo_key``'s 14 integers (all mm; see those methods)."""
    bx, by = base[0], base[1]
    dx, dy = goal[0] - bx, goal[1] - by
    si, sj = feet_ij[swing, 0], feet_ij[swing, 1]
    if dx * dx + dy * dy > near_goal**2:
        step = 2.0 * np.pi / bins
        q = round(math.atan2(dy, dx) / step) % bins
        ang = q * step
        dest[0], dest[1] = bx + far * math.cos(ang), by + far * math.sin(ang)
        kind, k1, k2 = 0, q, 0
    else:
        g0 = np.int64(np.rint((goal[0] * inv[0, 0] + goal[1] * inv[0, 1]) * sub))
        g1 = np.int64(np.rint((goal[0] * inv[1, 0] + goal[1] * inv[1, 1]) * sub))
        dest[0] = (g0 / sub) * basis[0, 0] + (g1 / sub) * basis[0, 1]
        dest[1] = (g0 / sub) * basis[1, 0] + (g1 / sub) * basis[1, 1]
        kind, k1, k2 = 1, g0 - si * np.int64(sub), g1 - sj * np.int64(sub)
    ref[0] = basis[0, 0] * si + basis[0, 1] * sj
    ref[1] = basis[1, 0] * si + basis[1, 1] * sj
    f = feet_ij
    return (swing, f[0, 0] - si, f[0, 1] - sj, f[1, 0] - si, f[1, 1] - sj, f[2, 0] - si,
            f[2, 1] - sj, f[3, 0] - si, f[3, 1] - sj, round((bx - ref[0]) * key_scale + key_shift),
            round((by - ref[1]) * key_scale + key_shift), kind, k1, k2)


@numba.njit(cache=True)
def memo_entry(rel: NDArray[np.int8], target: FloatArray, ref: FloatArray
               ) -> tuple[IntArray, FloatArray]:
    """The memo's arrays of a relative table: landable actions (``rel == 0``) and their
    targets relative to the swing foot ``ref`` (``LandingOracle._store``'s numpy lines)."""
    landable = np.flatnonzero(rel == 0)
    out = np.empty((landable.shape[0], 2))
    for k in range(landable.shape[0]):
        out[k, 0] = target[landable[k], 0] - ref[0]
        out[k, 1] = target[landable[k], 1] - ref[1]
    return landable, out


@no_refcount
def hit_kernel(
    feet_ij: IntArray, swing: int, offsets: IntArray, codes: NDArray[np.int8], lo: IntArray,
    rel: NDArray[np.int8], landable: IntArray, rel_target: FloatArray, ref: FloatArray,
    plate: NDArray[np.int8], reasons: NDArray[np.int8], mask: NDArray[np.bool_],
    target: FloatArray, desired: FloatArray,
) -> int:
    """The table of a memo hit: entry (``rel``, ``landable``, their targets relative to the
    swing foot ``ref``) plus this plate's codes. Desired points are not memoised (NaN).
    Returns the number of landable actions."""
    plate_kernel(feet_ij, swing, offsets, codes, lo, plate)
    for a in range(rel.shape[0]):
        r = _final_reason(rel[a], plate[a])
        reasons[a] = r
        mask[a] = r == 0
        target[a, 0] = target[a, 1] = desired[a, 0] = desired[a, 1] = np.nan
    count = 0
    for k in range(landable.shape[0]):
        a = landable[k]
        if mask[a]:
            target[a, 0] = rel_target[k, 0] + ref[0]
            target[a, 1] = rel_target[k, 1] + ref[1]
            count += 1
    return count


@numba.njit(cache=True)
def table_kernel(
    base: FloatArray, feet_ij: IntArray, feet_xy: FloatArray, swing: int, dest: FloatArray,
    offsets: IntArray, offsets_xy: FloatArray, valid: NDArray[np.bool_],
    codes: NDArray[np.int8], lo: IntArray, skip_blocked: bool,
    c: float, s: float, sup_params: Any, planner_params: Any,
    legs: FloatArray, consts: FloatArray, table: NDArray[np.int16],
    split: IntArray, links: IntArray,
    rel: NDArray[np.int8], plate: NDArray[np.int8], desired: FloatArray, raw_target: FloatArray,
    reasons: NDArray[np.int8], mask: NDArray[np.bool_], target: FloatArray,
) -> int:
    """The whole table of one state in one call: stages 1-3 (:func:`screen_kernel`), 4-6
    (:func:`geometry_kernel`) and the plate on top (:func:`finish_kernel`).

    ``rel``, ``desired`` and ``raw_target`` get the plate-independent results (what the memo
    keeps; NaN where not computed). One dispatch instead of four: a numba call costs
    microseconds of argument checking.
    """
    for a in range(desired.shape[0]):
        desired[a, 0] = desired[a, 1] = raw_target[a, 0] = raw_target[a, 1] = np.nan
    screen_kernel(feet_ij, swing, offsets, valid, codes, lo, rel, plate)
    idx = todo_indices(rel, plate, skip_blocked)
    if idx.shape[0]:
        geometry_kernel(base, feet_xy, swing, dest, idx, offsets_xy, c, s, sup_params,
                        planner_params, legs, consts, table, split, links, rel,
                        desired, raw_target, np.empty((4, 2)), np.empty((SCRATCH_ROWS, 2)))
    return finish_kernel(rel, plate, raw_target, reasons, mask, target)


class KernelGeometry:
    """The arrays the kernel needs, gathered once per oracle from its parts (mm, rad).

    ``feasibility`` is a :class:`~tubeclimb.env.fastcheck.TableFeasibility`, ``planner`` the
    :class:`~tubeclimb.planners.base_motion.BaseMotionPlanner` (with ``tie_break="grid"``).
    """

    def __init__(self, feasibility: Any, planner: Any, *, yaw: float, rect_margin: float,
                 threshold: float, max_offset: float | None, nominal_offset: FloatArray,
                 basis: FloatArray, subdivisions: int) -> None:
        if planner.tie_break != "grid" or not planner.stay_in_rectangle:
            raise ValueError("the kernel implements the planner with tie_break='grid' and "
                             "stay_in_rectangle=True")
        self.c, self.s = float(np.cos(yaw)), float(np.sin(yaw))
        f, rb = feasibility, feasibility.robot
        table, corners = stance_table(f.certain, f.extent)
        legs = np.column_stack([
            rb.hips, rb.link1, rb.link2, rb.knee_sign, np.asarray(rb.hip_limits)[:, 0],
            f.origins, corners,
        ]).astype(np.float64)
        consts = np.array([f.cell, f.size, f.clearance, f._split_gap, bool(f.other_pairs),
                           exact_reciprocal(float(f.cell))], dtype=np.float64)
        self.tab = (
            np.ascontiguousarray(legs), consts, table,
            np.array(f.split_pairs, dtype=np.int64).reshape(-1, 2),
            np.column_stack(f._link_pairs).astype(np.int64).reshape(-1, 4),
        )
        basis = np.ascontiguousarray(basis, dtype=np.float64)
        self.sup = (
            float(rect_margin), float(threshold),
            np.inf if max_offset is None else float(max_offset),
            max_offset is not None and bool(np.isfinite(max_offset)),
            np.ascontiguousarray(nominal_offset, dtype=np.float64), basis,
            np.linalg.inv(basis), float(subdivisions),
        )
        self.plan = (float(planner.margin), np.ascontiguousarray(planner.offsets),
                     float(planner.trajectory_step))
        self.keepouts = feasibility.keepouts
        # Every base the kernel asks about lies in the bounding box of feet within leg reach
        # of the current base, or on a segment to it: within twice the reach.
        reach = float(np.max(np.linalg.norm(rb.hips, axis=1) + rb.link1 + rb.link2))
        self.keepout_clear = float(feasibility.keepout_radius) + 2.0 * reach

    def start_base(self, feet_xy: FloatArray, centre: FloatArray, threshold: float,
                   feasible: Any) -> FloatArray | None:
        """The start base of a stance (``EpisodeSampler.place_numpy``'s rule), or None.

        ``feasible(base (1, 2), feet (1, 4, 2))`` decides the stance where the tables do not
        (near keep-out zones)."""
        out = np.empty(2)
        feet = np.ascontiguousarray(feet_xy, dtype=np.float64)
        centre = np.ascontiguousarray(centre, dtype=np.float64)
        basis, inv, sub = self.sup[5], self.sup[6], self.sup[7]
        near = not self.applies(centre)  # the start base lies within reach of the centre
        if not start_stance_kernel(feet, centre, self.c, self.s, float(threshold), basis, inv,
                                   sub, not near, *self.tab, out):
            return None
        if near and not bool(feasible(out[None], feet[None])[0]):
            return None
        return out

    def nominal_holes(self, feet_xy: FloatArray, codes: Any) -> IntArray | None:
        """The holes nearest the points ``feet_xy`` (4, 2) (mm) when they are four distinct free
        holes of the plate whose :class:`~tubeclimb.env.masks.PlateCodes` are ``codes``, else
        None (``EpisodeSampler.holes_numpy``'s rule)."""
        out = np.empty((4, 2), dtype=np.int64)
        basis, inv = self.sup[5], self.sup[6]
        ok = nominal_holes_kernel(np.ascontiguousarray(feet_xy, dtype=np.float64), basis, inv,
                                  codes.codes, codes.lo, out)
        return out if ok else None

    def applies(self, base: FloatArray) -> bool:
        """Whether the tables decide every stance of this state (no keep-out zone near)."""
        ko = self.keepouts
        return ko is None or bool(np.min(ko.distance(base)) > self.keepout_clear)

    def table(self, base: FloatArray, feet_ij: IntArray, feet_xy: FloatArray, swing: int,
              dest: FloatArray, offsets: IntArray, offsets_xy: FloatArray,
              valid: NDArray[np.bool_], codes: NDArray[np.int8], lo: IntArray,
              skip_blocked: bool, out: tuple) -> int:
        """Stages 1-6 and the plate on top, into ``out`` = (rel, plate, desired, raw_target,
        reasons, mask, target) (see :func:`table_kernel`); the number of landable actions."""
        return table_kernel(base, feet_ij, feet_xy, swing, dest, offsets, offsets_xy, valid,
                            codes, lo, skip_blocked, self.c, self.s, self.sup, self.plan,
                            *self.tab, *out)
