"""Landability of the swing leg's N foot-points: the mask, the reason for every rejection, and
the base motion each landable action will execute.

A foot-point ``a`` of swing leg ``k`` (target hole ``feet[k] + offsets[a]``) is landable when,
checked in this order (the first failing test is its :class:`Reason`):

1. the offset is in leg k's workspace (``Workspace.leg_valid``, prior knowledge);
2. the hole exists, is not plugged, its centre is not in a keep-out zone;
3. no foot is in it (the swing foot's own hole counts: a move must move);
4. the landing stance (base unchanged) passes the stance checker;
4b. the swing passes it too: the :data:`~tubeclimb.env.swing.SWING_SAMPLES` joint-space
   samples strictly inside the swing, each as a whole stance with the other three feet held,
   the samples the plan validator checks in PyBullet (:mod:`tubeclimb.env.swing`; reason
   SWING_COLLIDES). Only a keep-out zone within the swing leg's reach can make it fail;
5. the stable region (bounding rectangle of the next support feet, intersected with the next
   support triangle shrunk by the stability threshold and with a square around the centre of
   the four feet) is not empty (:mod:`.support`);
6. a base motion exists: a target in that region near the desired point, reached by a straight
   trajectory on which every sample is feasible (:func:`plan_landing_motions`, by the
   base motion planner).

Tests 1-3 are array lookups; only their survivors are checked geometrically, all candidates in
one vectorised call per stage. The base planner's destination is the goal when it is near, else
a point far away in the goal's direction rounded to one of ``direction_bins`` headings (see
:meth:`LandingOracle.destination`). Geometric results then depend only on the stance *relative*
to the lattice (translation invariance) and a small destination key, so whole tables are
memoised by that relative state: the swing leg, the feet in lattice coordinates relative to the
swing foot, the base relative to it (rounded to 1 nm) and the destination key. The memo holds
the geometric verdict of every move that is possible relative to the feet, so it serves every
plate; the plate's own tests (2) are applied on top at each step. Desired points are snapped to
a lattice-commensurate grid (pitch / ``subdivisions``) so that relative states repeat. Near
keep-out zones (not translation invariant) the memo is bypassed; that radius covers the swing
test's, so the memo never holds a table that the swing test has changed (checked when the
oracle is built). With or without the memo the tables are the same (up to float rounding of
the stored relative targets, ~1e-13 mm).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.plate_codes import PlateCodes
from tubeclimb.env.reasons import Reason
from tubeclimb.env.support import (
    in_region,
    project_onto_region,
    snap_inside,
    support_halfplanes,
)
from tubeclimb.env.swing import SWING_SAMPLES, swing_clear, swing_radius
from tubeclimb.planners.base_motion import BatchPlan
from tubeclimb.protocols import CheckerLike, LatticeLike, PlannerLike, PlateLike

__all__ = [
    "LandingOracle",
    "LandingTable",
    "PlateCodes",
    "Reason",
    "StanceFeasibility",
    "memo_entry",
    "plan_landing_motions",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Key rounding of relative positions, 1/mm (1 nm): far below any geometric tolerance.
KEY_SCALE = 1e6
#: Shift (in key units) before that rounding. Grid positions of the triangular lattice are
#: multiples of pitch / 32 = 777812.5 nm: exactly halfway between two keys, where a last-bit
#: difference in a position would split one relative state into two keys. A quarter unit
#: moves every grid position a quarter unit away from a rounding boundary.
KEY_SHIFT = 0.25
#: Distance (mm) of the far destination that stands for a distant goal's direction.
FAR = 10_000.0
#: ``legs_ok(points (U, M, 2), stance (U,)) -> (U, M)``: every leg feasible with the base there.
LegsOkFn = Callable[[FloatArray, IntArray], NDArray[np.bool_]]


def plan_landing_motions(
    planner: PlannerLike,
    current: FloatArray,
    yaw: float,
    support_feet: FloatArray,
    desired: FloatArray,
    normals: FloatArray,
    offsets: FloatArray,
    legs_ok: LegsOkFn,
) -> BatchPlan:
    """Base motions of C candidate landings (stage 6), by the base motion planner.

    Each candidate has its own desired point ``desired`` (C, 2) inside its own stable region
    ``normals . x <= offsets`` ((C, 7, 2), (C, 7)), and stability is a property of the *end*
    of the motion (the next leg lifts there), not of its samples: the current base, where every
    trajectory starts, generally lies outside the next support triangle. During the motion all
    four toes hold, so a sample only needs every leg feasible (``legs_ok``); its static
    stability is implied, because the four-foot support polygon is convex, contains both ends
    with margin >= threshold, and the distance to the boundary of a convex set is concave along
    a segment. So the region is the planner's end-point test, ``legs_ok`` its oracle. The
    planner must order ties by grid (``tie_break="grid"``): then the outcome depends on the
    stance relative to the lattice alone and can be memoised.
    """

    def stable(points: FloatArray, stance: IntArray) -> NDArray[np.bool_]:
        return in_region(points, normals[stance], offsets[stance])

    return planner.plan_batch(
        current, yaw, support_feet, desired, legs_ok, desired=desired, endpoint_batch=stable
    )


class LandingTable:
    """Landability of every action of one state (all arrays have N rows; mm, lattice ij).

    Read-only by convention. A plain class with slots, not a frozen dataclass: the environment
    makes one per step, and the frozen ``__init__`` alone cost more than a memo hit's lookup.
    ``targets_ij`` (the target hole of every action) is derived when first asked for: the
    environment itself only needs the chosen action's.
    """

    __slots__ = (
        "swing",
        "mask",
        "reasons",
        "desired",
        "base_target",
        "n_landable",
        "_origin",
        "_offsets",
        "_targets",
    )

    def __init__(
        self,
        swing: int,
        mask: NDArray[np.bool_],
        reasons: NDArray[np.int8],
        origin_ij: IntArray,
        offsets: IntArray,
        desired: FloatArray,
        base_target: FloatArray,
        n_landable: int | None = None,
    ) -> None:
        self.swing = swing
        self.mask = mask
        #: the number of landable actions (0: the swing leg is stuck)
        self.n_landable = int(mask.sum()) if n_landable is None else n_landable
        self.reasons = reasons
        #: desired base position after landing (NaN where not computed)
        self.desired = desired
        #: base position after the motion (NaN where not landable)
        self.base_target = base_target
        self._origin = origin_ij
        self._offsets = offsets
        self._targets: IntArray | None = None

    @property
    def targets_ij(self) -> IntArray:
        """Target hole (N, 2) of every action: the swing foot's hole plus the offsets."""
        if self._targets is None:
            self._targets = self._origin + self._offsets
        return self._targets

    def target_ij(self, action: int) -> IntArray:
        """Target hole (2,) of one action."""
        return self._origin + self._offsets[action]

    def action_mask(self) -> NDArray[np.bool_]:
        """A copy of the mask (callers may keep it)."""
        return self.mask.copy()


