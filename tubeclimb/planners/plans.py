"""What a base motion plan is: its status, the plan of one stance and of a batch, the
sentence it carries, and the straight trajectory it executes (mm, plate frame).

Kept apart from :mod:`tubeclimb.planners.base_motion` (the planner's rule) so that a result
can be read, and its trajectory rebuilt, without the search that made it.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from tubeclimb.planners.kkt import KKT_TOL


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


def plan_reason(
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
        return plan_reason(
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
