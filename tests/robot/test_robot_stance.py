"""Analytic stance checker: constructed failures get the right code; batch = single calls."""

from __future__ import annotations

import math

import numpy as np
from robot_testing import keepouts, variant

from tubeclimb.geometry import to_world
from tubeclimb.robot import LEG_INDEX, Failure, StanceChecker, leg_fk

LF, RF, RB, LB = (LEG_INDEX[n] for n in ("lf", "rf", "rb", "lb"))


def crossing_feet(robot) -> np.ndarray:
    """Nominal stance except lf and lb reaching toward each other until their upper links cross.

    lf's hip is at (80, 65): with q1 = 2.25 rad (129 deg) its knee is at x = 80 + 140 cos(2.25)
    = -8.9 mm, past the mirror-image lb knee at +8.9 mm, so the two upper links intersect.
    Both poses are inside the joint limits.
    """
    feet = robot.nominal_feet.copy()
    feet[LF] = leg_fk(robot, LF, [2.25, -1.2])[1]
    feet[LB] = leg_fk(robot, LB, [math.pi - 2.25, 1.2])[1]
    return feet


def test_nominal_stance_ok_at_any_pose(robot) -> None:
    checker = StanceChecker(robot)
    for base, yaw in (([0.0, 0.0], 0.0), ([500.0, -300.0], 1.1), ([-40.0, 7.0], -2.9)):
        feet = to_world(robot.nominal_feet, np.asarray(base), yaw)
        rep = checker.check(np.asarray(base), yaw, feet)
        assert rep.ok.tolist() == [True]
        assert np.all(rep.codes == Failure.OK)


def test_constructed_leg_collision(robot) -> None:
    feet = crossing_feet(robot)
    rep = StanceChecker(robot).check(np.zeros(2), 0.0, feet)
    assert not rep.ok[0]
    assert rep.codes[0].tolist() == [
        Failure.LEG_COLLISION,
        Failure.OK,
        Failure.OK,
        Failure.LEG_COLLISION,
    ]
    leg, code = rep.first_failure()
    assert (leg[0], code[0]) == (LF, Failure.LEG_COLLISION)


def test_constructed_keepout_collisions(robot) -> None:
    # Nominal lf knee: q = (97.37, -107.17) deg -> knee (62.0, 203.8); a 10 mm zone there.
    q_lf = np.radians([97.3683, -107.1744])
    knee_lf = leg_fk(robot, LF, q_lf)[0]
    # A box over the middle of rb's lower link.
    q_rb = np.radians([-82.6317, -107.1744])
    knee_rb, foot_rb = leg_fk(robot, RB, q_rb)
    mid = (knee_rb + foot_rb) / 2
    box = [mid[0] - 5, mid[1] - 5, mid[0] + 5, mid[1] + 5]
    ko = keepouts(circles=[[*knee_lf, 10.0]], rects=[box])
    rep = StanceChecker(robot, ko).check(np.zeros(2), 0.0, robot.nominal_feet)
    assert rep.codes[0].tolist() == [Failure.KEEP_OUT, Failure.OK, Failure.KEEP_OUT, Failure.OK]
    # Moved away by 30 mm (> 10 + 8 mm clearance), the circle no longer touches anything.
    ko_far = keepouts(circles=[[knee_lf[0] - 30.0, knee_lf[1] + 30.0, 10.0]])
    assert StanceChecker(robot, ko_far).check(np.zeros(2), 0.0, robot.nominal_feet).ok[0]


def test_constructed_body_collision() -> None:
    # A base 400 mm wide covers the hips and the lower links of the nominal stance.
    wide = variant(**{"base.half_size": [120.0, 200.0]})
    rep = StanceChecker(wide).check(np.zeros(2), 0.0, wide.nominal_feet)
    assert np.all(rep.codes[0] == Failure.BODY_COLLISION)


def test_unreachable_and_joint_limit_codes(robot) -> None:
    feet = robot.nominal_feet.copy()
    feet[RF] = robot.hips[RF] + [400.0, 0.0]  # beyond 280 mm: unreachable
    feet[RB] = leg_fk(robot, RB, [-0.3, -1.5])[1]  # hip below -43 deg: limit
    rep = StanceChecker(robot).check(np.zeros(2), 0.0, feet)
    assert rep.codes[0].tolist() == [
        Failure.OK,
        Failure.UNREACHABLE,
        Failure.JOINT_LIMIT,
        Failure.OK,
    ]


def test_batch_equals_single_and_legs_ok(robot) -> None:
    rng = np.random.default_rng(5)
    checker = StanceChecker(robot, keepouts(circles=[[150.0, 250.0, 30.0]]))
    feet_world = robot.nominal_feet + rng.normal(0, 30, (4, 2))
    bases = rng.normal(0, 40, (300, 2))
    yaws = rng.normal(0, 0.2, 300)
    rep = checker.check(bases, yaws, feet_world)
    assert 0.05 < rep.ok.mean() < 0.95  # the sample straddles the boundary
    for i in range(0, 300, 37):
        single = checker.check(bases[i], yaws[i], feet_world)
        assert single.codes[0].tolist() == rep.codes[i].tolist()
    np.testing.assert_array_equal(checker.legs_ok(bases, yaws, feet_world), rep.ok)
    # Support legs only: no worse than all four, and equal to per-leg codes when no leg-leg
    # collision is involved.
    support = checker.legs_ok(bases, yaws, feet_world, legs=(LF, RF, RB))
    assert np.all(support >= rep.ok)
    no_pairs = ~np.any(rep.codes == Failure.LEG_COLLISION, axis=1)
    expect = np.all(rep.codes[:, [LF, RF, RB]] == Failure.OK, axis=1)
    np.testing.assert_array_equal(support[no_pairs], expect[no_pairs])


def test_hip_on_body_link_is_exempt(robot) -> None:
    # Reference hips sit at |y| = 65 mm, 10 mm outside the 55 mm half-width: more than the 8 mm
    # link radius, so no hip counts as mounted. Widening the body to 60 mm leaves a 5 mm gap:
    # every link 1 then touches the body at its hip, which must not count as a collision.
    assert robot.hip_on_body.tolist() == [False] * 4
    mounted = variant(**{"base.half_size": [110.0, 60.0]})
    assert mounted.hip_on_body.tolist() == [True] * 4
    rep = StanceChecker(mounted).check(np.zeros(2), 0.0, mounted.nominal_feet)
    assert rep.codes[0].tolist() == [Failure.OK] * 4
