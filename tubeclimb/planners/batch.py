"""The base motion planner's rule for many candidate stances at once, stage by stage.

:meth:`tubeclimb.planners.base_motion.BaseMotionPlanner.plan_batch` gives C stances (feet
(C, 3, 2)) the same plans as ``plan`` would one by one, vectorised over C and evaluated
progressively, so the feasibility oracle sees only the stances still unresolved:

0. the desired points (KKT, or given by the caller);
1. the straight paths to them, one oracle call, which settles the common case;
2. every admissible search candidate of the remaining stances, one call;
3. trajectories to the feasible candidates in search order, ``TRAJECTORY_CHUNK`` per stance
   per call, until every stance has a target or has run out of candidates.

Each stage is a method of :class:`_BatchRun`, which holds what the stages share (the inputs,
the oracle-call count and the per-stance results filled in as they progress). All mm, plate
frame.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING

import numpy as np

from tubeclimb.planners.kkt import (
    KKT_TOL,
    desired_base_position,
    rotate_from_heading,
    rotate_to_heading,
    support_rectangles,
)
from tubeclimb.planners.plans import BasePlanStatus, BatchPlan, straight_trajectory

if TYPE_CHECKING:
    from tubeclimb.planners.base_motion import BaseMotionPlanner, FeasibleBatchFn, TieBreak

#: Candidate trajectories checked per oracle call once the desired point has failed.
TRAJECTORY_CHUNK = 4


def ordered_candidates(
    desired_rot: np.ndarray,
    dest_rot: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    offsets: np.ndarray,
    rings: np.ndarray,
    stay_in_rectangle: bool,
    tie_break: TieBreak = "destination",
    admissible: Callable[[np.ndarray], np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Search candidates (R, P, 2) in the heading frame, in search order, and ``inside`` (R, P).

    Order: admissible (inside the rectangle, and passing ``admissible(candidates (R, P, 2))``
    when given) first, then ring (exact squared grid distance from the desired point), then
    distance to the destination ``dest_rot`` ((2,) or (R, 2)) or, for ``tie_break="grid"``,
    the grid order. The sort is stable. Both ``plan`` and ``plan_batch`` go through here, so
    they rank candidates identically.
    """
    cand = desired_rot[:, None, :] + offsets[None, :, :]
    if stay_in_rectangle:
        inside = np.all(
            (cand >= lo[:, None, :] - KKT_TOL) & (cand <= hi[:, None, :] + KKT_TOL), axis=-1
        )
    else:
        inside = np.ones(cand.shape[:2], dtype=bool)
    if admissible is not None:
        inside &= admissible(cand)
    ring = np.broadcast_to(rings, inside.shape)
    if tie_break == "grid":
        order = np.lexsort((ring, ~inside), axis=-1)
    else:
        dist = np.linalg.norm(cand - dest_rot.reshape(-1, 1, 2), axis=-1)
        order = np.lexsort((dist, ring, ~inside), axis=-1)
    cand = np.take_along_axis(cand, order[..., None], axis=1)
    inside = np.take_along_axis(inside, order, axis=1)
    return cand, inside


def plan_batch(
    planner: BaseMotionPlanner,
    current_base: np.ndarray,
    yaw: float,
    support_feet_world: np.ndarray,
    destination: np.ndarray,
    feasible_batch: FeasibleBatchFn,
    *,
    desired: np.ndarray | None = None,
    endpoint_batch: FeasibleBatchFn | None = None,
) -> BatchPlan:
    """:meth:`BaseMotionPlanner.plan_batch` (see there for the arguments), stage by stage."""
    run = _BatchRun(
        planner,
        current_base,
        yaw,
        support_feet_world,
        destination,
        feasible_batch,
        endpoint_batch,
        desired,
    )
    live = run.desired_points()
    if len(live):
        live = run.straight_paths(live)
    if len(live):
        live, cand, cand_ok = run.search_candidates(live)
        run.candidate_trajectories(live, cand, cand_ok)
    return run.result()


