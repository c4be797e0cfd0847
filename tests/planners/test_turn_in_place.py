"""Turning in place: 90 deg on a square plate, 60 deg on a triangular one, checked pose by pose.

Every stance of the plan is re-checked here, independently of the planner's bookkeeping: the
analytic stance checker on every pose (rotation increments, base-shift samples, landings), the
support triangle of the three holding feet during every swing (signed distance computed here
from the triangle), holes free and never taken twice, no jumps between events, and the PyBullet
checker on the keyframes (each landing and the end of each rotation).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.env import TubeClimbEnv
from tubeclimb.planners.turn_in_place import FootMove, Rotate, Shift, plan_turn


def _triangle_margin(p: np.ndarray, tri: np.ndarray) -> float:
    """Signed distance of ``p`` inside triangle ``tri`` (3, 2): min over the edges."""
    area = np.cross(tri[1] - tri[0], tri[2] - tri[0])
    d = []
    for a in range(3):
        e = tri[(a + 1) % 3] - tri[a]
        d.append(np.sign(area) * np.cross(e, p - tri[a]) / np.linalg.norm(e))
    return float(min(d))


def _check_plan(env: TubeClimbEnv, start: dict, target: float) -> None:
    world = env.world
    lat = world.plate.lattice
    plan = plan_turn(world, start["base"], 0.0, start["feet_ij"], target)
    assert plan.ok, plan.reason
    assert plan.yaw == pytest.approx(target, abs=1e-12)
    assert plan.foot_moves > 0  # the turn is beyond what the legs allow without stepping
    poses = plan.poses()
    # Continuity: consecutive poses differ by at most one increment or one shift sample.
    for (b0, y0, f0), (b1, y1, f1) in zip(poses, poses[1:], strict=False):
        assert abs(y1 - y0) <= math.radians(2.0) + 1e-9
        assert np.hypot(*(b1 - b0)) <= world.planner.trajectory_step + 1e-9
        assert (f0 != f1).any(axis=1).sum() <= 1
    bases = np.array([p[0] for p in poses])
    yaws = np.array([p[1] for p in poses])
    feet_xy = np.array([lat.to_xy(p[2]) for p in poses])
    rep = world.checker.check(bases, yaws, feet_xy)
    assert rep.ok.all(), f"{(~rep.ok).sum()} poses fail the stance checker"
    threshold = env.task.stability_threshold_mm
    for base, move, feet in plan.swings():
        assert world.plate.is_free(move.to_ij[None])[0]
        others = np.delete(feet, move.leg, axis=0)
        assert not (others == move.to_ij).all(axis=1).any(), "two feet in one hole"
        margin = _triangle_margin(base, lat.to_xy(others))
        assert margin >= threshold - 1e-6, f"swing of leg {move.leg}: margin {margin:.2f} mm"
    # Keyframes in PyBullet: every landing and the end of every rotation.
    pb = world.pybullet_checker()
    feet = np.array(start["feet_ij"])
    base = np.asarray(start["base"], float)
    for e in plan.events:
        if isinstance(e, FootMove):
            feet = feet.copy()
            feet[e.leg] = e.to_ij
            res = pb.check(base, e.yaw, lat.to_xy(feet))
        elif isinstance(e, Shift):
            base = e.end
            res = pb.check(base, e.yaw, lat.to_xy(feet))
        else:
            assert isinstance(e, Rotate)
            base = e.base
            res = pb.check(base, float(e.yaws[-1]), lat.to_xy(feet))
        assert res.feasible, res.reason


def test_turn_90_on_square_plate() -> None:
    env = TubeClimbEnv("square_patch")
    env.reset(seed=0)
    _check_plan(env, env.state, math.pi / 2)


def test_turn_60_on_triangular_plate() -> None:
    env = TubeClimbEnv("triangular_patch")
    env.reset(seed=0)
    _check_plan(env, env.state, math.pi / 3)


def test_impossible_turn_gives_a_reason() -> None:
    """With every other hole plugged around the robot no foot can be re-placed."""
    env = TubeClimbEnv("square_patch")
    env.reset(seed=0)
    st = env.state
    plate = env.world.plate
    holes = plate.all_holes()
    keep = {tuple(f) for f in st["feet_ij"].tolist()}
    plugged = np.array([h for h in holes.tolist() if tuple(h) not in keep])
    blocked = plate.with_plugged(plugged)
    plan = plan_turn(
        blocked,
        st["base"],
        0.0,
        st["feet_ij"],
        math.pi / 2,
        robot=env.world.robot,
        checker=env.world.checker,
    )
    assert not plan.ok
    assert "no foot re-placement" in plan.reason and "deg" in plan.reason
    assert 0.0 < plan.yaw < math.pi / 2  # it turned as far as the legs allow, then stopped
