"""The base motion of one landing: the compiled twin of the base motion planner's rule
(:meth:`tubeclimb.planners.base_motion.BaseMotionPlanner.plan_batch` with
``tie_break="grid"``, as :func:`tubeclimb.env.masks.plan_landing_motions` calls it).

The straight path to the desired point, else the admissible search candidates in grid order,
each end point tested, then its straight trajectory; the first whose every sample is feasible
wins (``straight_trajectory`` spacing).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.jit import TOL, inline, no_refcount
from tubeclimb.env.compiled.stance import feasible_nb
from tubeclimb.env.compiled.support import in_region_nb

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@no_refcount
def trajectory_feasible_nb(
    bx: float,
    by: float,
    ex: float,
    ey: float,
    step: float,
    c: float,
    s: float,
    feet: FloatArray,
    legs: FloatArray,
    consts: FloatArray,
    table: NDArray[np.int16],
    split: IntArray,
    links: IntArray,
    work: FloatArray,
    first: int,
    end_known: bool,
) -> bool:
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
        if not feasible_nb(px, py, c, s, feet, legs, consts, table, split, links, work, first):
            return False
    return True


@inline  # into landing_geometry_nb, whose code it was: compiled there, without refcounts
def plan_landing_motions_nb(
    bx: float,
    by: float,
    px: float,
    py: float,
    sup: FloatArray,
    nrm: FloatArray,
    off: FloatArray,
    c: float,
    s: float,
    margin: float,
    grid: FloatArray,
    step: float,
    feet: FloatArray,
    legs: FloatArray,
    consts: FloatArray,
    table: NDArray[np.int16],
    split: IntArray,
    links: IntArray,
    work: FloatArray,
    swing: int,
) -> tuple[bool, float, float]:
    """The base motion of one landing: (found, target x, target y), mm, plate frame.

    From the base (``bx``, ``by``), whose landing stance ``feet`` (4, 2) is feasible, toward the
    snapped desired point (``px``, ``py``) of the stable region ``nrm``, ``off``; ``sup`` (3, 2)
    the support feet, ``margin``, ``grid`` and ``step`` the planner's rule
    (:class:`~tubeclimb.env.compiled.layout.PlannerParams`); ``work`` the stance test's scratch.
    """
    # The planner: rectangle of the support feet (heading frame), then the search.
    lo0 = lo1 = np.inf
    hi0 = hi1 = -np.inf
    for w in range(3):
        u0 = c * sup[w, 0] + s * sup[w, 1]
        u1 = -s * sup[w, 0] + c * sup[w, 1]
        lo0, hi0 = min(lo0, u0), max(hi0, u0)
        lo1, hi1 = min(lo1, u1), max(hi1, u1)
    lo0, lo1, hi0, hi1 = lo0 + margin, lo1 + margin, hi0 - margin, hi1 - margin
    if hi0 < lo0 or hi1 < lo1:
        return False, np.nan, np.nan
    # Every path starts at the landing stance, feasible (checked by the caller): the planner's
    # START_INFEASIBLE cannot occur, and no path needs its first sample tested again.
    if (
        in_region_nb(px, py, nrm, off)
        and feasible_nb(px, py, c, s, feet, legs, consts, table, split, links, work, swing)
        and trajectory_feasible_nb(
            bx, by, px, py, step, c, s, feet, legs, consts, table, split, links, work, swing, True
        )
    ):
        return True, px, py
    d0 = c * px + s * py
    d1 = -s * px + c * py
    for g in range(grid.shape[0]):
        u0, u1 = d0 + grid[g, 0], d1 + grid[g, 1]
        if not (lo0 - TOL <= u0 <= hi0 + TOL and lo1 - TOL <= u1 <= hi1 + TOL):
            continue
        ex = c * u0 - s * u1
        ey = s * u0 + c * u1
        if not in_region_nb(ex, ey, nrm, off) or not feasible_nb(
            ex, ey, c, s, feet, legs, consts, table, split, links, work, swing
        ):
            continue
        if trajectory_feasible_nb(
            bx, by, ex, ey, step, c, s, feet, legs, consts, table, split, links, work, swing, True
        ):
            return True, ex, ey
    return False, np.nan, np.nan
