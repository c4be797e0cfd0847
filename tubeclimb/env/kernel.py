"""Compiled stages 4-6 of the mask: landing check, stable desired point and base motion.

The numpy route (:meth:`tubeclimb.env.masks.LandingOracle._geometry` over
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
tables only: near keep-out zones the environment takes the numpy route, whose checker knows
them. Compiled once per machine (``cache=True``).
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
LANDING_INFEASIBLE = 6
NO_STABLE_REGION = 7
NO_BASE_MOTION = 8
#: Rounding slack of every half-plane and rectangle membership test, mm (as in the numpy route).
_TOL = 1e-9


@numba.njit(cache=True, inline="always")
def _seg_dist(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Squared distance of point p to segment a-b (``TableFeasibility._collide``'s formula)."""
    sx, sy = bx - ax, by - ay
    t = ((px - ax) * sx + (py - ay) * sy) / max(sx * sx + sy * sy, 1e-12)
    t = min(max(t, 0.0), 1.0)
    gx = px - ax - t * sx
    gy = py - ay - t * sy
    return gx * gx + gy * gy


#: Columns of the per-leg parameter rows (``legs`` (4, 8)): hip x, y; link 1, 2; knee sign;
#: lower hip limit; table origin x, y (all mm, rad).
_HX, _HY, _L1, _L2, _KS, _QLO, _OX, _OY = range(8)
#: Entries of ``consts``: table cell (mm), table size, link clearance (mm), split gap (0.1 mm),
#: whether some leg pair is not split by the base y axis (1.0 / 0.0).
_CELL, _SIZE, _CLEAR, _GAP, _OTHER = range(5)


@numba.njit(cache=True, inline="always")
def stance_ok(bx: float, by: float, c: float, s: float, feet: FloatArray, legs: FloatArray,
              consts: FloatArray, certain: NDArray[np.bool_], extent: NDArray[np.int16],
              split: IntArray, links: IntArray, work: FloatArray) -> bool:
    """``TableFeasibility.feasible`` of one stance: base (bx, by), feet (4, 2), plate frame.

    ``split`` (S, 2) are the leg pairs culled by their x extents, ``links`` (K, 4) the link
    pairs (leg a, link of a, leg b, link of b) of the exact test; ``work`` (4, 6) is scratch
    (foot in the base frame, table cell, knee), passed in because an allocation per call would
    cost more than the test. Arguments are plain arrays, not tuples: unpacking a tuple of
    arrays costs reference counting on every call.
    """
    cell = consts[_CELL]
    size = np.int64(consts[_SIZE])
    for leg in range(4):
        x = feet[leg, 0] - bx
        y = feet[leg, 1] - by
        fx = c * x + s * y
        fy = -s * x + c * y
        i = min(max(np.int64(math.floor((fx - legs[leg, _OX]) / cell)), 0), size - 1)
        j = min(max(np.int64(math.floor((fy - legs[leg, _OY]) / cell)), 0), size - 1)
        if not certain[leg, i, j]:
            return False
        work[leg, 0], work[leg, 1], work[leg, 2], work[leg, 3] = fx, fy, i, j
    if links.shape[0] == 0:
        return True
    close = consts[_OTHER] != 0.0
    for p in range(split.shape[0]):
        a, b = split[p, 0], split[p, 1]
        ea = np.int32(extent[a, np.int64(work[a, 2]), np.int64(work[a, 3])])
        eb = np.int32(extent[b, np.int64(work[b, 2]), np.int64(work[b, 3])])
        if ea - eb < consts[_GAP]:
            close = True
    if not close:
        return True
    return not _legs_collide(legs, consts, links, work)


@numba.njit(cache=True)
def _legs_collide(legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray) -> bool:
    """The exact leg-leg test of ``TableFeasibility._collide`` for the feet in ``work``.

    IK (no margins), FK, capsule centre-line distances. A separate, not inlined function: with
    this code inlined, the table lookups before it ran six times slower.
    """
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
    for k in range(links.shape[0]):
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
        if dist < consts[_CLEAR]:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _joint(legs: FloatArray, work: FloatArray, leg: int, point: int) -> tuple[float, float]:
    """Hip (0), knee (1) or foot (2) of a leg in the base frame, from ``work``."""
    if point == 0:
        return legs[leg, _HX], legs[leg, _HY]
    if point == 1:
        return work[leg, 4], work[leg, 5]
    return work[leg, 0], work[leg, 1]


@numba.njit(cache=True)
def _path_ok(bx: float, by: float, ex: float, ey: float, step: float, c: float, s: float,
             feet: FloatArray, legs: FloatArray, consts: FloatArray,
             certain: NDArray[np.bool_], extent: NDArray[np.int16], split: IntArray,
             links: IntArray, work: FloatArray) -> bool:
    """Every sample of ``straight_trajectory(base, end, step)`` feasible (end included)."""
    dx, dy = ex - bx, ey - by
    n = max(1, np.int64(math.ceil(math.sqrt(dx * dx + dy * dy) / step - 1e-12)))
    for i in range(n + 1):
        t = i / n
        if t >= 1.0:
            px, py = ex, ey
        else:
            px, py = bx + t * dx, by + t * dy
        if not stance_ok(px, py, c, s, feet, legs, consts, certain, extent, split, links, work):
            return False
    return True


