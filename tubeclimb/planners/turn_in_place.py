"""Turning in place: the base rotates about its centre in small increments while the feet hold.

A turn is a sequence of feasible stances, checked with the same rules as a gait step:

- every pose of the rotation (each increment, ``increment`` rad apart) is a four-foot stance
  that passes the stance checker (IK within the joint limits, no collisions, keep-outs);
- when the next increment is not feasible, a foot is re-placed first, at the current yaw: the
  new hole is free (not plugged, on the plate, not under another foot), the landing stance
  passes the stance checker, so does every sample of the swing (:mod:`tubeclimb.env.swing`,
  as the gait environment and the plan validator sample it), and during the swing the base
  lies in the stable region of the three supporting feet
  (:func:`tubeclimb.env.support.support_halfplanes`: triangle shrunk by the stability
  threshold, within their bounding rectangle), as in the landing oracle's rule.

The base position does not move during a turn; only its yaw. Of the candidate holes for the
re-placed foot, the planner keeps the one that lets the rotation go farthest toward the target
(then the one nearest the foot's nominal position at the target yaw), so each re-placement
buys as many increments as it can. Everything is in the plate frame, mm and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.support import in_region, project_onto_region, support_halfplanes
from tubeclimb.env.swing import swing_clear
from tubeclimb.geometry import to_world
from tubeclimb.robot.legs import LEGS

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Default rotation increment, rad (2 deg: about 9 mm of toe travel at the reference foot).
DEFAULT_INCREMENT = math.radians(2.0)


@dataclass(frozen=True)
class Rotate:
    """Base rotation from ``yaws[0]`` to ``yaws[-1]`` (rad) about ``base`` (mm), feet fixed.

    ``yaws`` (K,) every checked pose, increments included; ``q`` (K, 4, 2) joint angles, rad.
    """

    base: FloatArray
    yaws: FloatArray
    q: FloatArray

    @property
    def angle(self) -> float:
        """Signed angle of this rotation, rad."""
        return float(self.yaws[-1] - self.yaws[0])


@dataclass(frozen=True)
class Shift:
    """Base translation at yaw ``yaw`` (rad) with the four feet holding, before a swing.

    ``samples`` (K, 2) mm: every checked base position, both ends included, at most
    ``trajectory_step`` apart (the base-motion rule of a gait step).
    """

    yaw: float
    samples: FloatArray

    @property
    def start(self) -> FloatArray:
        """The base before the shift, mm."""
        return self.samples[0]

    @property
    def end(self) -> FloatArray:
        """The base after the shift, mm."""
        return self.samples[-1]


@dataclass(frozen=True)
class FootMove:
    """Leg ``leg`` swings from hole ``from_ij`` to ``to_ij`` at base yaw ``yaw`` (rad).

    ``support_margin``: signed distance (mm) of the base inside the support triangle of the
    three other feet; ``q`` (4, 2) joint angles of the landing stance, rad.
    """

    leg: int
    from_ij: IntArray
    to_ij: IntArray
    yaw: float
    support_margin: float
    q: FloatArray


@dataclass(frozen=True)
class TurnPlan:
    """The result of :func:`plan_turn`: ``ok``, the events in order, the final stance.

    When ``ok`` is false, ``reason`` says why (and the events are the part that worked).
    """

    ok: bool
    reason: str
    base: FloatArray
    start_yaw: float
    yaw: float
    feet_ij: IntArray
    events: list[Rotate | Shift | FootMove] = field(default_factory=list)
    end_base: FloatArray | None = None  #: the base after the turn, mm

    @property
    def foot_moves(self) -> int:
        """Number of foot re-placements in the turn."""
        return sum(isinstance(e, FootMove) for e in self.events)

    def poses(self) -> list[tuple[FloatArray, float, IntArray]]:
        """Every checked four-foot stance in order: (base mm, yaw rad, feet ij (4, 2))."""
        feet = self.start_feet()
        base = np.asarray(self.base, float)
        out: list[tuple[FloatArray, float, IntArray]] = []
        for e in self.events:
            if isinstance(e, FootMove):
                feet = feet.copy()
                feet[e.leg] = e.to_ij
                out.append((base, e.yaw, feet))
            elif isinstance(e, Shift):
                out.extend((p, e.yaw, feet) for p in e.samples)
                base = e.end
            else:
                base = e.base
                out.extend((base, float(y), feet) for y in e.yaws)
        return out

    def swings(self) -> list[tuple[FloatArray, FootMove, IntArray]]:
        """Each foot move with the base (mm) it swings under and the feet ij before it."""
        feet = self.start_feet()
        base = np.asarray(self.base, float)
        out = []
        for e in self.events:
            if isinstance(e, FootMove):
                out.append((base, e, feet.copy()))
                feet = feet.copy()
                feet[e.leg] = e.to_ij
            elif isinstance(e, Shift):
                base = e.end
            else:
                base = e.base
        return out

    def start_feet(self) -> IntArray:
        feet = self.feet_ij.copy()
        for e in reversed(self.events):
            if isinstance(e, FootMove):
                feet[e.leg] = e.from_ij
        return feet


def support_margin(base: FloatArray, feet_xy: FloatArray) -> float:
    """Signed distance (mm) of ``base`` inside the triangle ``feet_xy`` (3, 2); < 0 outside."""
    tri = np.asarray(feet_xy, dtype=np.float64)
    e0, e1 = tri[1] - tri[0], tri[2] - tri[0]
    sign = 1.0 if e0[0] * e1[1] - e0[1] * e1[0] >= 0.0 else -1.0
    out = math.inf
    for a in range(3):
        p, q = tri[a], tri[(a + 1) % 3]
        ex, ey = q - p
        length = math.hypot(ex, ey)
        if length == 0.0:
            return -math.inf
        # Inward normal for a counter-clockwise triangle is (-ey, ex).
        d = sign * ((base[0] - p[0]) * -ey + (base[1] - p[1]) * ex) / length
        out = min(out, d)
    return float(out)


class TurnPlanner:
    """Plans turns in place for one robot on one plate (see the module docstring).

    ``checker``: the analytic stance checker (``check(base, yaw, feet) -> StanceReport``) with
    the plate's keep-outs; ``threshold`` the stability threshold (mm); ``rect_margin`` the base
    planner's rectangle margin (mm); ``increment`` the rotation step (rad); ``trajectory_step``
    the spacing (mm) of the checked samples of a base shift.
    """

    def __init__(
        self,
        plate: Any,
        robot: Any,
        checker: Any,
        *,
        threshold: float = 5.0,
        rect_margin: float = 0.0,
        increment: float = DEFAULT_INCREMENT,
        trajectory_step: float = 10.0,
        max_foot_moves: int = 40,
        slack_rad: float = 0.15,
        lead: float = math.radians(12.0),
    ) -> None:
        if not increment > 0.0:
            raise ValueError(f"increment must be > 0 rad, got {increment}")
        self.plate = plate
        self.robot = robot
        self.checker = checker
        self.threshold = float(threshold)
        self.rect_margin = float(rect_margin)
        self.increment = float(increment)
        self.trajectory_step = float(trajectory_step)
        #: Increments ahead at which a re-placed foot aims for its natural position.
        self.lead = max(1, round(float(lead) / self.increment))
        # The same checker with ``slack_rad`` more joint margin decides *when* to re-place a
        # foot: before a joint reaches its limit, while the base can still shift for the swing.
        # Every pose is still checked by ``checker`` itself.
        from tubeclimb.robot.stance import StanceChecker

        self.soft = StanceChecker(
            robot,
            plate.keepouts,
            margin_mm=checker.margin_mm,
            margin_rad=checker.margin_rad + float(slack_rad),
        )
        self.max_foot_moves = int(max_foot_moves)
        self.lattice = plate.lattice
        #: Per leg, the largest hip-to-toe distance (mm): the holes a leg can hold at all.
        self.reach = np.asarray(robot.link1, float) + np.asarray(robot.link2, float)

    # ----------------------------------------------------------------- checks
    def stance_ok(
        self, base: FloatArray, yaws: FloatArray, feet_xy: FloatArray
    ) -> tuple[NDArray[np.bool_], FloatArray, NDArray[np.int8]]:
        """The stance checker on the poses ``yaws`` (M,) with feet (4, 2): ok, q, codes."""
        yaws = np.atleast_1d(np.asarray(yaws, dtype=np.float64))
        rep = self.checker.check(np.broadcast_to(base, (len(yaws), 2)), yaws, feet_xy)
        return rep.ok, rep.q, rep.codes

    def swing_supported(self, base: FloatArray, yaw: float, feet_xy: FloatArray, leg: int) -> bool:
        """The landing oracle's support rule: the base in the stable region of the others."""
        support = np.delete(feet_xy, leg, axis=0)[None]
        normals, offsets = support_halfplanes(support, yaw, self.rect_margin, self.threshold)
        return bool(in_region(np.asarray(base, float)[None, None], normals, offsets)[0, 0])

    # ----------------------------------------------------------------- planning
    def plan(self, base: FloatArray, yaw: float, feet_ij: IntArray, target_yaw: float) -> TurnPlan:
        """Turn from ``yaw`` to ``target_yaw`` (rad; the shorter way) about ``base`` (mm)."""
        centre = np.asarray(base, dtype=np.float64).copy()
        here = centre.copy()
        feet = np.array(feet_ij, dtype=np.int64).reshape(4, 2)
        total = math.remainder(float(target_yaw) - float(yaw), 2.0 * math.pi)
        n = max(1, math.ceil(abs(total) / self.increment - 1e-9))
        # Every pose of the turn, start included: yaw + total * t for t = 0, 1/n, ..., 1.
        path = float(yaw) + total * np.arange(n + 1) / n
        events: list[Rotate | Shift | FootMove] = []

        def result(ok: bool, reason: str, at: int) -> TurnPlan:
            return TurnPlan(
                ok,
                reason,
                centre,
                float(yaw),
                float(path[at]),
                feet.copy(),
                events,
                end_base=here.copy(),
            )

        feet_xy = self.lattice.to_xy(feet)
        ok, q, codes = self.stance_ok(here, path[:1], feet_xy)
        if not ok[0]:
            return result(False, f"start stance infeasible ({_codes_text(codes[0])})", 0)
        i = 0  # index into path of the current pose
        moves = 0
        while i < n:
            ok, q, codes = self.stance_ok(here, path[i + 1 :], feet_xy)
            soft = self.soft.check(np.broadcast_to(here, (n - i, 2)), path[i + 1 :], feet_xy)
            run = _run(ok)
            soft_run = _run(soft.ok & ok)
            if soft_run > 0 or (run > 0 and moves >= self.max_foot_moves):
                run = soft_run or run
            elif run > 0 and not (events and isinstance(events[-1], FootMove)):
                # A joint nears its limit: re-place a foot now if one helps, else go on. At
                # most once per rotation: a re-placement that does not let the base turn on
                # would otherwise be followed by another (a foot shuttling between two holes).
                failing = [k for k in range(4) if soft.codes[0, k] != 0]
                found = self._replace_foot(centre, here, path, i, feet, failing, events, soft=True)
                if found is not None:
                    here = self._apply(found, events, feet, here)
                    feet_xy = self.lattice.to_xy(feet)
                    moves += 1
                    continue
                run = 1  # one increment, then look for a re-placement again
            if run > 0:
                q0 = self.stance_ok(here, path[i : i + 1], feet_xy)[1]
                events.append(
                    Rotate(here.copy(), path[i : i + run + 1].copy(), np.concatenate([q0, q[:run]]))
                )
                i += run
                continue
            if moves >= self.max_foot_moves:
                return result(False, f"more than {self.max_foot_moves} foot moves needed", i)
            failing = [k for k in range(4) if codes[0, k] != 0]
            found = self._replace_foot(centre, here, path, i, feet, failing, events)
            if found is None:
                names = ", ".join(LEGS[k] for k in failing)
                return result(
                    False,
                    (
                        f"at yaw {math.degrees(path[i]):.1f} deg no foot re-placement lets the "
                        f"base turn further ({_codes_text(codes[0])}; no free, landable and "
                        f"supported hole for {names} or another leg)"
                    ),
                    i,
                )
            here = self._apply(found, events, feet, here)
            feet_xy = self.lattice.to_xy(feet)
            moves += 1
        return result(True, f"turned {math.degrees(total):+.1f} deg with {moves} foot moves", n)

    @staticmethod
    def _apply(
        found: tuple[Shift | None, FootMove],
        events: list[Rotate | Shift | FootMove],
        feet: IntArray,
        here: FloatArray,
    ) -> FloatArray:
        """Append a (shift, foot move) pair to ``events``, update ``feet``; the new base."""
        shift, move = found
        if shift is not None:
            events.append(shift)
            here = shift.end.copy()
        events.append(move)
        feet[move.leg] = move.to_ij
        return here

    def shift_for_swing(
        self, centre: FloatArray, here: FloatArray, yaw: float, feet_xy: FloatArray, leg: int
    ) -> tuple[FloatArray, Shift | None] | None:
        """The base for swinging ``leg``: ``here`` if supported, else a checked shift toward
        the stable region's point nearest ``centre``; None when neither works."""
        if self.swing_supported(here, yaw, feet_xy, leg):
            return here, None
        support = np.delete(feet_xy, leg, axis=0)[None]
        normals, offsets = support_halfplanes(support, yaw, self.rect_margin, self.threshold)
        point, ok = project_onto_region(centre, normals, offsets)
        if not ok[0]:
            return None
        to = point[0]
        k = max(1, math.ceil(float(np.hypot(*(to - here))) / self.trajectory_step))
        samples = here + (to - here) * (np.arange(k + 1) / k)[:, None]
        rep = self.checker.check(samples, np.full(k + 1, yaw), feet_xy)
        if not rep.ok.all():
            return None
        return to, Shift(float(yaw), samples)

    @staticmethod
    def _left_since_rotation(events: list[Rotate | Shift | FootMove]) -> set[tuple[int, tuple]]:
        """(leg, hole) pairs of the feet moved since the last rotation, with the hole left."""
        out: set[tuple[int, tuple]] = set()
        for e in reversed(events):
            if isinstance(e, Rotate):
                break
            if isinstance(e, FootMove):
                out.add((e.leg, tuple(int(v) for v in e.from_ij)))
        return out

    def _replace_foot(
        self,
        centre: FloatArray,
        here: FloatArray,
        path: FloatArray,
        i: int,
        feet: IntArray,
        legs: list[int],
        events: list[Rotate | Shift | FootMove],
        soft: bool = False,
    ) -> tuple[Shift | None, FootMove] | None:
        """The best re-placement of one of ``legs`` at pose ``i`` (see the module docstring)."""
        yaw = float(path[i])
        feet_xy = self.lattice.to_xy(feet)
        ahead = path[i + 1 :]
        taken = {tuple(f) for f in feet.tolist()}
        # Holes a leg left since the base last turned: going back there undoes a move.
        left = self._left_since_rotation(events)
        best: tuple[tuple[float, float, float], Shift | None, FootMove] | None = None
        # Failing legs first; any other leg only when none of them can move.
        for group in (legs, [k for k in range(4) if k not in legs]):
            for leg in group:
                got = self.shift_for_swing(centre, here, yaw, feet_xy, leg)
                if got is None:
                    continue
                swing_base, shift = got
                # Where the leg would stand naturally half-way through its next run.
                lead = float(path[min(i + self.lead, len(path) - 1)])
                target_nominal = to_world(self.robot.nominal_feet[leg], swing_base, lead)
                hip = to_world(self.robot.hips[leg], swing_base, yaw)
                holes = self.plate.holes_within(hip, self.reach[leg], free_only=True)
                holes = np.asarray(holes, dtype=np.int64).reshape(-1, 2)
                holes = holes[
                    [tuple(h) not in taken and (leg, tuple(h)) not in left for h in holes.tolist()]
                ]
                if len(holes) == 0:
                    continue
                # Every candidate hole at once (nearest first, as holes_within orders them):
                # the landing stance, then the poses ahead with the re-placed foot.
                trials = np.repeat(feet_xy[None], len(holes), axis=0)
                trials[:, leg] = self.lattice.to_xy(holes)
                land = self.checker.check(
                    np.broadcast_to(swing_base, (len(holes), 2)), np.full(len(holes), yaw), trials
                )
                good = np.flatnonzero(land.ok)
                # The swing itself, sampled as the plan validator samples it, clears the
                # keep-outs (the gait environment's own swing rule).
                if len(good):
                    ends = trials[good, leg]
                    clear = swing_clear(
                        self.checker, self.robot, swing_base, yaw, feet_xy, leg, ends
                    )
                    good = good[clear]
                if len(good) == 0:
                    continue
                m = len(ahead)
                bases = np.broadcast_to(swing_base, (len(good) * m, 2))
                yaws = np.tile(ahead, len(good))
                feet_ahead = np.repeat(trials[good], m, axis=0)
                # The leg's own room ahead (with the slack), capped: beyond the cap, the hole
                # nearest the natural foot position is the better one.
                own_checker = self.soft if soft else self.checker
                own = own_checker.legs_ok(bases, yaws, feet_ahead, (leg,)).reshape(len(good), m)
                gain = self.checker.check(bases, yaws, feet_ahead).ok.reshape(len(good), m)
                own_runs = np.minimum(_runs(own), 2 * self.lead)
                gains = _runs(gain)
                margin = support_margin(swing_base, np.delete(feet_xy, leg, axis=0))
                for n, h in enumerate(good.tolist()):
                    if own_runs[n] == 0:
                        continue
                    dist = float(np.hypot(*(trials[h, leg] - target_nominal)))
                    turns_on = float(gains[n] > 0)
                    # When the base cannot turn at all (``soft`` false), a re-placement that
                    # lets it turn on beats one that only gives its own leg room.
                    score = (
                        (float(own_runs[n]), turns_on, -dist)
                        if soft
                        else (turns_on, float(own_runs[n]), -dist)
                    )
                    if best is None or score > best[0]:
                        move = FootMove(
                            leg, feet[leg].copy(), holes[h].copy(), yaw, margin, land.q[h]
                        )
                        best = (score, shift, move)
            # The failing legs' best, unless it leaves the base stuck: then the other legs too.
            if best is not None and (soft or best[0][0] > 0):
                return best[1], best[2]
        return None if best is None else (best[1], best[2])


