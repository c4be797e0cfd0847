"""PyBullet model and checker: URDF limits, constructed failures, agreement with the fast path."""

from __future__ import annotations

import math
import time

import numpy as np
from robot_testing import keepouts, variant
from test_robot_stance import crossing_feet

from tubeclimb.geometry import to_world
from tubeclimb.robot import LEG_INDEX, Failure, StanceChecker, leg_fk, robot_urdf
from tubeclimb.robot.pybullet_check import PyBulletStanceChecker, pybullet_module

P_CPR1000 = 27.43  # mm


def test_urdf_parses_with_yaml_limits(robot, pb_checker) -> None:
    p = pybullet_module()
    info = [
        p.getJointInfo(pb_checker.body, j, physicsClientId=pb_checker.cid)
        for j in range(pb_checker.n_joints)
    ]
    assert len(info) == 12
    for leg in range(4):
        hip, knee, toe = info[3 * leg : 3 * leg + 3]
        assert (hip[2], knee[2], toe[2]) == (p.JOINT_REVOLUTE, p.JOINT_REVOLUTE, p.JOINT_PRISMATIC)
        np.testing.assert_allclose(hip[8:10], robot.hip_limits[leg], atol=1e-9)
        np.testing.assert_allclose(knee[8:10], robot.knee_limits[leg], atol=1e-9)
        np.testing.assert_allclose(toe[8:10], [0.0, robot.toe_stroke / 1000], atol=1e-12)
    assert "<capsule" in robot_urdf(robot) and "<box" in robot_urdf(robot)


def test_pybullet_fk_matches_analytic(robot, pb_checker) -> None:
    p = pybullet_module()
    pb_checker.set_base([100.0, -50.0], 0.7)
    q = [1.9, -1.3]
    lf = LEG_INDEX["lf"]
    for j, v in zip((0, 1, 2), (*q, robot.toe_hold_extension / 1000), strict=True):
        p.resetJointState(pb_checker.body, j, v, physicsClientId=pb_checker.cid)
    tip = p.getLinkState(
        pb_checker.body, 2, computeForwardKinematics=True, physicsClientId=pb_checker.cid
    )[4]
    expect = to_world(leg_fk(robot, lf, q)[1], np.array([100.0, -50.0]), 0.7)
    np.testing.assert_allclose(np.array(tip[:2]) * 1000, expect, atol=1e-6)
    assert math.isclose(tip[2] * 1000, -robot.toe_insertion_depth, abs_tol=1e-6)


def test_pybullet_constructed_failures(robot, pb_checker) -> None:
    assert pb_checker.check([0.0, 0.0], 0.0, robot.nominal_feet).feasible
    res = pb_checker.check([0.0, 0.0], 0.0, crossing_feet(robot))
    assert (res.feasible, res.leg, res.code) == (False, "lf", Failure.LEG_COLLISION)
    feet = robot.nominal_feet.copy()
    feet[LEG_INDEX["rf"]] = robot.hips[LEG_INDEX["rf"]] + [400.0, 0.0]
    res = pb_checker.check([0.0, 0.0], 0.0, feet)
    assert (res.leg, res.code) == ("rf", Failure.UNREACHABLE)
    feet = robot.nominal_feet.copy()
    feet[LEG_INDEX["rb"]] = leg_fk(robot, LEG_INDEX["rb"], [-0.3, -1.5])[1]
    res = pb_checker.check([0.0, 0.0], 0.0, feet)
    assert (res.leg, res.code) == ("rb", Failure.JOINT_LIMIT)
    knee_lf = leg_fk(robot, 0, np.radians([97.3683, -107.1744]))[0]
    with PyBulletStanceChecker(robot, keepouts(circles=[[*knee_lf, 10.0]])) as pb:
        res = pb.check([0.0, 0.0], 0.0, robot.nominal_feet)
    assert (res.leg, res.code, res.reason) == ("lf", Failure.KEEP_OUT, "keep-out")
    wide = variant(**{"base.half_size": [120.0, 200.0]})
    with PyBulletStanceChecker(wide) as pb:
        res = pb.check([0.0, 0.0], 0.0, wide.nominal_feet)
    assert (res.leg, res.code) == ("lf", Failure.BODY_COLLISION)


