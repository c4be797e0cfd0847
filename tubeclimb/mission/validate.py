"""Replay a plan in PyBullet and report its first violation (event index and reason).

The replay trusts nothing the plan says about feasibility: it rebuilds the plate from the
plan's plate config and loads the robot it names (refusing either if its hash differs), then
walks the events in order. At the start keyframe and after every event, and at every sample in
between, it checks:

- continuity: each event starts where the previous one ended (pose and held holes), base
  samples at most ``settings.max_base_step_mm`` apart and rotation poses at most
  ``settings.max_yaw_step_rad`` apart ("base jump" otherwise), feet held during base motion,
  the base still during a swing;
- holes: every foot in a hole of the plate that is not plugged and not in a keep-out zone, no
  two feet in one hole;
- support: during every swing the base centre lies inside the triangle of the three holding
  feet by at least ``settings.stability_threshold_mm``;
- the recorded keyframe joints: inside the joint limits, and their forward kinematics reaches
  the recorded hole;
- PyBullet (:class:`~tubeclimb.robot.pybullet_check.PyBulletStanceChecker`, the project's
  reference checker, not the analytic fast path): numerical IK and joint limits of every leg,
  leg-leg, leg-body and keep-out collisions, at every keyframe, every base sample and
  ``settings.swing_samples`` joint-space samples of every swing (the swing leg interpolated
  linearly between its keyframe joints, the others held).

Event indices count from 0; the start keyframe is reported as event -1.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.base import ConfigError, validate
from tubeclimb.config.plate import PlateConfig
from tubeclimb.geometry import to_world, triangle_margin
from tubeclimb.mission.builder import keyframe_ij, keyframe_joints, repo_path
from tubeclimb.mission.hashes import plate_config_hash, plugging_hash, robot_hash
from tubeclimb.mission.schema import (
    BaseRotation,
    BaseTranslation,
    FootSwing,
    Keyframe,
    Plan,
    Pose,
    Summary,
)
from tubeclimb.plate.build import build_plate
from tubeclimb.plate.plate import TubePlate
from tubeclimb.robot.kinematics import leg_fk
from tubeclimb.robot.legs import LEG_INDEX, LEGS
from tubeclimb.robot.model import Robot, load_robot

FloatArray = NDArray[np.float64]

#: Position and angle tolerances of the continuity checks (rounding of JSON floats only).
POS_TOL_MM = 1e-6
YAW_TOL_RAD = 1e-9
#: Recorded hole centres and the forward kinematics of recorded joints, mm.
HOLE_TOL_MM = 1e-3
FK_TOL_MM = 0.05
#: Support-margin slack, mm: the planners put the base exactly on the threshold (float rounding).
MARGIN_TOL_MM = 1e-6
#: Joint-limit slack, rad (absorbs float rounding only).
LIMIT_TOL_RAD = 1e-9


class Violation(Exception):
    """The first thing wrong with a plan: where (event index, -1 = start) and why."""

    def __init__(self, event: int, reason: str) -> None:
        super().__init__(f"event {event}: {reason}")
        self.event = event
        self.reason = reason


@dataclass
class ValidationResult:
    """Outcome of :func:`validate_plan`; ``violation`` is None for a clean plan."""

    violation: Violation | None
    summary: Summary
    keyframes: int = 0  #: keyframes checked
    stances: int = 0  #: PyBullet stance checks (keyframes and samples)
    seconds: float = 0.0
    events: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.violation is None


def resolve_world(plan: Plan, source: str) -> tuple[TubePlate, Robot]:
    """The plate and robot a plan names; a hash mismatch raises a one-line ConfigError."""
    config = validate(PlateConfig, plan.plate.config, f"{source}: plate.config")
    if plate_config_hash(config) != plan.plate.config_hash:
        raise ConfigError(
            f"{source}: plate.config_hash: does not match the plate config in the "
            "plan (edited after planning?)"
        )
    plate = build_plate(config, repo_path(plan.plate.base_dir), source=f"{source}: plate.config")
    if plugging_hash(plate) != plan.plate.plugging_hash:
        raise ConfigError(
            f"{source}: plate.plugging_hash: the plugged holes of plate "
            f"{config.name!r} are not those the plan was made with"
        )
    robot = load_robot(repo_path(plan.robot.path))
    if robot_hash(robot) != plan.robot.config_hash:
        raise ConfigError(
            f"{source}: robot.config_hash: robot {plan.robot.path} is not the one "
            "the plan was made for"
        )
    return plate, robot


def _fmt_pose(p: Pose) -> str:
    return f"({p.x:.2f}, {p.y:.2f}) mm, yaw {p.yaw:.4f} rad"


def _same_pose(a: Pose, b: Pose) -> bool:
    return math.hypot(a.x - b.x, a.y - b.y) <= POS_TOL_MM and abs(a.yaw - b.yaw) <= YAW_TOL_RAD


class PlanReplay:
    """Walks one plan through the checks; raises :class:`Violation` at the first failure."""

    def __init__(self, plan: Plan, plate: TubePlate, robot: Robot) -> None:
        from tubeclimb.robot.pybullet_check import PyBulletStanceChecker

        self.plan, self.plate, self.robot = plan, plate, robot
        self.settings = plan.settings
        self.pb = PyBulletStanceChecker(robot, plate.keepouts)
        self.keyframes = 0
        self.stances = 0

    def close(self) -> None:
        self.pb.close()

    # ------------------------------------------------------------------ checks
    def _pybullet(self, event: int, pose: Pose, feet_xy: FloatArray, where: str) -> None:
        self.stances += 1
        res = self.pb.check((pose.x, pose.y), pose.yaw, feet_xy)
        if not res.feasible:
            raise Violation(event, f"{where}{res.leg}: {res.reason} (PyBullet)")

    def _holes(self, event: int, kf: Keyframe) -> NDArray[np.int64]:
        ij = keyframe_ij(self.plate, kf)
        xy = self.plate.lattice.to_xy(ij)
        for k, name in enumerate(LEGS):
            hole = getattr(kf.feet, name)
            problem = self.plate.foothold_problem(ij[k])
            if problem is not None:
                raise Violation(event, f"foot {name}: {problem}")
            if math.hypot(hole.x - xy[k, 0], hole.y - xy[k, 1]) > HOLE_TOL_MM:
                raise Violation(
                    event,
                    f"foot {name}: hole (row {hole.row}, column "
                    f"{hole.column}) is at ({xy[k, 0]:.2f}, {xy[k, 1]:.2f}) mm, "
                    f"not at the recorded ({hole.x:.2f}, {hole.y:.2f})",
                )
        for a in range(4):
            for b in range(a + 1, 4):
                if np.array_equal(ij[a], ij[b]):
                    hole = getattr(kf.feet, LEGS[a])
                    raise Violation(
                        event,
                        f"two feet in one hole: {LEGS[a]} and {LEGS[b]} both "
                        f"in (row {hole.row}, column {hole.column})",
                    )
        return ij

    def _joints(self, event: int, kf: Keyframe, feet_xy: FloatArray) -> None:
        q = keyframe_joints(kf)
        rb = self.robot
        for k, name in enumerate(LEGS):
            if np.isnan(q[k]).any():
                raise Violation(
                    event, f"joint limit: {name} has no joint angles (foot out of reach)"
                )
            for j, (joint, lim) in enumerate(
                (("hip", rb.hip_limits[k]), ("knee", rb.knee_limits[k]))
            ):
                # Any representation of the angle counts: take the one at or above lo.
                value = lim[0] + (q[k, j] - lim[0] + LIMIT_TOL_RAD) % (2 * math.pi) - LIMIT_TOL_RAD
                if value > lim[1] + LIMIT_TOL_RAD:
                    # Show the representation nearest the range, as a person would read it.
                    mid = 0.5 * (lim[0] + lim[1])
                    shown = mid + (q[k, j] - mid + math.pi) % (2 * math.pi) - math.pi
                    raise Violation(
                        event,
                        f"joint limit: {name} {joint} {shown:.4f} rad outside "
                        f"[{lim[0]:.4f}, {lim[1]:.4f}]",
                    )
            _, foot_b = leg_fk(rb, k, q[k])
            foot = to_world(foot_b, (kf.pose.x, kf.pose.y), kf.pose.yaw)
            off = float(np.hypot(*(foot - feet_xy[k])))
            if off > FK_TOL_MM:
                raise Violation(event, f"joints of {name} put its toe {off:.2f} mm from its hole")

    def keyframe(self, event: int, kf: Keyframe) -> FloatArray:
        """All checks of one stance; returns its feet (4, 2) mm."""
        ij = self._holes(event, kf)
        feet_xy = self.plate.lattice.to_xy(ij)
        self._joints(event, kf, feet_xy)
        self._pybullet(event, kf.pose, feet_xy, "")
        self.keyframes += 1
        return feet_xy

    def _feet_held(self, event: int, prev: Keyframe, kf: Keyframe, moving: str | None) -> None:
        for name in LEGS:
            a, b = getattr(prev.feet, name), getattr(kf.feet, name)
            if name != moving and (a.row, a.column) != (b.row, b.column):
                raise Violation(
                    event,
                    f"foot {name} teleports from (row {a.row}, column "
                    f"{a.column}) to (row {b.row}, column {b.column}) without a swing",
                )

    def _starts_at(self, event: int, start: Pose, prev: Keyframe) -> None:
        if not _same_pose(start, prev.pose):
            raise Violation(
                event,
                f"base jump: the event starts at {_fmt_pose(start)} but the "
                f"previous one ended at {_fmt_pose(prev.pose)}",
            )

    def _path(self, event: int, poses: list[Pose], feet_xy: FloatArray, end: Pose) -> None:
        s = self.settings
        for i, (a, b) in enumerate(zip(poses[:-1], poses[1:], strict=True)):
            d = math.hypot(b.x - a.x, b.y - a.y)
            if d > s.max_base_step_mm + POS_TOL_MM:
                raise Violation(
                    event,
                    f"base jump: samples {i} and {i + 1} are {d:.2f} mm apart "
                    f"(at most {s.max_base_step_mm:g} mm)",
                )
            turn = abs(b.yaw - a.yaw)
            if turn > s.max_yaw_step_rad + YAW_TOL_RAD:
                raise Violation(
                    event,
                    f"base jump: poses {i} and {i + 1} are {turn:.4f} rad "
                    f"apart (at most {s.max_yaw_step_rad:g} rad)",
                )
        if not _same_pose(poses[-1], end):
            raise Violation(
                event,
                f"base jump: the last sample {_fmt_pose(poses[-1])} is not "
                f"the end pose {_fmt_pose(end)}",
            )
        for i, pose in enumerate(poses[1:-1], start=1):
            self._pybullet(event, pose, feet_xy, f"at sample {i}: ")

    def base_motion(
        self, event: int, ev: BaseTranslation | BaseRotation, prev: Keyframe, feet_xy: FloatArray
    ) -> None:
        self._starts_at(event, ev.start, prev)
        if isinstance(ev, BaseTranslation):
            if abs(ev.end.yaw - ev.start.yaw) > YAW_TOL_RAD:
                raise Violation(event, "the yaw changes during a base translation")
            poses = [Pose(x=p.x, y=p.y, yaw=ev.start.yaw) for p in ev.samples]
        else:
            if abs(ev.angle - (ev.end.yaw - ev.start.yaw)) > YAW_TOL_RAD:
                raise Violation(
                    event, f"rotation angle {ev.angle:.4f} rad is not end.yaw - start.yaw"
                )
            poses = list(ev.poses)
        if not _same_pose(poses[0], ev.start):
            raise Violation(
                event,
                f"base jump: the first sample {_fmt_pose(poses[0])} is not "
                f"the start pose {_fmt_pose(ev.start)}",
            )
        self._path(event, poses, feet_xy, ev.end)
        if not _same_pose(ev.keyframe.pose, ev.end):
            raise Violation(event, "the keyframe pose is not the end pose")
        self._feet_held(event, prev, ev.keyframe, None)

    def swing(self, event: int, ev: FootSwing, prev: Keyframe, prev_xy: FloatArray) -> None:
        kf, name, k = ev.keyframe, ev.leg, LEG_INDEX[ev.leg]
        held = getattr(prev.feet, name)
        if (ev.from_hole.row, ev.from_hole.column) != (held.row, held.column):
            raise Violation(
                event,
                f"foot {name} swings from (row {ev.from_hole.row}, column "
                f"{ev.from_hole.column}) but holds (row {held.row}, column "
                f"{held.column})",
            )
        if not _same_pose(kf.pose, prev.pose):
            raise Violation(
                event,
                f"base jump: the base moves during the swing of {name} (from "
                f"{_fmt_pose(prev.pose)} to {_fmt_pose(kf.pose)})",
            )
        landed = getattr(kf.feet, name)
        if (landed.row, landed.column) != (ev.to_hole.row, ev.to_hole.column):
            raise Violation(
                event,
                f"foot {name} lands in (row {landed.row}, column "
                f"{landed.column}), not in its to_hole",
            )
        self._feet_held(event, prev, kf, name)
        self._holes(event, kf)
        support = [i for i in range(4) if i != k]
        margin = float(triangle_margin((kf.pose.x, kf.pose.y), prev_xy[support]))
        threshold = self.settings.stability_threshold_mm
        if margin < threshold - MARGIN_TOL_MM:
            names = ", ".join(LEGS[i] for i in support)
            where = "inside" if margin >= 0 else "outside"
            raise Violation(
                event,
                f"swing without support: the base centre is {abs(margin):.2f} "
                f"mm {where} the triangle of {names} (at least {threshold:g} mm "
                "inside required)",
            )
        # The landing's recorded joints before the samples that interpolate towards them.
        self._joints(event, kf, self.plate.lattice.to_xy(keyframe_ij(self.plate, kf)))
        q0, q1 = keyframe_joints(prev)[k], keyframe_joints(kf)[k]
        n = self.settings.swing_samples
        if not (np.isnan(q0).any() or np.isnan(q1).any()):
            for s in range(1, n + 1):
                q = q0 + (q1 - q0) * s / (n + 1)
                _, foot_b = leg_fk(self.robot, k, q)
                feet = prev_xy.copy()
                feet[k] = to_world(foot_b, (kf.pose.x, kf.pose.y), kf.pose.yaw)
                self._pybullet(event, kf.pose, feet, f"during the swing (sample {s}): ")

    # ------------------------------------------------------------------ the walk
    def run(self) -> None:
        prev = self.plan.start
        feet_xy = self.keyframe(-1, prev)
        for index, ev in enumerate(self.plan.events):
            if isinstance(ev, FootSwing):
                self.swing(index, ev, prev, feet_xy)
            else:
                self.base_motion(index, ev, prev, feet_xy)
            feet_xy = self.keyframe(index, ev.keyframe)
            prev = ev.keyframe


def validate_plan(plan: Plan, source: str = "<plan>") -> ValidationResult:
    """Replay ``plan``; the first violation, or None, with counts and the time taken."""
    t0 = time.perf_counter()
    plate, robot = resolve_world(plan, source)
    replay = PlanReplay(plan, plate, robot)
    violation: Violation | None = None
    try:
        replay.run()
    except Violation as exc:
        violation = exc
    finally:
        replay.close()
    return ValidationResult(
        violation,
        plan.summary,
        replay.keyframes,
        replay.stances,
        time.perf_counter() - t0,
        len(plan.events),
    )