def _run(ok: NDArray[np.bool_]) -> int:
    """Length of the leading run of True in ``ok``."""
    return int(np.argmin(ok)) if not ok.all() else len(ok)


def _runs(ok: NDArray[np.bool_]) -> NDArray[np.int64]:
    """:func:`_run` of each row of ``ok`` (N, M)."""
    return np.where(ok.all(axis=1), ok.shape[1], np.argmin(ok, axis=1)).astype(np.int64)


def _codes_text(codes: NDArray[np.int8]) -> str:
    from tubeclimb.robot.stance import Failure

    bad = [f"{LEGS[k]} {Failure(int(c)).name.lower()}" for k, c in enumerate(codes) if c != 0]
    return ", ".join(bad) if bad else "ok"


def plan_turn(
    world_or_plate: Any,
    base: FloatArray,
    yaw: float,
    feet_ij: IntArray,
    target_yaw: float,
    **options: Any,
) -> TurnPlan:
    """Plan a turn in place from a :class:`~tubeclimb.env.world.World` (its plate, robot,
    checker, stability threshold and base-planner margin), or from ``(plate, robot=...,
    checker=...)`` given in ``options``. See :class:`TurnPlanner`."""
    if hasattr(world_or_plate, "oracle"):
        w = world_or_plate
        options.setdefault("threshold", w.task.stability_threshold_mm)
        options.setdefault("rect_margin", float(getattr(w.planner, "margin", 0.0)))
        options.setdefault("trajectory_step", float(w.planner.trajectory_step))
        planner = TurnPlanner(w.plate, w.robot, w.checker, **options)
    else:
        robot = options.pop("robot")
        checker = options.pop("checker")
        planner = TurnPlanner(world_or_plate, robot, checker, **options)
    return planner.plan(base, yaw, feet_ij, target_yaw)