def random_stances(robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Realistic stances: feet around nominal within 1.1x the design reach (3 pitches), the
    base jittered around the pose the feet were laid out from, any yaw, anywhere on a patch."""
    rng = np.random.default_rng(seed)
    reach = 3 * P_CPR1000 * 1.1
    ang = rng.uniform(0, 2 * np.pi, (n, 4))
    rad = reach * np.sqrt(rng.uniform(0, 1, (n, 4)))
    feet_b = robot.nominal_feet + np.stack([rad * np.cos(ang), rad * np.sin(ang)], -1)
    layout = rng.uniform(-600, 600, (n, 2))
    yaw = rng.uniform(-np.pi, np.pi, n)
    feet_w = to_world(feet_b, layout[:, None], yaw[:, None])
    base = layout + rng.normal(0, 15.0, (n, 2))
    return base, yaw, feet_w


def patch_keepouts(seed: int = 11) -> object:
    """Keep-out zones scattered over the 1.2 m patch the random stances are drawn on."""
    rng = np.random.default_rng(seed)
    c = np.column_stack([rng.uniform(-700, 700, (12, 2)), rng.uniform(8, 30, 12)])
    lo = rng.uniform(-700, 700, (5, 2))
    r = np.column_stack([lo, lo + rng.uniform(10, 60, (5, 2))])
    return keepouts(circles=c, rects=r)


def test_agreement_with_pybullet_on_10000_stances(robot) -> None:
    n = 10_000
    base, yaw, feet = random_stances(robot, n, seed=2024)
    ko = patch_keepouts()
    t0 = time.perf_counter()
    rep = StanceChecker(robot, ko).check(base, yaw, feet)  # the hot path, default margins
    t_an = time.perf_counter() - t0
    exact = StanceChecker(robot, ko, margin_mm=0.0, margin_rad=0.0).check(base, yaw, feet)
    t0 = time.perf_counter()
    with PyBulletStanceChecker(robot, ko) as pb:
        res = [pb.check(base[i], yaw[i], feet[i]) for i in range(n)]
    t_pb = time.perf_counter() - t0
    pb_ok = np.array([r.feasible for r in res])
    pb_code = np.array([int(r.code) for r in res])
    agree = float(np.mean(rep.ok == pb_ok))
    code_agree = float(np.mean(rep.first_failure()[1] == pb_code))
    agree_exact = float(np.mean(exact.ok == pb_ok))
    code_agree_exact = float(np.mean(exact.first_failure()[1] == pb_code))
    counts = {f.name: int(np.sum(pb_code == f)) for f in Failure}
    print(
        f"\nanalytic vs PyBullet on {n} stances: feasibility agreement {agree:.2%} "
        f"(failure code {code_agree:.2%}) with the default margins, {agree_exact:.2%} "
        f"(code {code_agree_exact:.2%}) with margins 0; feasible share {pb_ok.mean():.1%}; "
        f"PyBullet codes {counts}; analytic {t_an * 1e3:.0f} ms batched, PyBullet {t_pb:.1f} s"
    )
    # The boundary is exercised: a good share on each side and several failure kinds.
    assert 0.2 < pb_ok.mean() < 0.8
    assert counts["UNREACHABLE"] > 0 and counts["JOINT_LIMIT"] > 0
    assert counts["KEEP_OUT"] > 0 and counts["LEG_COLLISION"] > 0
    assert agree >= 0.995
    assert code_agree >= 0.995
    # Same model, no margins: the two methods decide the same predicate.
    assert agree_exact >= 0.995 and code_agree_exact >= 0.995
    # The margins make the fast path conservative: what it accepts, PyBullet accepts.
    assert np.all(pb_ok[rep.ok])