class StanceFeasibility:
    """The geometric oracle behind the mask, over the analytic :class:`StanceChecker`.

    ``landing(base (2,), yaw, feet (S, 4, 2)) -> ok (S,)`` and
    ``legs_ok(points (U, M, 2), feet (U, 4, 2)) -> (U, M)``: the whole stance is feasible with
    the base at each point; ``swing(base (2,), feet (4, 2), leg, ends (C, 2)) -> ok (C,)``:
    every sample inside each swing feasible (:func:`tubeclimb.env.swing.swing_clear`). A
    faster backend with the same interface can replace it. ``robot`` (for the swing's joint
    angles) defaults to the checker's own.
    """

    def __init__(self, checker: CheckerLike, yaw: float, robot: Any = None) -> None:
        self.checker = checker
        self.yaw = float(yaw)
        self.robot = robot if robot is not None else getattr(checker, "robot", None)

    @property
    def swing_radius(self) -> float:
        """Base distance (mm) to every keep-out zone beyond which :meth:`swing` passes all."""
        return swing_radius(self.robot, float(getattr(self.checker, "margin_mm", 0.0)))

    def swing(
        self, base: FloatArray, feet: FloatArray, leg: int, ends: FloatArray
    ) -> NDArray[np.bool_]:
        """(C,) bool: the swings of ``leg`` from ``feet[leg]`` to ``ends`` (C, 2) are clear."""
        if self.robot is None:
            raise ValueError("the swing test needs the robot: pass robot= (or a StanceChecker)")
        return swing_clear(self.checker, self.robot, base, self.yaw, feet, leg, ends, SWING_SAMPLES)

    def landing(self, base: FloatArray, feet: FloatArray) -> NDArray[np.bool_]:
        """Feasibility of S landing stances at one base position."""
        s = feet.shape[0]
        return self.checker.check(np.broadcast_to(base, (s, 2)), self.yaw, feet).ok

    def legs_ok(self, points: FloatArray, feet: FloatArray) -> NDArray[np.bool_]:
        """Feasibility (U, M) of U stances (feet (U, 4, 2)) at M base positions each."""
        u, m = points.shape[:2]
        rep = self.checker.check(points.reshape(u * m, 2), self.yaw, np.repeat(feet, m, axis=0))
        return rep.ok.reshape(u, m)


