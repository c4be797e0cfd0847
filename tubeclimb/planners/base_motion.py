"""Base motion planner (paper section 4.2): where the base goes after a foot lands, and how.

Three steps, all in mm, plate frame unless said otherwise:

1. the optimal desired base position: the point of the support rectangle (bounding rectangle of
   the three feet that support the next swing, in the base-heading frame, shrunk by a margin)
   nearest the motion-direction destination (closed-form KKT, :mod:`tubeclimb.planners.kkt`);
2. a local search around it for a base position where the whole stance is feasible, over a
   grid aligned with the base heading, ``search_step`` apart, up to ``search_radius``, inside
   the shrunk rectangle (the constraint of step 1 holds for the final target too). Candidates
   are ordered by distance from the desired point (grid rings, exact), then by distance from
   the global destination (or, with ``tie_break="grid"``, in grid order);
3. the base trajectory: the straight segment from the current base to a candidate, sampled no
   more than ``trajectory_step`` apart, every sample (start and end included) feasible.

The chosen target is the first candidate, in that order, whose whole trajectory is feasible.
Feasibility is a callback, so the planner knows nothing about robots or plates: ``plan`` takes
``feasible(points (M, 2)) -> (M,) bool``; ``plan_batch`` takes
``feasible_batch(points (U, M, 2), stance_index (U,) int) -> (U, M) bool`` where row ``u``
belongs to candidate stance ``stance_index[u]`` (the batch is evaluated progressively, so
only unresolved stances are asked about again).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from tubeclimb.planners.batch import TRAJECTORY_CHUNK, ordered_candidates, plan_batch
from tubeclimb.planners.kkt import (
    CONSTRAINT_NAMES,
    CvxpyDesiredBase,
    EmptySupportRectangleError,
    KKTSolution,
    desired_base_position,
    desired_base_position_cvxpy,
    rotate_from_heading,
    rotate_to_heading,
    support_rectangle,
    support_rectangles,
)
from tubeclimb.planners.plans import (
    BaseMotionPlan,
    BasePlanStatus,
    BatchPlan,
    plan_reason,
    straight_trajectory,
)

__all__ = [
    "CONSTRAINT_NAMES",
    "BasePlanStatus",
    "BaseMotionPlan",
    "BaseMotionPlanner",
    "BatchPlan",
    "CvxpyDesiredBase",
    "EmptySupportRectangleError",
    "FeasibleFn",
    "FeasibleBatchFn",
    "KKTSolution",
    "TRAJECTORY_CHUNK",
    "desired_base_position",
    "desired_base_position_cvxpy",
    "straight_trajectory",
    "support_rectangle",
    "support_rectangles",
]

#: ``feasible(points (M, 2) mm) -> (M,) bool``: is the whole stance feasible with the base there.
FeasibleFn = Callable[[np.ndarray], np.ndarray]
#: ``feasible_batch(points (U, M, 2) mm, stance_index (U,) int) -> (U, M) bool``.
FeasibleBatchFn = Callable[[np.ndarray, np.ndarray], np.ndarray]
#: How search candidates of one ring are ordered: by distance to the destination, or grid order.
TieBreak = Literal["destination", "grid"]


class BaseMotionPlanner:
    """Desired point by KKT, local search for a feasible base, feasible straight trajectory.

    Parameters (mm): ``margin`` shrinks the support rectangle; ``search_radius`` and
    ``search_step`` define the search grid around the desired point; ``trajectory_step`` is the
    largest spacing between checked trajectory samples; ``stay_in_rectangle`` keeps search
    candidates inside the shrunk rectangle (the §4.2 constraint); ``tie_break`` orders the
    candidates of one ring by distance to the destination (default) or keeps the grid order
    (then the outcome depends on the stance relative to the desired point alone, which is what
    lets a caller memoise plans by relative state).
    """

    def __init__(
        self,
        margin: float = 5.0,
        search_radius: float = 15.0,
        search_step: float = 2.5,
        trajectory_step: float = 2.5,
        stay_in_rectangle: bool = True,
        tie_break: TieBreak = "destination",
    ) -> None:
        if margin < 0.0:
            raise ValueError(f"margin must be >= 0 mm, got {margin}")
        for name, value in (
            ("search_radius", search_radius),
            ("search_step", search_step),
            ("trajectory_step", trajectory_step),
        ):
            if not value > 0.0:
                raise ValueError(f"{name} must be > 0 mm, got {value}")
        self.margin = float(margin)
        self.search_radius = float(search_radius)
        self.search_step = float(search_step)
        self.trajectory_step = float(trajectory_step)
        self.stay_in_rectangle = stay_in_rectangle
        if tie_break not in ("destination", "grid"):
            raise ValueError(f"tie_break must be 'destination' or 'grid', got {tie_break!r}")
        self.tie_break: TieBreak = tie_break
        n = int(np.floor(search_radius / search_step + 1e-9))
        k = np.arange(-n, n + 1)
        grid = np.stack(np.meshgrid(k, k, indexing="ij"), axis=-1).reshape(-1, 2)
        ring = (grid**2).sum(axis=1)
        keep = ring * search_step**2 <= search_radius**2 * (1.0 + 1e-9)
        grid, ring = grid[keep], ring[keep]
        first = np.argsort(ring, kind="stable")
        #: Grid offsets (P, 2) in the heading frame, mm, and their exact squared ring index.
        self.offsets = grid[first].astype(np.float64) * search_step
        self.rings = ring[first]

    # ----------------------------------------------------------------------------- single
    def plan(
        self,
        current_base: np.ndarray,
        yaw: float,
        support_feet_world: np.ndarray,
        destination: np.ndarray,
        feasible: FeasibleFn,
    ) -> BaseMotionPlan:
        """Plan one base motion (mm, rad); see the module docstring for the rule.

        Oracle calls: one when the straight path to the desired point is feasible (the common
        case), then one for all search candidates, then one per candidate trajectory tried.
        """
        current = np.asarray(current_base, dtype=np.float64)
        dest = np.asarray(destination, dtype=np.float64)
        feet = np.asarray(support_feet_world, dtype=np.float64)
        if feet.shape != (3, 2):
            raise ValueError(f"support_feet_world must have shape (3, 2), got {feet.shape}")
        nan2 = np.full(2, np.nan)
        # the facts the reason sentence needs, filled in as the plan progresses
        info: dict[str, Any] = {
            "margin": self.margin,
            "radius": self.search_radius,
            "span": np.zeros(2),
            "n_checked": 0,
            "n_feasible": 0,
            "blocked_sample": 0,
            "blocked_of": 0,
            "blocked_dist": 0.0,
            "target_offset": 0.0,
        }

        def fail(status: BasePlanStatus, desired: np.ndarray) -> BaseMotionPlan:
            return BaseMotionPlan(
                False, desired, nan2.copy(), np.empty((0, 2)), plan_reason(status, **info), status
            )

        def success(desired: np.ndarray, target: np.ndarray, traj: np.ndarray) -> BaseMotionPlan:
            info["target_offset"] = float(np.linalg.norm(target - desired))
            return BaseMotionPlan(
                True,
                desired,
                target.copy(),
                traj,
                plan_reason(BasePlanStatus.OK, **info),
                BasePlanStatus.OK,
            )

        lo, hi, empty = support_rectangles(feet, yaw, self.margin)
        if empty:
            info["span"] = hi - lo + 2.0 * self.margin
            return fail(BasePlanStatus.EMPTY_RECTANGLE, nan2.copy())
        dest_rot = rotate_to_heading(dest, yaw)
        desired_rot = desired_base_position(dest_rot, lo, hi).x
        desired = rotate_from_heading(desired_rot, yaw)

        samples, counts = straight_trajectory(current, desired, self.trajectory_step)
        traj = samples[0, : counts[0]]
        ok = np.asarray(feasible(traj), dtype=bool)
        if ok.all():
            return success(desired, desired, traj)
        if not ok[0]:
            return fail(BasePlanStatus.START_INFEASIBLE, desired)

        cand_rot, inside = ordered_candidates(
            desired_rot[None],
            dest_rot,
            lo[None],
            hi[None],
            self.offsets,
            self.rings,
            self.stay_in_rectangle,
            self.tie_break,
        )
        cand = rotate_from_heading(cand_rot[0][inside[0]], yaw)
        info["n_checked"] = len(cand)
        feasible_cand = cand[np.asarray(feasible(cand), dtype=bool)]
        info["n_feasible"] = len(feasible_cand)
        if len(feasible_cand) == 0:
            return fail(BasePlanStatus.NO_FEASIBLE_POSITION, desired)
        for i, target in enumerate(feasible_cand):
            samples, counts = straight_trajectory(current, target, self.trajectory_step)
            traj = samples[0, : counts[0]]
            ok = np.asarray(feasible(traj), dtype=bool)
            if ok.all():
                return success(desired, target, traj)
            if i == 0:
                j = int(np.argmin(ok))
                info["blocked_sample"], info["blocked_of"] = j, len(traj) - 1
                info["blocked_dist"] = float(np.linalg.norm(traj[j] - current))
        return fail(BasePlanStatus.TRAJECTORY_BLOCKED, desired)

    # ------------------------------------------------------------------------------ batch
    def plan_batch(
        self,
        current_base: np.ndarray,
        yaw: float,
        support_feet_world: np.ndarray,
        destination: np.ndarray,
        feasible_batch: FeasibleBatchFn,
        *,
        desired: np.ndarray | None = None,
        endpoint_batch: FeasibleBatchFn | None = None,
    ) -> BatchPlan:
        """Plan for C candidate stances at once (feet (C, 3, 2)); same rule and result as ``plan``.

        Vectorised over C and evaluated progressively, so the oracle sees only the stances
        still unresolved: (1) the straight paths to the C desired points, one call, which
        settles the common case; (2) all search candidates of the remaining stances, one call;
        (3) candidate trajectories, ``TRAJECTORY_CHUNK`` per stance per call, until every
        stance has a target or has run out of candidates (the stages:
        :mod:`tubeclimb.planners.batch`).

        Options for callers whose candidates differ by more than their feet (mm, plate frame):
        ``destination`` may be (C, 2), one per stance; ``desired`` (C, 2) replaces the KKT
        points (it must lie in each rectangle; the caller may have solved a tighter problem);
        ``endpoint_batch`` (same signature as ``feasible_batch``) is an extra test for the
        positions where a motion may *end* (desired points and search candidates), e.g.
        static stability, which a trajectory sample need not pass while all feet hold. Search
        candidates that fail it are not admissible: they are neither counted nor sent to
        ``feasible_batch``. The defaults give the single-destination rule of ``plan``.
        """
        return plan_batch(
            self,
            current_base,
            yaw,
            support_feet_world,
            destination,
            feasible_batch,
            desired=desired,
            endpoint_batch=endpoint_batch,
        )
