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
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Literal

import numpy as np

from tubeclimb.planners.kkt import (
    CONSTRAINT_NAMES,
    KKT_TOL,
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

#: Candidate trajectories checked per oracle call once the desired point has failed.
_TRAJECTORY_CHUNK = 4


class BasePlanStatus(IntEnum):
    """Outcome of a base plan; every failure has its own sentence in the plan's ``reason``."""

    OK = 0
    EMPTY_RECTANGLE = 1
    START_INFEASIBLE = 2
    NO_FEASIBLE_POSITION = 3
    TRAJECTORY_BLOCKED = 4


@dataclass(frozen=True)
class BaseMotionPlan:
    """One base motion. ``desired``: KKT point (NaN if the rectangle is empty); ``target`` and
    ``trajectory`` (K, 2), from the current base to the target, are NaN / empty when ``ok`` is
    false, so a failed plan cannot be executed by mistake. All mm, plate frame."""

    ok: bool
    desired: np.ndarray
    target: np.ndarray
    trajectory: np.ndarray
    reason: str
    status: BasePlanStatus


def straight_trajectory(
    start: np.ndarray, ends: np.ndarray, step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Samples of the segments ``start -> ends[i]``, at most ``step`` mm apart, mm.

    Segment i gets ``n_i + 1`` samples with ``n_i = max(1, ceil(|end - start| / step))``,
    equally spaced, the first exactly ``start`` and the last exactly ``end``. For a batch of
    ends (N, 2) the result is (N, K, 2) with K the largest sample count; shorter rows are
    padded by repeating their end (checking it twice changes no verdict). Returns the samples
    and the per-row counts (N,).
    """
    start = np.asarray(start, dtype=np.float64)
    ends = np.asarray(ends, dtype=np.float64).reshape(-1, 2)
    delta = ends - start
    n = np.maximum(1, np.ceil(np.linalg.norm(delta, axis=-1) / step - 1e-12).astype(np.int64))
    k = int(n.max()) + 1 if len(n) else 1
    t = np.arange(k, dtype=np.float64)[None, :] / n[:, None]
    samples = start + t[..., None] * delta[:, None, :]
    samples = np.where((t >= 1.0)[..., None], ends[:, None, :], samples)
    return samples, n + 1


def _ordered_candidates(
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


def _reason(
    status: BasePlanStatus,
    *,
    margin: float,
    radius: float,
    span: np.ndarray,
    n_checked: int,
    n_feasible: int,
    blocked_sample: int,
    blocked_of: int,
    blocked_dist: float,
    target_offset: float,
) -> str:
    """The sentence a plan carries; one formatter so ``plan`` and ``plan_batch`` agree."""
    if status == BasePlanStatus.OK:
        if target_offset <= KKT_TOL:
            return "desired base position feasible"
        return f"desired base position infeasible; target {target_offset:.1f} mm from it"
    if status == BasePlanStatus.EMPTY_RECTANGLE:
        return (
            f"support rectangle empty after {margin:.1f} mm margin (feet span "
            f"{span[0]:.1f} x {span[1]:.1f} mm along base x, y)"
        )
    if status == BasePlanStatus.START_INFEASIBLE:
        return "current base position is not feasible for this stance"
    if status == BasePlanStatus.NO_FEASIBLE_POSITION:
        return (
            f"no feasible base position within {radius:.1f} mm of the desired point "
            f"({n_checked} candidates checked)"
        )
    return (
        f"trajectory blocked for all {n_feasible} feasible base positions within {radius:.1f} mm"
        f" (nearest: at sample {blocked_sample} of {blocked_of}, {blocked_dist:.1f} mm from "
        "the current base)"
    )


@dataclass(frozen=True)
class BatchPlan:
    """Base plans for C candidate stances sharing base, yaw and destination (mm, plate frame).

    ``ok`` (C,), ``desired`` / ``target`` (C, 2) (NaN where not applicable, as in
    :class:`BaseMotionPlan`), ``status`` (C,) :class:`BasePlanStatus` values. Trajectories and
    reasons are built on demand (:meth:`trajectory`, :meth:`reason`, :meth:`plan`): the mask
    only needs ``ok``, and the env only executes one plan. ``n_checked`` / ``n_feasible`` count
    search candidates (admissible / feasible end points), ``blocked_*`` describe where the
    nearest feasible candidate's path was first blocked (sample index, last index, mm from the
    current base); ``oracle_calls`` is the number of ``feasible_batch`` calls made.
    """

    ok: np.ndarray
    desired: np.ndarray
    target: np.ndarray
    status: np.ndarray
    current_base: np.ndarray
    trajectory_step: float
    margin: float
    search_radius: float
    span: np.ndarray
    n_checked: np.ndarray
    n_feasible: np.ndarray
    blocked_sample: np.ndarray
    blocked_of: np.ndarray
    blocked_dist: np.ndarray
    oracle_calls: int

    def trajectory(self, c: int) -> np.ndarray:
        """Trajectory (K, 2) of candidate ``c``; empty (0, 2) if its plan failed."""
        if not self.ok[c]:
            return np.empty((0, 2))
        samples, counts = straight_trajectory(
            self.current_base, self.target[c], self.trajectory_step
        )
        return samples[0, : counts[0]]

    def reason(self, c: int) -> str:
        """The same sentence :meth:`BaseMotionPlanner.plan` gives for candidate ``c``."""
        status = BasePlanStatus(int(self.status[c]))
        offset = 0.0
        if status == BasePlanStatus.OK:
            offset = float(np.linalg.norm(self.target[c] - self.desired[c]))
        return _reason(
            status,
            margin=self.margin,
            radius=self.search_radius,
            span=self.span[c],
            n_checked=int(self.n_checked[c]),
            n_feasible=int(self.n_feasible[c]),
            blocked_sample=int(self.blocked_sample[c]),
            blocked_of=int(self.blocked_of[c]),
            blocked_dist=float(self.blocked_dist[c]),
            target_offset=offset,
        )

    def plan(self, c: int) -> BaseMotionPlan:
        """Candidate ``c`` as a :class:`BaseMotionPlan` (equal to what ``plan`` returns)."""
        return BaseMotionPlan(
            ok=bool(self.ok[c]),
            desired=self.desired[c].copy(),
            target=self.target[c].copy(),
            trajectory=self.trajectory(c),
            reason=self.reason(c),
            status=BasePlanStatus(int(self.status[c])),
        )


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
            "margin": self.margin, "radius": self.search_radius, "span": np.zeros(2),
            "n_checked": 0, "n_feasible": 0, "blocked_sample": 0, "blocked_of": 0,
            "blocked_dist": 0.0, "target_offset": 0.0,
        }

        def fail(status: BasePlanStatus, desired: np.ndarray) -> BaseMotionPlan:
            return BaseMotionPlan(False, desired, nan2.copy(), np.empty((0, 2)),
                                  _reason(status, **info), status)

        def success(desired: np.ndarray, target: np.ndarray, traj: np.ndarray) -> BaseMotionPlan:
            info["target_offset"] = float(np.linalg.norm(target - desired))
            return BaseMotionPlan(True, desired, target.copy(), traj,
                                  _reason(BasePlanStatus.OK, **info), BasePlanStatus.OK)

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

        cand_rot, inside = _ordered_candidates(
            desired_rot[None], dest_rot, lo[None], hi[None], self.offsets, self.rings,
            self.stay_in_rectangle, self.tie_break,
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
        (3) candidate trajectories, ``_TRAJECTORY_CHUNK`` per stance per call, until every
        stance has a target or has run out of candidates.

        Options for callers whose candidates differ by more than their feet (mm, plate frame):
        ``destination`` may be (C, 2), one per stance; ``desired`` (C, 2) replaces the KKT
        points (it must lie in each rectangle; the caller may have solved a tighter problem);
        ``endpoint_batch`` (same signature as ``feasible_batch``) is an extra test for the
        positions where a motion may *end* (desired points and search candidates), e.g.
        static stability, which a trajectory sample need not pass while all feet hold. Search
        candidates that fail it are not admissible: they are neither counted nor sent to
        ``feasible_batch``. The defaults give the single-destination rule of ``plan``.
        """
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
        calls = 0

        def oracle(fn: FeasibleBatchFn, points: np.ndarray, rows: np.ndarray) -> np.ndarray:
            nonlocal calls
            calls += 1
            out = np.asarray(fn(points, rows), dtype=bool)
            if out.shape != points.shape[:2]:
                raise ValueError(f"oracle returned shape {out.shape}, "
                                 f"expected {points.shape[:2]}")
            return out

        lo, hi, empty = support_rectangles(feet, yaw, self.margin)
        span = hi - lo + 2.0 * self.margin
        status = np.full(n_c, BasePlanStatus.EMPTY_RECTANGLE, dtype=np.int64)
        desired_out = np.full((n_c, 2), np.nan)
        target = np.full((n_c, 2), np.nan)
        n_checked = np.zeros(n_c, dtype=np.int64)
        n_feasible = np.zeros(n_c, dtype=np.int64)
        blocked_sample = np.zeros(n_c, dtype=np.int64)
        blocked_of = np.zeros(n_c, dtype=np.int64)
        blocked_dist = np.zeros(n_c)
        dest_rot = rotate_to_heading(dest, yaw)

        def dest_of(rows: np.ndarray) -> np.ndarray:
            return dest_rot if dest_rot.ndim == 1 else dest_rot[rows]

        live = np.flatnonzero(~empty)
        desired_rot = np.full((n_c, 2), np.nan)
        if len(live):
            if desired is None:
                desired_rot[live] = desired_base_position(dest_of(live), lo[live], hi[live]).x
                desired_out[live] = rotate_from_heading(desired_rot[live], yaw)
            else:
                desired_out[live] = np.asarray(desired, dtype=np.float64)[live]
                desired_rot[live] = rotate_to_heading(desired_out[live], yaw)

            # (1) straight path to the desired point
            samples, counts = straight_trajectory(current, desired_out[live],
                                                  self.trajectory_step)
            ok = oracle(feasible_batch, samples, live)
            done = ok.all(axis=1)
            if endpoint_batch is not None:
                done &= oracle(endpoint_batch, desired_out[live, None], live)[:, 0]
            status[live[done]] = BasePlanStatus.OK
            target[live[done]] = desired_out[live[done]]
            bad_start = ~done & ~ok[:, 0]
            status[live[bad_start]] = BasePlanStatus.START_INFEASIBLE
            live = live[~done & ~bad_start]

        if len(live):
            # (2) every admissible search candidate of the unresolved stances
            rows_now = live

            def admissible(cand_rot: np.ndarray) -> np.ndarray:
                assert endpoint_batch is not None
                return oracle(endpoint_batch, rotate_from_heading(cand_rot, yaw), rows_now)

            cand_rot, inside = _ordered_candidates(
                desired_rot[live], dest_of(live), lo[live], hi[live], self.offsets, self.rings,
                self.stay_in_rectangle, self.tie_break,
                None if endpoint_batch is None else admissible,
            )
            n_in = inside.sum(axis=1)
            m = max(int(n_in.max()), 1)
            cand = rotate_from_heading(cand_rot[:, :m], yaw)
            cand_ok = oracle(feasible_batch, cand, live) & inside[:, :m]
            n_checked[live] = n_in
            n_feasible[live] = cand_ok.sum(axis=1)
            none = n_feasible[live] == 0
            status[live[none]] = BasePlanStatus.NO_FEASIBLE_POSITION
            keep = ~none
            live, cand, cand_ok = live[keep], cand[keep], cand_ok[keep]
            status[live] = BasePlanStatus.TRAJECTORY_BLOCKED

            # (3) trajectories to the feasible candidates, in order, a chunk per call
            rank = np.cumsum(cand_ok, axis=1) - 1  # rank among the feasible ones, per row
            start = 0
            pending = np.ones(len(live), dtype=bool)
            while pending.any():
                rows = np.flatnonzero(pending & (n_feasible[live] > start))
                if len(rows) == 0:
                    break
                chunk = _TRAJECTORY_CHUNK
                # column of the feasible candidate with rank start + j, per row (or -1)
                sel = cand_ok[rows][:, :, None] & (
                    rank[rows][:, :, None] == (start + np.arange(chunk))[None, None, :]
                )
                has = sel.any(axis=1)  # (R, chunk)
                col = np.argmax(sel, axis=1)  # (R, chunk); 0 where missing (masked by has)
                ends = np.take_along_axis(cand[rows], col.reshape(len(rows), chunk, 1), axis=1)
                samples, counts = straight_trajectory(current, ends.reshape(-1, 2),
                                                      self.trajectory_step)
                k = samples.shape[1]
                ok = oracle(feasible_batch, samples.reshape(len(rows), chunk * k, 2),
                            live[rows])
                ok = ok.reshape(len(rows), chunk, k)
                whole = ok.all(axis=2) & has
                if start == 0:
                    first = ok[:, 0, :]
                    j = np.argmin(first, axis=1)
                    stance = live[rows]
                    blocked_sample[stance] = j
                    blocked_of[stance] = counts.reshape(len(rows), chunk)[:, 0] - 1
                    pts = samples.reshape(len(rows), chunk, k, 2)[np.arange(len(rows)), 0, j]
                    blocked_dist[stance] = np.linalg.norm(pts - current, axis=-1)
                found = whole.any(axis=1)
                pick = np.argmax(whole, axis=1)
                won = rows[found]
                stance = live[won]
                status[stance] = BasePlanStatus.OK
                target[stance] = ends[found, pick[found]]
                pending[won] = False
                start += chunk

        plan = BatchPlan(
            ok=status == BasePlanStatus.OK,
            desired=desired_out,
            target=target,
            status=status,
            current_base=current,
            trajectory_step=self.trajectory_step,
            margin=self.margin,
            search_radius=self.search_radius,
            span=span,
            n_checked=n_checked,
            n_feasible=n_feasible,
            blocked_sample=blocked_sample,
            blocked_of=blocked_of,
            blocked_dist=blocked_dist,
            oracle_calls=calls,
        )
        return plan