def memo_entry(
    rel: NDArray[np.int8], target: FloatArray, ref: FloatArray
) -> tuple[IntArray, FloatArray]:
    """The memo's arrays of a relative table: landable actions (``rel == 0``) and their targets
    relative to the swing foot ``ref`` (mm)."""
    landable = np.flatnonzero(rel == 0)
    return landable, target[landable] - ref


class LandingOracle:
    """Computes :class:`LandingTable` for the states of one task (robot, lattice, yaw, threshold).

    ``planner`` supplies the search grid and trajectory spacing (a
    :class:`~tubeclimb.planners.base_motion.BaseMotionPlanner`); ``feasibility`` is the
    geometric backend; ``keepouts`` the plate's zones (the memo is bypassed within
    ``keepout_radius`` mm of them).

    This class is the numpy route, the reference: every stage in vectorised numpy.
    :class:`tubeclimb.env.compiled.oracle.CompiledLandingOracle` is the compiled route (the same
    tables); :func:`tubeclimb.env.world.build_world` chooses one of the two, once per task.
    """

    #: Builds a memo entry's arrays from a relative table (:func:`memo_entry`).
    make_memo_entry = staticmethod(memo_entry)

    def __init__(
        self,
        *,
        offsets: IntArray,
        leg_valid: NDArray[np.bool_],
        lattice: LatticeLike,
        yaw: float,
        threshold: float,
        planner: PlannerLike,
        feasibility: StanceFeasibility,
        keepouts: Any = None,
        keepout_radius: float = np.inf,
        use_memo: bool = True,
        subdivisions: int = 16,
        max_offset: float | None = None,
        nominal_offset: FloatArray | None = None,
        near_goal: float = 110.0,
        direction_bins: int = 64,
        max_memo: int = 150_000,
    ) -> None:
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.leg_valid = np.asarray(leg_valid, dtype=bool)
        self.lattice = lattice
        self.basis = np.column_stack([lattice.a1, lattice.a2]).astype(np.float64)
        self.offsets_xy = lattice.to_xy(self.offsets)
        self.yaw = float(yaw)
        self.threshold = float(threshold)
        self.planner = planner
        self.feasibility = feasibility
        self.keepouts = keepouts
        self.keepout_radius = float(keepout_radius)
        self.use_memo = use_memo
        self.subdivisions = int(subdivisions)
        self.max_offset = max_offset
        #: Mean nominal foot in the plate frame (zero for a symmetric robot): feet centre - base.
        self.nominal_offset = np.zeros(2) if nominal_offset is None else nominal_offset
        self.rect_margin = float(getattr(planner, "margin", 0.0))
        self.zero_offset = np.all(self.offsets == 0, axis=1)
        self.near_goal = float(near_goal)
        self.direction_bins = int(direction_bins)
        self.max_memo = int(max_memo)
        self._inv_basis = np.linalg.inv(self.basis)
        self._codes: dict[int, tuple[PlateLike, PlateCodes]] = {}
        #: state key -> (plate-independent reasons (N,) int8, landable actions, their targets
        #: relative to the swing foot (K, 2) mm): ~N + 24 K bytes, ready for the hit path
        self.memo: dict[tuple, tuple[NDArray[np.int8], IntArray, FloatArray]] = {}
        self.hits = 0
        self.misses = 0
        ko = keepouts
        has_zones = ko is not None and not getattr(ko, "empty", len(ko) == 0)
        reach = float(getattr(feasibility, "swing_radius", 0.0))
        if use_memo and has_zones and reach > self.keepout_radius:
            # The memo holds plate-independent verdicts: it must never see a state whose
            # swing test a zone can decide.
            raise ValueError(
                f"keepout_radius {self.keepout_radius:g} mm is below the swing test's reach "
                f"{reach:g} mm: the memo would keep tables that depend on a keep-out zone"
            )

    @property
    def n_actions(self) -> int:
        """N, the size of the action set."""
        return self.offsets.shape[0]

    def plate_codes(self, plate: PlateLike) -> PlateCodes:
        """The reason-code grid of ``plate`` (kept for the last few plates seen)."""
        got = self._codes.get(id(plate))
        if got is None or got[0] is not plate:
            if len(self._codes) > 64:
                self._codes.clear()
            pad = int(np.abs(self.offsets).max()) + 1
            got = (plate, PlateCodes(plate, pad))
            self._codes[id(plate)] = got
        return got[1]

    def _memo_allowed(self, base: FloatArray) -> bool:
        if not self.use_memo:
            return False
        ko = self.keepouts
        if ko is None or getattr(ko, "empty", len(ko) == 0):
            return True
        return bool(ko.distance(base) > self.keepout_radius)

    def destination(
        self, base: FloatArray, goal: FloatArray, ref_ij: IntArray
    ) -> tuple[FloatArray, tuple]:
        """The motion destination of the base planner, and its key relative to ``ref_ij``.

        A goal farther than ``near_goal`` mm is seen through its direction, rounded to one of
        ``direction_bins`` headings: the destination is a point ``FAR`` mm away that way (the
        desired point is then the stable region's extreme point toward the goal). A nearer goal
        is the destination itself, snapped to the refined lattice grid. Either way the
        destination is fixed by the relative state and a small integer key, which is what lets
        whole landing tables be memoised.
        """
        (bx, by), (gx, gy) = base.tolist(), goal.tolist()  # floats: numpy scalars are slow
        dx, dy = gx - bx, gy - by
        if dx * dx + dy * dy > self.near_goal**2:
            step = 2.0 * math.pi / self.direction_bins
            q = round(math.atan2(dy, dx) / step) % self.direction_bins
            ang = q * step
            dest = np.array([bx + FAR * math.cos(ang), by + FAR * math.sin(ang)])
            return dest, (0, q)
        grid = np.rint(goal @ self._inv_basis.T * self.subdivisions).astype(np.int64)
        dest = (grid / self.subdivisions) @ self.basis.T
        rel = grid - ref_ij * self.subdivisions
        return dest, (1, int(rel[0]), int(rel[1]))

    def evaluate(
        self,
        plate: PlateLike,
        base: FloatArray,
        feet_ij: IntArray,
        swing: int,
        goal: FloatArray,
        feet_xy: FloatArray | None = None,
    ) -> LandingTable:
        """The landing table of the state (base mm, feet ij, swing leg) toward ``goal`` (mm).

        ``feet_xy``: the feet's hole centres (``lattice.to_xy(feet_ij)``), when the caller
        keeps them (the environment does), to save converting them again.
        """
        cand = feet_ij[swing] + self.offsets
        plate_codes = self.plate_codes(plate).lookup(cand)
        dest, ref, use_memo, key, entry = self._lookup(base, feet_ij, swing, goal)
        if entry is None:
            self.misses += 1
            reasons, target, desired = self._relative_table(
                base, feet_ij, swing, dest, None if use_memo else plate_codes == Reason.LANDABLE
            )
            if use_memo:
                assert key is not None  # set above whenever use_memo
                self._store(key, reasons.copy(), target, ref)  # ``reasons`` changes below
        else:
            self.hits += 1
            rel_reasons, landable, rel_target = entry
            reasons = rel_reasons.copy()
            target = np.full((self.n_actions, 2), np.nan)
            target[landable] = rel_target + ref
            desired = np.full((self.n_actions, 2), np.nan)
        # The plate's tests come after the workspace in the reason order, before the rest.
        blocked = (plate_codes != Reason.LANDABLE) & (reasons != Reason.OUT_OF_WORKSPACE)
        reasons[blocked] = plate_codes[blocked]
        mask = reasons == Reason.LANDABLE
        target[~mask] = np.nan
        return LandingTable(
            swing, mask, reasons, feet_ij[swing].copy(), self.offsets, desired, target
        )

    @staticmethod
    def memo_key(
        base: FloatArray, ref: FloatArray, feet_ij: IntArray, swing: int, dest_key: tuple
    ) -> tuple[int, ...]:
        """The relative state as 14 integers: the swing leg, the feet relative to the swing
        foot (8), the base relative to it (2, in units of 1 / ``KEY_SCALE`` mm) and the
        destination key padded to 3 (the layout
        :func:`tubeclimb.env.compiled.memo_key.memo_key_nb` returns)."""
        (bx, by), (rx, ry) = base.tolist(), ref.tolist()  # floats: numpy scalars are slow
        rel_base = (
            round((bx - rx) * KEY_SCALE + KEY_SHIFT),
            round((by - ry) * KEY_SCALE + KEY_SHIFT),
        )
        rel_feet = (feet_ij - feet_ij[swing]).ravel().tolist()
        return (swing, *rel_feet, *rel_base, *dest_key, *(0,) * (3 - len(dest_key)))

    def _store(
        self, key: tuple, rel: NDArray[np.int8], target: FloatArray, ref: FloatArray
    ) -> None:
        """Memoise a relative table: its reasons, landable actions and their relative targets
        (made by :attr:`make_memo_entry`, which the compiled route replaces by its twin)."""
        if len(self.memo) >= self.max_memo:
            self.memo.clear()
        self.memo[key] = (rel, *self.make_memo_entry(rel, target, ref))

    def _lookup(
        self, base: FloatArray, feet_ij: IntArray, swing: int, goal: FloatArray
    ) -> tuple[FloatArray, FloatArray, bool, tuple | None, tuple | None]:
        """Destination, swing foot (mm), whether the memo applies, its key and entry (or None),
        from :meth:`destination` and :meth:`memo_key`."""
        use_memo = self._memo_allowed(base)
        ref_ij = feet_ij[swing]
        dest, dest_key = self.destination(base, goal, ref_ij)
        ref = self.basis @ ref_ij
        key = entry = None
        if use_memo:
            key = self.memo_key(base, ref, feet_ij, swing, dest_key)
            entry = self.memo.get(key)
        return dest, ref, use_memo, key, entry

    def _relative_table(
        self,
        base: FloatArray,
        feet_ij: IntArray,
        swing: int,
        dest: FloatArray,
        free: NDArray[np.bool_] | None,
    ) -> tuple[NDArray[np.int8], FloatArray, FloatArray]:
        """Reasons, base targets and desired points of every move, the plate's tests aside.

        With ``free`` given (no memo) moves into blocked holes are skipped, not computed.
        """
        n = self.n_actions
        cand = feet_ij[swing] + self.offsets
        others = np.delete(feet_ij, swing, axis=0)
        occupied = self.zero_offset | np.any(
            np.all(cand[:, None, :] == others[None], axis=-1), axis=1
        )
        reasons = np.zeros(n, dtype=np.int8)
        reasons[occupied] = Reason.OCCUPIED
        reasons[~self.leg_valid[swing]] = Reason.OUT_OF_WORKSPACE
        target = np.full((n, 2), np.nan)
        desired = np.full((n, 2), np.nan)
        todo = reasons == Reason.LANDABLE
        if free is not None:
            todo &= free
        idx = np.flatnonzero(todo)
        if len(idx):
            self.landing_geometry(
                base, self.lattice.to_xy(feet_ij), swing, dest, idx, reasons, desired, target
            )
        return reasons, target, desired

    # ------------------------------------------------------------------ geometric stages
    def landing_geometry(
        self,
        base: FloatArray,
        feet_xy: FloatArray,
        swing: int,
        dest: FloatArray,
        idx: IntArray,
        reasons: NDArray[np.int8],
        desired: FloatArray,
        target: FloatArray,
    ) -> None:
        """Stages 4-6 of candidates ``idx`` by numpy (the reference, and the compiled route's
        fallback near keep-outs): ``reasons``, ``desired`` and ``target`` (N, ...) filled in."""
        feet_new = np.repeat(feet_xy[None], len(idx), axis=0)
        feet_new[:, swing] = feet_xy[swing] + self.offsets_xy[idx]
        land = self.feasibility.landing(base, feet_new)
        reasons[idx[~land]] = Reason.LANDING_INFEASIBLE
        idx, feet_new = idx[land], feet_new[land]
        if len(idx) == 0:
            return
        clear = self.feasibility.swing(base, feet_xy, swing, feet_new[:, swing])
        reasons[idx[~clear]] = Reason.SWING_COLLIDES
        idx, feet_new = idx[clear], feet_new[clear]
        if len(idx) == 0:
            return

        nxt = (swing + 1) % 4
        support_legs = [leg for leg in range(4) if leg != nxt]
        centre = None
        if self.max_offset is not None:
            centre = feet_new.mean(axis=1) - self.nominal_offset
        normals, offs = support_halfplanes(
            feet_new[:, support_legs],
            self.yaw,
            self.rect_margin,
            self.threshold,
            centre,
            np.inf if self.max_offset is None else self.max_offset,
        )
        des, region_ok = project_onto_region(dest, normals, offs)
        reasons[idx[~region_ok]] = Reason.NO_STABLE_REGION
        idx, feet_new, des = idx[region_ok], feet_new[region_ok], des[region_ok]
        normals, offs = normals[region_ok], offs[region_ok]
        if len(idx) == 0:
            return
        des = snap_inside(des, normals, offs, self.basis, self.subdivisions)
        desired[idx] = des

        def legs_ok(points: FloatArray, stance: IntArray) -> NDArray[np.bool_]:
            return self.feasibility.legs_ok(points, feet_new[stance])

        plan = plan_landing_motions(
            self.planner, base, self.yaw, feet_new[:, support_legs], des, normals, offs, legs_ok
        )
        reasons[idx[~plan.ok]] = Reason.NO_BASE_MOTION
        target[idx[plan.ok]] = plan.target[plan.ok]
