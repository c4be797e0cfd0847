"""Plan builder: a sequence of stances becomes the ordered events and keyframes of a plan.

Whatever produced the stances (the gait environment played with a policy, a search planner,
a hand-written script in a test), the plan records the same things: a foot swing for each foot
that changed hole, then the base motion to the next stance (a translation along the given
trajectory, or a straight line sampled at the step limit; a rotation when the yaw changes),
and the analytic-IK joint angles of every keyframe. The builder does not judge feasibility:
an infeasible stance is recorded as it is (joints outside their limits, null when out of reach)
so that :mod:`tubeclimb.mission.validate` can say what is wrong and where.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.base import PROJECT_ROOT
from tubeclimb.config.plate import PlateConfig
from tubeclimb.geometry import to_base
from tubeclimb.mission.hashes import plate_config_hash, plugging_hash, robot_hash
from tubeclimb.mission.schema import (
    SCHEMA_VERSION,
    BaseRotation,
    BaseTranslation,
    Event,
    Feet,
    FootSwing,
    Hole,
    Joints,
    Keyframe,
    LegJoints,
    Plan,
    PlateRef,
    Point,
    Pose,
    RobotRef,
    Route,
    Settings,
    Summary,
)
from tubeclimb.mission.timing import joint_path_time, toe_cycle_time
from tubeclimb.plate.plate import TubePlate
from tubeclimb.robot.kinematics import leg_ik
from tubeclimb.robot.legs import LEGS
from tubeclimb.robot.model import Robot

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Stance:
    """One stance of a motion (mm, rad): base pose and the four held holes (lattice ij).

    ``trajectory`` (K, 2), optional: the base samples from the previous stance's base to this
    one (as the gait environment reports them); without it the builder samples a straight line.
    ``yaws`` (K,), optional: the yaws of a rotation in place from the previous stance to this
    one, both ends included (the poses a turning planner checked); without it the builder
    interpolates at the settings' yaw step.
    """

    base: FloatArray
    yaw: float
    feet_ij: NDArray[np.int64]
    trajectory: FloatArray | None = None
    yaws: FloatArray | None = None


def stance_joints(robot: Robot, base: FloatArray, yaw: float, feet_xy: FloatArray) -> FloatArray:
    """(4, 2) analytic-IK joint angles, rad (NaN where a foot is out of the links' reach)."""
    out = np.full((4, 2), np.nan)
    for leg in range(4):
        q, _ = leg_ik(robot, leg, to_base(feet_xy[leg], base, yaw))
        out[leg] = q
    return out


class PlanBuilder:
    """Turns stances on one plate, for one robot, into a :class:`Plan`."""

    def __init__(
        self,
        plate: TubePlate,
        plate_config: PlateConfig,
        plate_base_dir: str | Path,
        robot: Robot,
        robot_path: str | Path,
        settings: Settings,
    ) -> None:
        self.plate = plate
        self.robot = robot
        self.settings = settings
        self.plate_ref = PlateRef(
            config=plate_config.model_dump(mode="json"),
            base_dir=repo_relative(plate_base_dir),
            config_hash=plate_config_hash(plate_config),
            plugging_hash=plugging_hash(plate),
        )
        self.robot_ref = RobotRef(path=repo_relative(robot_path), config_hash=robot_hash(robot))

    # ------------------------------------------------------------------ pieces
    def hole(self, ij: NDArray[np.int64]) -> Hole:
        """The plan's record of hole ``ij``."""
        row, column = (int(v) for v in self.plate.lattice.ij_to_rowcol(ij))
        x, y = (float(v) for v in self.plate.lattice.to_xy(ij))
        return Hole(row=row, column=column, x=x, y=y)

    def keyframe(self, base: FloatArray, yaw: float, feet_ij: NDArray[np.int64]) -> Keyframe:
        """The keyframe of a stance, joints from the analytic IK."""
        q = stance_joints(self.robot, base, yaw, self.plate.lattice.to_xy(feet_ij))
        joints = {
            name: LegJoints(hip=_num(q[k, 0]), knee=_num(q[k, 1])) for k, name in enumerate(LEGS)
        }
        feet = {name: self.hole(feet_ij[k]) for k, name in enumerate(LEGS)}
        pose = Pose(x=float(base[0]), y=float(base[1]), yaw=float(yaw))
        return Keyframe(pose=pose, feet=Feet(**feet), joints=Joints(**joints))

    def _line(self, a: FloatArray, b: FloatArray) -> FloatArray:
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / self.settings.max_base_step_mm - 1e-9))
        t = np.linspace(0.0, 1.0, n + 1)[:, None]
        return a + t * (b - a)

    def _base_motion(self, prev: Stance, cur: Stance) -> Event | None:
        a, b = np.asarray(prev.base, float), np.asarray(cur.base, float)
        start = Pose(x=float(a[0]), y=float(a[1]), yaw=float(prev.yaw))
        end = Pose(x=float(b[0]), y=float(b[1]), yaw=float(cur.yaw))
        keyframe = self.keyframe(b, cur.yaw, cur.feet_ij)
        if not math.isclose(prev.yaw, cur.yaw, abs_tol=1e-12):
            angle = float(cur.yaw - prev.yaw)
            n = max(
                1,
                math.ceil(abs(angle) / self.settings.max_yaw_step_rad - 1e-9),
                math.ceil(float(np.hypot(*(b - a))) / self.settings.max_base_step_mm - 1e-9),
            )
            t = np.linspace(0.0, 1.0, n + 1)
            if cur.yaws is not None:  # the checked poses of a turn in place
                t = (np.asarray(cur.yaws, dtype=np.float64) - prev.yaw) / angle
            poses = [
                Pose(
                    x=float(a[0] + s * (b[0] - a[0])),
                    y=float(a[1] + s * (b[1] - a[1])),
                    yaw=float(prev.yaw + s * angle),
                )
                for s in t
            ]
            poses[0], poses[-1] = start, end
            return BaseRotation(
                kind="base_rotation",
                angle=angle,
                start=start,
                end=end,
                poses=poses,
                keyframe=keyframe,
            )
        if np.array_equal(a, b):
            return None
        pts = self._line(a, b) if cur.trajectory is None else _with_ends(cur.trajectory, a, b)
        samples = [Point(x=float(x), y=float(y)) for x, y in pts]
        return BaseTranslation(
            kind="base_translation", start=start, end=end, samples=samples, keyframe=keyframe
        )

    # ------------------------------------------------------------------ the plan
    def events(self, stances: Sequence[Stance]) -> list[Event]:
        """The events from ``stances[0]`` to ``stances[-1]``: swings first, then base motion."""
        events: list[Event] = []
        for prev, cur in zip(stances[:-1], stances[1:], strict=True):
            feet = np.array(prev.feet_ij, dtype=np.int64)
            for k in np.flatnonzero(np.any(feet != cur.feet_ij, axis=1)):
                from_ij = feet[k].copy()
                feet[k] = cur.feet_ij[k]
                events.append(
                    FootSwing(
                        kind="foot_swing",
                        leg=LEGS[int(k)],
                        from_hole=self.hole(from_ij),
                        to_hole=self.hole(feet[k]),
                        keyframe=self.keyframe(prev.base, prev.yaw, feet),
                    )
                )
            motion = self._base_motion(prev, cur)
            if motion is not None:
                events.append(motion)
        return events

    def summary(self, start: Keyframe, events: Sequence[Event]) -> Summary:
        """Totals and the estimated duration (see :mod:`tubeclimb.mission.timing`)."""
        distance, turned, duration, prev = 0.0, 0.0, 0.0, start
        for event in events:
            if isinstance(event, FootSwing):
                q = np.stack([keyframe_joints(prev), keyframe_joints(event.keyframe)])
                duration += joint_path_time(self.robot, q) + toe_cycle_time(self.robot)
            else:
                poses = (
                    [(p.x, p.y, event.start.yaw) for p in event.samples]
                    if isinstance(event, BaseTranslation)
                    else [(p.x, p.y, p.yaw) for p in event.poses]
                )
                feet = self.plate.lattice.to_xy(keyframe_ij(self.plate, prev))
                q = np.stack(
                    [stance_joints(self.robot, np.array(p[:2]), p[2], feet) for p in poses]
                )
                duration += joint_path_time(self.robot, q)
                xy = np.array([p[:2] for p in poses])
                distance += float(np.sum(np.hypot(*np.diff(xy, axis=0).T)))
                if isinstance(event, BaseRotation):
                    turned += abs(event.angle)
            prev = event.keyframe
        return Summary(
            foot_moves=sum(isinstance(e, FootSwing) for e in events),
            distance_mm=distance,
            turns=sum(isinstance(e, BaseRotation) for e in events),
            turned_rad=turned,
            duration_s=duration,
        )

    def build(self, stances: Sequence[Stance], route: Route | None = None) -> Plan:
        """The plan of the motion through ``stances`` (at least one); ``route`` says how a
        whole-path planner made it."""
        if not stances:
            raise ValueError("a plan needs at least one stance")
        first = stances[0]
        start = self.keyframe(np.asarray(first.base, float), first.yaw, first.feet_ij)
        events = self.events(stances)
        return Plan(
            schema_version=SCHEMA_VERSION,
            plate=self.plate_ref,
            robot=self.robot_ref,
            settings=self.settings,
            start=start,
            events=events,
            summary=self.summary(start, events),
            route=route,
        )


