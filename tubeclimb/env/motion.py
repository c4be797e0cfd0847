"""Base motions for many candidate landings at once: the local search and trajectory of
:mod:`tubeclimb.planners.base_motion`, with a per-candidate desired point and an endpoint-only
stability test.

``BaseMotionPlanner.plan_batch`` shares one destination between all stances and applies one
oracle to trajectory samples and endpoints alike. The gait MDP needs two things it cannot
express: each candidate landing has its own desired point (:mod:`tubeclimb.env.support`), and
stability is a property of the *end* of the motion (the next leg lifts there), not of its
samples: the current base, where every trajectory starts, generally lies outside the next
support triangle. During the motion all four toes hold, so a sample only needs every leg to be
feasible; its static stability is implied, because the four-foot support polygon is convex,
contains both ends with margin >= threshold, and the distance to the boundary of a convex set is
concave along a segment.

The rule is otherwise the planner's: candidates around the desired point on the planner's own
search grid (``planner.offsets``, heading frame, ordered by ring; within a ring the grid order,
not the distance to the goal, breaks ties, so that the outcome depends on the stance relative to
the lattice alone and can be memoised), kept when inside the stable region; straight
trajectories sampled by :func:`~tubeclimb.planners.base_motion.straight_trajectory` at
``planner.trajectory_step``; the first candidate whose whole trajectory is feasible wins.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tubeclimb.planners.base_motion import BaseMotionPlanner, BasePlanStatus, straight_trajectory

FloatArray = NDArray[np.float64]
#: ``legs_ok(points (U, M, 2), stance (U,)) -> (U, M)``: every leg feasible with the base there.
LegsOkFn = Callable[[FloatArray, NDArray[np.int64]], NDArray[np.bool_]]

_CHUNK = 4
_TOL = 1e-9


@dataclass(frozen=True)
class MotionBatch:
    """Outcome per candidate: ``ok`` (C,), ``target`` (C, 2) mm (NaN if not ok), ``status``."""

    ok: NDArray[np.bool_]
    target: FloatArray
    status: NDArray[np.int64]


def plan_motions(
    planner: BaseMotionPlanner,
    current: FloatArray,
    yaw: float,
    desired: FloatArray,
    normals: FloatArray,
    offsets: FloatArray,
    legs_ok: LegsOkFn,
) -> MotionBatch:
    """Plan C base motions from ``current`` toward ``desired`` (C, 2), all mm.

    ``normals . x <= offsets`` ((C, 7, 2), (C, 7)) is each candidate's stable region (targets
    must lie in it); ``desired`` must already lie in it. Oracle calls: one for the straight
    paths (the common case ends there), one for the search candidates of the rest, then one
    per chunk of trajectories.
    """
    n_c = desired.shape[0]
    status = np.full(n_c, int(BasePlanStatus.NO_FEASIBLE_POSITION), dtype=np.int64)
    target = np.full((n_c, 2), np.nan)
    if n_c == 0:
        return MotionBatch(np.zeros(0, bool), target, status)
    step = planner.trajectory_step
    samples, _ = straight_trajectory(current, desired, step)
    ok = legs_ok(samples, np.arange(n_c))
    done = ok.all(axis=1)
    status[done] = BasePlanStatus.OK
    target[done] = desired[done]
    bad_start = ~done & ~ok[:, 0]
    status[bad_start] = BasePlanStatus.START_INFEASIBLE
    live = np.flatnonzero(~done & ~bad_start)
    if len(live) == 0:
        return MotionBatch(status == BasePlanStatus.OK, target, status)

    c, s = np.cos(yaw), np.sin(yaw)
    grid = planner.offsets @ np.array([[c, s], [-s, c]])  # heading frame -> plate frame
    cand = desired[live, None, :] + grid[None]  # (L, P, 2)
    nl = normals[live]
    proj = cand[..., 0, None] * nl[:, None, :, 0] + cand[..., 1, None] * nl[:, None, :, 1]
    inside = np.all(proj <= offsets[live, None, :] + _TOL, axis=-1)
    rings = np.broadcast_to(planner.rings, inside.shape)
    order = np.lexsort((rings, ~inside), axis=-1)
    cand = np.take_along_axis(cand, order[..., None], axis=1)
    inside = np.take_along_axis(inside, order, axis=1)
    m = max(int(inside.sum(axis=1).max()), 1)
    cand, inside = cand[:, :m], inside[:, :m]
    cand_ok = legs_ok(cand, live) & inside
    n_feasible = cand_ok.sum(axis=1)
    keep = n_feasible > 0
    status[live[keep]] = BasePlanStatus.TRAJECTORY_BLOCKED
    live, cand, cand_ok, n_feasible = live[keep], cand[keep], cand_ok[keep], n_feasible[keep]

    rank = np.cumsum(cand_ok, axis=1) - 1
    pending = np.ones(len(live), dtype=bool)
    start = 0
    while pending.any():
        rows = np.flatnonzero(pending & (n_feasible > start))
        if len(rows) == 0:
            break
        sel = cand_ok[rows][:, :, None] & (
            rank[rows][:, :, None] == (start + np.arange(_CHUNK))[None, None, :]
        )
        has = sel.any(axis=1)
        col = np.argmax(sel, axis=1)
        ends = np.take_along_axis(cand[rows], col[..., None], axis=1)  # (R, CHUNK, 2)
        traj, _ = straight_trajectory(current, ends.reshape(-1, 2), step)
        k = traj.shape[1]
        ok = legs_ok(traj.reshape(len(rows), _CHUNK * k, 2), live[rows])
        whole = ok.reshape(len(rows), _CHUNK, k).all(axis=2) & has
        found = whole.any(axis=1)
        pick = np.argmax(whole, axis=1)
        won = rows[found]
        status[live[won]] = BasePlanStatus.OK
        target[live[won]] = ends[found, pick[found]]
        pending[won] = False
        start += _CHUNK
    return MotionBatch(status == BasePlanStatus.OK, target, status)