@numba.njit(cache=True, inline="always")
def _inside(x: float, y: float, nrm: FloatArray, off: FloatArray) -> bool:
    for h in range(off.shape[0]):  # noqa: SIM110 (a loop compiles; a generator would not)
        if not x * nrm[h, 0] + y * nrm[h, 1] <= off[h] + _TOL:
            return False
    return True


@numba.njit(cache=True)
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


@numba.njit(cache=True)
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
        if not np.isfinite(x) or not _inside(x, y, nrm, off):
            continue
        dist = (x - d0) ** 2 + (y - d1) ** 2
        if dist < best:
            best, bx, by = dist, x, y
    return bx, by, np.isfinite(best)


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def geometry_kernel(
    base: FloatArray, feet_xy: FloatArray, swing: int, dest: FloatArray, idx: IntArray,
    offsets_xy: FloatArray, c: float, s: float, sup_params: Any, planner_params: Any,
    legs: FloatArray, consts: FloatArray, certain: NDArray[np.bool_], extent: NDArray[np.int16],
    split: IntArray, links: IntArray,
    reasons: NDArray[np.int8], desired: FloatArray, target: FloatArray,
) -> None:
    """Stages 4-6 for candidates ``idx``: fill ``reasons``, ``desired`` and ``target`` (N, ...).

    ``sup_params``: (rect_margin, threshold, max_offset, use_centre, nominal_offset (2,),
    basis (2, 2), inverse basis, subdivisions); ``planner_params``: (margin, grid offsets
    (P, 2) heading frame in ring order, trajectory_step); ``legs`` ... ``links``: the stance
    tables and robot (:func:`stance_ok`). All mm, plate frame.
    """
    rect_margin, threshold, max_offset, use_centre, nominal, basis, inv, sub = sup_params
    margin, grid, step = planner_params
    bx, by = base[0], base[1]
    nxt = (swing + 1) % 4
    feet = feet_xy.copy()
    sup = np.empty((3, 2))
    nrm = np.empty((7, 2))
    off = np.empty(7)
    work = np.empty((4, 6))

    def ok_at(x: float, y: float) -> bool:  # the whole stance with the base at (x, y)
        return stance_ok(x, y, c, s, feet, legs, consts, certain, extent, split, links, work)

    def path_ok(x: float, y: float) -> bool:  # every sample of the straight path to (x, y)
        return _path_ok(bx, by, x, y, step, c, s, feet, legs, consts, certain, extent, split,
                        links, work)

    for a in idx:
        feet[swing, 0] = feet_xy[swing, 0] + offsets_xy[a, 0]
        feet[swing, 1] = feet_xy[swing, 1] + offsets_xy[a, 1]
        if not ok_at(bx, by):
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
        if _inside(px, py, nrm, off) and path_ok(px, py):
            reasons[a] = 0
            target[a, 0], target[a, 1] = px, py
            continue
        if not ok_at(bx, by):
            continue  # START_INFEASIBLE
        d0 = c * px + s * py
        d1 = -s * px + c * py
        for g in range(grid.shape[0]):
            u0, u1 = d0 + grid[g, 0], d1 + grid[g, 1]
            if not (lo0 - _TOL <= u0 <= hi0 + _TOL and lo1 - _TOL <= u1 <= hi1 + _TOL):
                continue
            ex = c * u0 - s * u1
            ey = s * u0 + c * u1
            if not _inside(ex, ey, nrm, off) or not ok_at(ex, ey):
                continue
            if path_ok(ex, ey):
                reasons[a] = 0
                target[a, 0], target[a, 1] = ex, ey
                break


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
        legs = np.column_stack([
            rb.hips, rb.link1, rb.link2, rb.knee_sign, np.asarray(rb.hip_limits)[:, 0],
            f.origins,
        ]).astype(np.float64)
        consts = np.array([f.cell, f.size, f.clearance, f._split_gap, bool(f.other_pairs)],
                          dtype=np.float64)
        self.tab = (
            np.ascontiguousarray(legs), consts, np.ascontiguousarray(f.certain),
            np.ascontiguousarray(f.extent),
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

    def applies(self, base: FloatArray) -> bool:
        """Whether the tables decide every stance of this state (no keep-out zone near)."""
        ko = self.keepouts
        return ko is None or bool(np.min(ko.distance(base)) > self.keepout_clear)

    def run(self, base: FloatArray, feet_xy: FloatArray, swing: int, dest: FloatArray,
            idx: IntArray, offsets_xy: FloatArray, reasons: NDArray[np.int8],
            desired: FloatArray, target: FloatArray) -> None:
        """Stages 4-6 for candidates ``idx`` (see :func:`geometry_kernel`), in place."""
        geometry_kernel(base, feet_xy, swing, dest, idx, offsets_xy, self.c, self.s,
                        self.sup, self.plan, *self.tab, reasons, desired, target)