def keyframe_joints(keyframe: Keyframe) -> FloatArray:
    """(4, 2) joint angles of a keyframe, rad (NaN for null)."""
    legs = [getattr(keyframe.joints, name) for name in LEGS]
    return np.array([[_nan(j.hip), _nan(j.knee)] for j in legs])


def keyframe_ij(plate: TubePlate, keyframe: Keyframe) -> NDArray[np.int64]:
    """(4, 2) lattice ij of the holes a keyframe holds."""
    rc = [(getattr(keyframe.feet, n).row, getattr(keyframe.feet, n).column) for n in LEGS]
    return plate.lattice.rowcol_to_ij(np.array(rc, dtype=np.int64))


def repo_relative(path: str | Path) -> str:
    """``path`` relative to the repository when inside it (plans then move with a checkout)."""
    full = Path(path).resolve()
    try:
        return full.relative_to(PROJECT_ROOT.resolve()).as_posix()
    except ValueError:
        return str(full)


def repo_path(text: str) -> Path:
    """The inverse of :func:`repo_relative`: a relative path is under the repository."""
    path = Path(text)
    return path if path.is_absolute() else PROJECT_ROOT / path


def _with_ends(trajectory: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """The trajectory with its exact start and end (added when missing)."""
    pts = np.asarray(trajectory, dtype=np.float64).reshape(-1, 2)
    if len(pts) == 0 or not np.allclose(pts[0], a, atol=1e-9):
        pts = np.vstack([a, pts])
    if not np.allclose(pts[-1], b, atol=1e-9):
        pts = np.vstack([pts, b])
    return pts


def _num(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def _nan(value: float | None) -> float:
    return math.nan if value is None else float(value)
