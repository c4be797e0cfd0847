"""Closed-form leg kinematics against hand-computed poses and properties."""

from __future__ import annotations

import math

import numpy as np

from tubeclimb.geometry import to_world
from tubeclimb.robot import LEG_INDEX, leg_fk, leg_ik, stance_links


def test_right_angle_pose_by_hand(robot) -> None:
    # lf hip at (80, 65), links 140/140. Foot at (220, 205) is (140, 140) from the hip: the legs
    # form an isosceles right triangle, link 1 straight along +y (q1 = 90 deg) and link 2 along
    # +x, a knee angle of -90 deg (lf bends with q2 < 0, knee outward to the left).
    q, ok = leg_ik(robot, LEG_INDEX["lf"], [220.0, 205.0])
    assert ok
    np.testing.assert_allclose(q, [math.pi / 2, -math.pi / 2], atol=1e-12)
    # The mirrored foot for rf gives the mirrored angles.
    q, ok = leg_ik(robot, LEG_INDEX["rf"], [220.0, -205.0])
    assert ok
    np.testing.assert_allclose(q, [-math.pi / 2, math.pi / 2], atol=1e-12)
    knee, foot = leg_fk(robot, LEG_INDEX["lf"], [math.pi / 2, -math.pi / 2])
    np.testing.assert_allclose(knee, [80.0, 205.0], atol=1e-12)
    np.testing.assert_allclose(foot, [220.0, 205.0], atol=1e-12)


def test_fk_of_ik_is_identity_on_random_reachable_points(robot) -> None:
    rng = np.random.default_rng(3)
    for leg in range(4):
        lo, hi = robot.hip_limits[leg], robot.knee_limits[leg]
        q = np.stack([rng.uniform(*lo, 500), rng.uniform(*hi, 500)], axis=-1)
        _, foot = leg_fk(robot, leg, q)
        q_back, ok = leg_ik(robot, leg, foot)
        assert ok.all()
        np.testing.assert_allclose(q_back, q, atol=1e-9)  # unique IK: the same angles
        np.testing.assert_allclose(leg_fk(robot, leg, q_back)[1], foot, atol=1e-9)


def test_joint_limit_and_reach_rejection(robot) -> None:
    lf = LEG_INDEX["lf"]
    hip = robot.hips[lf]
    # Straight leg along +x: reachable in geometry, but knee 0 is outside the knee limits.
    q, ok = leg_ik(robot, lf, hip + [279.0, 0.0])
    assert not ok and np.all(np.isfinite(q))
    # Hip angle below its range: knee -90 deg is fine, but q1 = 0.5 rad < 63 deg. The foot is
    # reachable only with the hip outside its limits (the other elbow branch would need the
    # knee at +90 deg, also outside lf's range), so IK must say no and report those angles.
    _, foot = leg_fk(robot, lf, [0.5, -math.pi / 2])
    q, ok = leg_ik(robot, lf, foot)
    assert not ok
    assert math.isclose(q[0] % (2 * math.pi), 0.5, abs_tol=1e-12)
    assert math.isclose(q[1], -math.pi / 2, abs_tol=1e-12)
    # Just inside and just outside the knee's lower limit.
    for dq, expect in ((1e-6, True), (-1e-6, False)):
        q_test = [1.7, robot.knee_limits[lf][0] + dq]
        assert bool(leg_ik(robot, lf, leg_fk(robot, lf, q_test)[1])[1]) is expect
    # Out of reach entirely: NaN angles.
    q, ok = leg_ik(robot, lf, hip + [300.0, 0.0])
    assert not ok and np.all(np.isnan(q))


def test_vectorised_shapes(robot) -> None:
    feet = np.broadcast_to(robot.nominal_feet[0], (7, 3, 2))
    q, ok = leg_ik(robot, 0, feet)
    assert q.shape == (7, 3, 2) and ok.shape == (7, 3) and ok.all()


def test_stance_links_in_world_frame(robot) -> None:
    base, yaw = np.array([300.0, -120.0]), 0.6
    feet = to_world(robot.nominal_feet, base, yaw)
    pts = stance_links(robot, base, yaw, feet)
    assert pts.shape == (4, 3, 2)
    np.testing.assert_allclose(pts[:, 2], feet)
    np.testing.assert_allclose(np.linalg.norm(pts[:, 1] - pts[:, 0], axis=1), robot.link1)
    np.testing.assert_allclose(np.linalg.norm(pts[:, 2] - pts[:, 1], axis=1), robot.link2)