class _BatchRun:
    """One :func:`plan_batch` call: its inputs, its oracle calls, its per-stance results.

    ``live`` arrays are the stance indices a stage still has to resolve.
    """

    def __init__(
        self,
        planner: BaseMotionPlanner,
        current_base: np.ndarray,
        yaw: float,
        support_feet_world: np.ndarray,
        destination: np.ndarray,
        feasible_batch: FeasibleBatchFn,
        endpoint_batch: FeasibleBatchFn | None,
        desired: np.ndarray | None,
    ) -> None:
        current = np.asarray(current_base, dtype=np.float64)
        dest = np.asarray(destination, dtype=np.float64)
        feet = np.asarray(support_feet_world, dtype=np.float64)
        if feet.ndim != 3 or feet.shape[1:] != (3, 2):
            raise ValueError(f"support_feet_world must have shape (C, 3, 2), got {feet.shape}")
        n_c = feet.shape[0]
        if dest.shape not in ((2,), (n_c, 2)):
            raise ValueError(f"destination must have shape (2,) or ({n_c}, 2), got {dest.shape}")
        if desired is not None and np.shape(desired) != (n_c, 2):
            raise ValueError(f"desired must have shape ({n_c}, 2), got {np.shape(desired)}")
        self.planner = planner
        self.current = current
        self.yaw = yaw
        self.feasible_batch = feasible_batch
        self.endpoint_batch = endpoint_batch
        self.given_desired = desired
        self.calls = 0
        self.lo, self.hi, self.empty = support_rectangles(feet, yaw, planner.margin)
        self.span = self.hi - self.lo + 2.0 * planner.margin
        self.status = np.full(n_c, BasePlanStatus.EMPTY_RECTANGLE, dtype=np.int64)
        self.desired = np.full((n_c, 2), np.nan)
        self.desired_rot = np.full((n_c, 2), np.nan)
        self.target = np.full((n_c, 2), np.nan)
        self.n_checked = np.zeros(n_c, dtype=np.int64)
        self.n_feasible = np.zeros(n_c, dtype=np.int64)
        self.blocked_sample = np.zeros(n_c, dtype=np.int64)
        self.blocked_of = np.zeros(n_c, dtype=np.int64)
        self.blocked_dist = np.zeros(n_c)
        self.dest_rot = rotate_to_heading(dest, yaw)

    def ask(self, fn: FeasibleBatchFn, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """One oracle call, counted, its answer's shape checked: (U, M) bool."""
        self.calls += 1
        out = np.asarray(fn(points, rows), dtype=bool)
        if out.shape != points.shape[:2]:
            raise ValueError(f"oracle returned shape {out.shape}, expected {points.shape[:2]}")
        return out

    def dest_of(self, rows: np.ndarray) -> np.ndarray:
        """The destination (heading frame) of stances ``rows``: shared, or one per stance."""
        return self.dest_rot if self.dest_rot.ndim == 1 else self.dest_rot[rows]

    def desired_points(self) -> np.ndarray:
        """Stage 0: the desired point of every stance whose rectangle is not empty; those."""
        live = np.flatnonzero(~self.empty)
        if len(live):
            yaw = self.yaw
            if self.given_desired is None:
                self.desired_rot[live] = desired_base_position(
                    self.dest_of(live), self.lo[live], self.hi[live]
                ).x
                self.desired[live] = rotate_from_heading(self.desired_rot[live], yaw)
            else:
                self.desired[live] = np.asarray(self.given_desired, dtype=np.float64)[live]
                self.desired_rot[live] = rotate_to_heading(self.desired[live], yaw)
        return live

    def straight_paths(self, live: np.ndarray) -> np.ndarray:
        """Stage 1: the straight path to each desired point; the stances it did not settle."""
        samples, counts = straight_trajectory(
            self.current, self.desired[live], self.planner.trajectory_step
        )
        ok = self.ask(self.feasible_batch, samples, live)
        done = ok.all(axis=1)
        if self.endpoint_batch is not None:
            done &= self.ask(self.endpoint_batch, self.desired[live, None], live)[:, 0]
        self.status[live[done]] = BasePlanStatus.OK
        self.target[live[done]] = self.desired[live[done]]
        bad_start = ~done & ~ok[:, 0]
        self.status[live[bad_start]] = BasePlanStatus.START_INFEASIBLE
        return live[~done & ~bad_start]

    def _admissible(self, rows: np.ndarray, cand_rot: np.ndarray) -> np.ndarray:
        """The caller's end-point test of search candidates (R, P, 2) of stances ``rows``."""
        assert self.endpoint_batch is not None
        return self.ask(self.endpoint_batch, rotate_from_heading(cand_rot, self.yaw), rows)

    def search_candidates(self, live: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stage 2: every admissible search candidate of stances ``live``, one oracle call.

        Returns the stances with some feasible candidate, their candidates (R, M, 2) in search
        order (plate frame) and which of them are feasible (R, M)."""
        p = self.planner
        cand_rot, inside = ordered_candidates(
            self.desired_rot[live],
            self.dest_of(live),
            self.lo[live],
            self.hi[live],
            p.offsets,
            p.rings,
            p.stay_in_rectangle,
            p.tie_break,
            None if self.endpoint_batch is None else partial(self._admissible, live),
        )
        n_in = inside.sum(axis=1)
        m = max(int(n_in.max()), 1)
        cand = rotate_from_heading(cand_rot[:, :m], self.yaw)
        cand_ok = self.ask(self.feasible_batch, cand, live) & inside[:, :m]
        self.n_checked[live] = n_in
        self.n_feasible[live] = cand_ok.sum(axis=1)
        none = self.n_feasible[live] == 0
        self.status[live[none]] = BasePlanStatus.NO_FEASIBLE_POSITION
        keep = ~none
        live, cand, cand_ok = live[keep], cand[keep], cand_ok[keep]
        self.status[live] = BasePlanStatus.TRAJECTORY_BLOCKED
        return live, cand, cand_ok

    def candidate_trajectories(
        self, live: np.ndarray, cand: np.ndarray, cand_ok: np.ndarray
    ) -> None:
        """Stage 3: trajectories to the feasible candidates, in order, a chunk per call; the
        first wholly feasible one of a stance is its target."""
        current = self.current
        rank = np.cumsum(cand_ok, axis=1) - 1  # rank among the feasible ones, per row
        start = 0
        pending = np.ones(len(live), dtype=bool)
        while pending.any():
            rows = np.flatnonzero(pending & (self.n_feasible[live] > start))
            if len(rows) == 0:
                break
            chunk = TRAJECTORY_CHUNK
            # column of the feasible candidate with rank start + j, per row (or -1)
            sel = cand_ok[rows][:, :, None] & (
                rank[rows][:, :, None] == (start + np.arange(chunk))[None, None, :]
            )
            has = sel.any(axis=1)  # (R, chunk)
            col = np.argmax(sel, axis=1)  # (R, chunk); 0 where missing (masked by has)
            ends = np.take_along_axis(cand[rows], col.reshape(len(rows), chunk, 1), axis=1)
            samples, counts = straight_trajectory(
                current, ends.reshape(-1, 2), self.planner.trajectory_step
            )
            k = samples.shape[1]
            ok = self.ask(self.feasible_batch, samples.reshape(len(rows), chunk * k, 2), live[rows])
            ok = ok.reshape(len(rows), chunk, k)
            whole = ok.all(axis=2) & has
            if start == 0:
                self._note_first_blocked(live[rows], ok[:, 0, :], samples, counts, chunk)
            found = whole.any(axis=1)
            pick = np.argmax(whole, axis=1)
            won = rows[found]
            stance = live[won]
            self.status[stance] = BasePlanStatus.OK
            self.target[stance] = ends[found, pick[found]]
            pending[won] = False
            start += chunk

    def _note_first_blocked(
        self,
        stance: np.ndarray,
        first: np.ndarray,
        samples: np.ndarray,
        counts: np.ndarray,
        chunk: int,
    ) -> None:
        """Where the path to each stance's nearest feasible candidate was first blocked (for
        the plan's reason)."""
        n, k = len(stance), samples.shape[1]
        j = np.argmin(first, axis=1)
        self.blocked_sample[stance] = j
        self.blocked_of[stance] = counts.reshape(n, chunk)[:, 0] - 1
        pts = samples.reshape(n, chunk, k, 2)[np.arange(n), 0, j]
        self.blocked_dist[stance] = np.linalg.norm(pts - self.current, axis=-1)

    def result(self) -> BatchPlan:
        """The plans, as filled in by the stages."""
        p = self.planner
        return BatchPlan(
            ok=self.status == BasePlanStatus.OK,
            desired=self.desired,
            target=self.target,
            status=self.status,
            current_base=self.current,
            trajectory_step=p.trajectory_step,
            margin=p.margin,
            search_radius=p.search_radius,
            span=self.span,
            n_checked=self.n_checked,
            n_feasible=self.n_feasible,
            blocked_sample=self.blocked_sample,
            blocked_of=self.blocked_of,
            blocked_dist=self.blocked_dist,
            oracle_calls=self.calls,
        )
