"""PyBullet stance checker: the independent reference for the analytic fast path.

It builds the robot from the generated URDF (:func:`tubeclimb.robot.urdf.robot_urdf`) in its
own ``p.DIRECT`` client (no GUI, no global state: several checkers can coexist) and places the
keep-out zones as static vertical cylinders and boxes. A stance is checked the way a
simulator-based planner would: numerical IK (``calculateInverseKinematics``, restarted from a
few seeds), a forward check of the solution (``resetJointState`` + ``getLinkState``), the
joint limits, then ``getClosestPoints`` for leg-leg, leg-body and leg-keep-out pairs. It shares
no code with :mod:`tubeclimb.robot.stance` beyond the robot description and the reading of the
keep-out tables, which is what makes the agreement test between the two meaningful. PyBullet
works in metres; this module's interface is in mm and rad like the rest of the package.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
import os
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tubeclimb.robot.legs import LEGS
from tubeclimb.robot.model import Robot
from tubeclimb.robot.stance import Failure, keepout_arrays
from tubeclimb.robot.urdf import MM, robot_urdf


@contextlib.contextmanager
def _stdout_silenced() -> Iterator[None]:
    """Silence C-level stdout and stderr (pybullet prints a build banner on import/connect).

    The banner is written by C code, so redirecting Python's ``sys.stdout`` is not enough:
    file descriptors 1 and 2 are pointed at /dev/null and C's buffer is flushed before they
    are restored (depending on the build the banner goes to either stream).
    """
    try:
        saved = [os.dup(1), os.dup(2)]
    except OSError:  # no usable standard streams at all
        yield
        return
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        with contextlib.suppress(Exception):
            libc = ctypes.CDLL(None)
            libc.fflush(ctypes.c_void_p.in_dll(libc, "stdout"))
            libc.fflush(ctypes.c_void_p.in_dll(libc, "stderr"))
        for target, fd in zip((1, 2), saved, strict=True):
            os.dup2(fd, target)
            os.close(fd)


@lru_cache(maxsize=1)
def pybullet_module() -> Any:
    """Import pybullet once, without its stdout banner."""
    with _stdout_silenced():
        import pybullet

    return pybullet


@dataclass(frozen=True)
class StanceResult:
    """Verdict on one stance: feasible, or the first failing leg and why."""

    feasible: bool
    leg: str | None
    reason: str
    code: Failure = Failure.OK


@dataclass(frozen=True)
class LegSolution:
    """Numerical IK of one leg: the joint values (hip, knee in rad; toe in mm) and a verdict."""

    code: Failure  #: OK, UNREACHABLE or JOINT_LIMIT
    q: np.ndarray | None  #: (3,) hip, knee (rad), toe extension (mm); None if unreachable
    error_mm: float  #: forward-check position error of the best solution


#: Collision margin for boxes and cylinders, m (see ``_build``).
_BOX_MARGIN = 1e-6

#: Shapes per compound body that PyBullet honours (further ones are dropped without a word).
_MAX_COMPOUND = 16


def _wrap(q: float, lo: float) -> float:
    """Representative of ``q`` in ``[lo, lo + 2 pi)``."""
    return lo + (q - lo) % (2.0 * math.pi)


class PyBulletStanceChecker:
    """Stance feasibility with PyBullet (mm, rad). Use as a context manager or call close().

    ``margin_mm`` / ``margin_rad`` have the same meaning as in the analytic checker (default 0:
    the exact model); ``tol_mm`` is the forward-check tolerance on the toe position.
    """

    def __init__(
        self,
        robot: Robot,
        keepouts: Any = None,
        margin_mm: float = 0.0,
        margin_rad: float = 0.0,
        tol_mm: float = 0.05,
        max_iterations: int = 50,
    ) -> None:
        self.robot = robot
        self.margin_mm = float(margin_mm)
        self.margin_rad = float(margin_rad)
        self.tol_mm = float(tol_mm)
        self.max_iterations = int(max_iterations)
        p = pybullet_module()
        self._p = p
        with _stdout_silenced():
            self.cid: int | None = p.connect(p.DIRECT)
        try:
            self._build(keepouts)
        except Exception:
            self.close()
            raise

    # ------------------------------------------------------------------ setup
    def _build(self, keepouts: Any) -> None:
        p, cid, rb = self._p, self.cid, self.robot
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{rb.name}.urdf"
            path.write_text(robot_urdf(rb), encoding="utf-8")
            self.body = p.loadURDF(
                str(path), [0.0, 0.0, rb.leg_height * MM], useFixedBase=True, physicsClientId=cid
            )
        # Bullet rounds box corners by the shape's collision margin (1 mm by default), which
        # would hide up to 0.4 mm of penetration at a corner; capsules are exact already.
        p.changeDynamics(self.body, -1, collisionMargin=_BOX_MARGIN, physicsClientId=cid)
        self.n_joints = p.getNumJoints(self.body, physicsClientId=cid)
        self.joint_limits = np.array(
            [p.getJointInfo(self.body, j, physicsClientId=cid)[8:10] for j in range(self.n_joints)]
        )
        self.hip_on_body = rb.hip_on_body  # same rule as the analytic checker
        self.keepout_bodies: list[int] = []
        circles, rects = keepout_arrays(keepouts)
        if len(circles) + len(rects) == 0:
            return
        # One static compound body: vertical cylinders and boxes from the plate up to twice the
        # leg height, so any link capsule whose footprint meets a zone touches it.
        height = 2.0 * rb.leg_height * MM
        types, radii, halves, lengths, pos = [], [], [], [], []
        for cx, cy, r in circles:
            types.append(p.GEOM_CYLINDER)
            radii.append(r * MM)
            halves.append([0.0, 0.0, 0.0])
            lengths.append(height)
            pos.append([cx * MM, cy * MM, height / 2])
        for x0, y0, x1, y1 in rects:
            types.append(p.GEOM_BOX)
            radii.append(0.0)
            halves.append([(x1 - x0) * MM / 2, (y1 - y0) * MM / 2, height / 2])
            lengths.append(0.0)
            pos.append([(x0 + x1) * MM / 2, (y0 + y1) * MM / 2, height / 2])
        # createCollisionShapeArray silently keeps only the first 16 shapes of a compound, so
        # the zones go into as many compound bodies as needed.
        self.keepout_bodies = []
        for k in range(0, len(types), _MAX_COMPOUND):
            sl = slice(k, k + _MAX_COMPOUND)
            shape = p.createCollisionShapeArray(
                shapeTypes=types[sl],
                radii=radii[sl],
                halfExtents=halves[sl],
                lengths=lengths[sl],
                collisionFramePositions=pos[sl],
                physicsClientId=cid,
            )
            body = p.createMultiBody(
                baseMass=0.0, baseCollisionShapeIndex=shape, physicsClientId=cid
            )
            p.changeDynamics(body, -1, collisionMargin=_BOX_MARGIN, physicsClientId=cid)
            self.keepout_bodies.append(body)

    def close(self) -> None:
        """Disconnect the client (idempotent)."""
        if getattr(self, "cid", None) is not None:
            with contextlib.suppress(Exception):
                self._p.disconnect(physicsClientId=self.cid)
            self.cid = None

    def __enter__(self) -> PyBulletStanceChecker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        self.close()

    # ------------------------------------------------------------------ pieces
    def set_base(self, base_xy: ArrayLike, yaw: float) -> None:
        """Place the base (plate frame, mm; yaw rad) with its leg plane at ``leg_height``."""
        p = self._p
        bx, by = np.asarray(base_xy, dtype=float)
        quat = p.getQuaternionFromEuler([0.0, 0.0, float(yaw)])
        p.resetBasePositionAndOrientation(
            self.body,
            [bx * MM, by * MM, self.robot.leg_height * MM],
            quat,
            physicsClientId=self.cid,
        )

    def _seeds(self, leg: int) -> list[tuple[float, float]]:
        lo_h, hi_h = self.robot.hip_limits[leg]
        lo_k, hi_k = self.robot.knee_limits[leg]
        mid_h, mid_k = (lo_h + hi_h) / 2, (lo_k + hi_k) / 2
        step = (hi_h - lo_h) / 3
        return [(mid_h, mid_k), (mid_h - step, mid_k), (mid_h + step, mid_k)]

    def solve_leg(self, leg: int, foot_world: ArrayLike) -> LegSolution:
        """IK of ``leg`` to the held toe position above ``foot_world`` (mm), base as set.

        Restarts from each seed until a solution passes the forward check and the limits; a
        converged solution outside the limits means JOINT_LIMIT, no convergence UNREACHABLE.
        """
        p, cid, body, rb = self._p, self.cid, self.body, self.robot
        fx, fy = np.asarray(foot_world, dtype=float)
        target = [fx * MM, fy * MM, rb.toe_target_z * MM]
        j_hip, j_knee, j_toe = 3 * leg, 3 * leg + 1, 3 * leg + 2
        lo_h, hi_h = rb.hip_limits[leg]
        lo_k, hi_k = rb.knee_limits[leg]
        m = self.margin_rad
        best: LegSolution | None = None
        damping = [1e-4] * self.n_joints
        for seed in self._seeds(leg):
            p.resetJointState(body, j_hip, seed[0], physicsClientId=cid)
            p.resetJointState(body, j_knee, seed[1], physicsClientId=cid)
            p.resetJointState(body, j_toe, rb.toe_hold_extension * MM, physicsClientId=cid)
            sol = p.calculateInverseKinematics(
                body,
                j_toe,
                target,
                jointDamping=damping,
                maxNumIterations=self.max_iterations,
                residualThreshold=1e-10,
                physicsClientId=cid,
            )
            # calculateInverseKinematics returns one value per movable joint, in joint order.
            q_hip, q_knee, q_toe = sol[j_hip], sol[j_knee], sol[j_toe]
            for j, v in ((j_hip, q_hip), (j_knee, q_knee), (j_toe, q_toe)):
                p.resetJointState(body, j, v, physicsClientId=cid)
            tip = p.getLinkState(body, j_toe, computeForwardKinematics=True, physicsClientId=cid)[4]
            err = math.dist(tip, target) / MM
            if err > self.tol_mm:
                if best is None or (best.code == Failure.UNREACHABLE and err < best.error_mm):
                    best = LegSolution(Failure.UNREACHABLE, None, err)
                continue
            q_hip = _wrap(q_hip, lo_h)
            q_knee = _wrap(q_knee, -math.pi)
            q = np.array([q_hip, q_knee, q_toe / MM])
            inside = (
                lo_h + m <= q_hip <= hi_h - m
                and lo_k + m <= q_knee <= hi_k - m
                and -1e-6 <= q_toe / MM <= rb.toe_stroke + 1e-6
            )
            if inside:
                return LegSolution(Failure.OK, q, err)
            best = LegSolution(Failure.JOINT_LIMIT, q, err)
            if np.sign(q_knee) == rb.knee_sign[leg]:
                # A planar 2R arm has two IK solutions, one per elbow branch; this one is on the
                # leg's branch and out of limits, so no other seed can do better.
                break
        assert best is not None
        return best

    def _any_closer(self, body_b: int, link_a: int, link_b: int | None, dist_mm: float) -> bool:
        kwargs: dict[str, int] = {"linkIndexA": link_a}
        if link_b is not None:
            kwargs["linkIndexB"] = link_b
        pts = self._p.getClosestPoints(
            self.body, body_b, dist_mm * MM, physicsClientId=self.cid, **kwargs
        )
        return any(pt[8] < dist_mm * MM for pt in pts)

    def leg_body_collision(self, leg: int) -> bool:
        """Links of ``leg`` (joints as set) within link_radius + margin of the base box."""
        # getClosestPoints distances are between surfaces: the capsule radius is included.
        links = [3 * leg + 1] if self.hip_on_body[leg] else [3 * leg, 3 * leg + 1]
        return any(self._any_closer(self.body, -1, link, self.margin_mm) for link in links)

    # ------------------------------------------------------------------ verdict
    def check(self, base_xy: ArrayLike, yaw: float, feet_world: ArrayLike) -> StanceResult:
        """Feasibility of one stance: base (2,) mm, yaw rad, feet (4,2) mm in the plate frame."""
        feet = np.asarray(feet_world, dtype=float).reshape(4, 2)
        self.set_base(base_xy, float(yaw))
        sols = [self.solve_leg(i, feet[i]) for i in range(4)]
        for i, sol in enumerate(sols):
            if sol.code != Failure.OK:
                reason = "unreachable" if sol.code == Failure.UNREACHABLE else "joint limit"
                return StanceResult(False, LEGS[i], reason, sol.code)
        # Put every leg in its solved pose before any collision query.
        for i, sol in enumerate(sols):
            assert sol.q is not None
            values = (sol.q[0], sol.q[1], sol.q[2] * MM)
            for j, v in zip(range(3 * i, 3 * i + 3), values, strict=True):
                self._p.resetJointState(self.body, j, v, physicsClientId=self.cid)
        mm = self.margin_mm
        leg_pairs: dict[int, str] = {}
        for a, b in combinations(range(4), 2):
            if any(
                self._any_closer(self.body, la, lb, mm)
                for la in (3 * a, 3 * a + 1)
                for lb in (3 * b, 3 * b + 1)
            ):
                leg_pairs.setdefault(a, LEGS[b])
                leg_pairs.setdefault(b, LEGS[a])
        for i in range(4):
            if any(
                self._any_closer(body, link, None, mm)
                for body in self.keepout_bodies
                for link in (3 * i, 3 * i + 1)
            ):
                return StanceResult(False, LEGS[i], "keep-out", Failure.KEEP_OUT)
            if self.leg_body_collision(i):
                return StanceResult(False, LEGS[i], "body collision", Failure.BODY_COLLISION)
            if i in leg_pairs:
                return StanceResult(
                    False, LEGS[i], f"leg collision with {leg_pairs[i]}", Failure.LEG_COLLISION
                )
        return StanceResult(True, None, "ok", Failure.OK)
