"""Closed-form kinematics of one planar 2R leg (mm, rad, base frame).

A leg is a SCARA-like arm: hip yaw q1 (angle of link 1 from base +x) and knee yaw q2 (angle of
link 2 relative to link 1), both about the plate normal; the toe axis is vertical and does not
move the foot in the plane. Because the knee limits exclude 0, each leg has one elbow branch
(``Robot.knee_sign``) and the inverse kinematics has at most one solution: the law of cosines
gives |q2|, the branch its sign, and q1 follows. Everything is vectorised over leading axes
because the stance checker runs it on thousands of candidate poses at once.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from tubeclimb.robot.model import Robot


class IKSolution(NamedTuple):
    """Raw IK over broadcast arrays; see :func:`ik_arrays`."""

    q: np.ndarray  #: (..., 2) joint angles; NaN where unreachable
    reachable: np.ndarray  #: (...) bool, foot within the annulus |l1-l2| <= r <= l1+l2
    within: np.ndarray  #: (...) bool, reachable and both angles inside the (shrunk) limits


def wrap_into(q: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """Representative of angle ``q`` in ``[lo, lo + 2 pi)``; joint ranges are < 2 pi long."""
    return lo + np.mod(q - lo, 2.0 * np.pi)


def ik_arrays(
    hips: np.ndarray,
    link1: np.ndarray,
    link2: np.ndarray,
    knee_sign: np.ndarray,
    hip_limits: np.ndarray,
    knee_limits: np.ndarray,
    foot: np.ndarray,
    margin_mm: float = 0.0,
    margin_rad: float = 0.0,
) -> IKSolution:
    """IK for feet ``foot`` (..., 2) with per-leg parameters broadcast against ``foot[..., 0]``.

    ``margin_mm`` shrinks the reachable annulus and ``margin_rad`` the joint ranges, so that
    accepted poses keep a little distance from every boundary (used to make the analytic
    answer conservative with respect to the iterative PyBullet check).
    """
    d = foot - hips
    r2 = np.sum(d * d, axis=-1)
    r = np.sqrt(r2)
    c = (r2 - link1**2 - link2**2) / (2.0 * link1 * link2)
    reachable = (r <= link1 + link2 - margin_mm) & (r >= np.abs(link1 - link2) + margin_mm)
    q2 = knee_sign * np.arccos(np.clip(c, -1.0, 1.0))
    q1 = np.arctan2(d[..., 1], d[..., 0]) - np.arctan2(
        link2 * np.sin(q2), link1 + link2 * np.cos(q2)
    )
    q1 = wrap_into(q1, hip_limits[..., 0])
    within = (
        reachable
        & (q1 >= hip_limits[..., 0] + margin_rad)
        & (q1 <= hip_limits[..., 1] - margin_rad)
        & (q2 >= knee_limits[..., 0] + margin_rad)
        & (q2 <= knee_limits[..., 1] - margin_rad)
    )
    q = np.stack([q1, q2], axis=-1)
    q = np.where(reachable[..., None], q, np.nan)
    return IKSolution(q, reachable, within)


def leg_ik(robot: Robot, leg: int, foot_base: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles (..., 2) for foot positions (..., 2) in the base frame, and ``ok`` (...).

    ``ok`` is True where the foot is reachable with both joints inside their limits (no
    margin); ``q`` is still returned (possibly outside the limits) wherever the foot is
    within the geometric annulus, NaN elsewhere.
    """
    sol = leg_ik_solution(robot, leg, foot_base)
    return sol.q, sol.within


def leg_ik_solution(robot: Robot, leg: int, foot_base: ArrayLike) -> IKSolution:
    """:func:`ik_arrays` for leg ``leg`` of ``robot``: feet (..., 2) in the base frame."""
    return ik_arrays(
        robot.hips[leg],
        robot.link1[leg],
        robot.link2[leg],
        robot.knee_sign[leg],
        robot.hip_limits[leg],
        robot.knee_limits[leg],
        np.asarray(foot_base, dtype=np.float64),
    )


def fk_arrays(
    hips: np.ndarray, link1: np.ndarray, link2: np.ndarray, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Knee and foot positions (..., 2) for joint angles ``q`` (..., 2), parameters broadcast."""
    q1 = q[..., 0]
    q12 = q1 + q[..., 1]
    knee = hips + np.stack([link1 * np.cos(q1), link1 * np.sin(q1)], axis=-1)
    foot = knee + np.stack([link2 * np.cos(q12), link2 * np.sin(q12)], axis=-1)
    return knee, foot


def leg_fk(robot: Robot, leg: int, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Knee and foot positions (..., 2) in the base frame for joint angles ``q`` (..., 2)."""
    return fk_arrays(
        robot.hips[leg], robot.link1[leg], robot.link2[leg], np.asarray(q, dtype=np.float64)
    )


def stance_links(robot: Robot, base_xy: ArrayLike, yaw: float, feet_world: ArrayLike) -> np.ndarray:
    """(4, 3, 2) plate-frame hip, knee and foot of each leg for one stance (mm), for drawing.

    Uses the closed-form IK; legs out of reach get NaN knees (draw them as missing).
    """
    from tubeclimb.geometry import to_base, to_world

    base = np.asarray(base_xy, dtype=np.float64)
    feet_w = np.asarray(feet_world, dtype=np.float64).reshape(4, 2)
    feet_b = to_base(feet_w, base, yaw)
    sol = ik_arrays(
        robot.hips,
        robot.link1,
        robot.link2,
        robot.knee_sign,
        robot.hip_limits,
        robot.knee_limits,
        feet_b,
    )
    knee_b, _ = fk_arrays(robot.hips, robot.link1, robot.link2, sol.q)
    return np.stack([to_world(robot.hips, base, yaw), to_world(knee_b, base, yaw), feet_w], axis=1)
