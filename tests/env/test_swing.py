"""The swing test of the landability rule (:mod:`tubeclimb.env.swing`): a foot-point whose
swing passes through a keep-out zone is not landable, both routes agree on it, and plans made
by the environment's rules near keep-outs pass the PyBullet plan validator.

The expectations come from elsewhere: the PyBullet checker (not the analytic one the rule
uses), the plan builder's joints with the validator's interpolation, and the validator itself.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pytest
from env_helpers import random_states

from tubeclimb.config.plate import CircleKeepOut
from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.reasons import Reason
from tubeclimb.env.swing import SWING_SAMPLES, swing_links, swing_stances
from tubeclimb.env.world import World
from tubeclimb.geometry import point_segment_distance
from tubeclimb.mission.builder import stance_joints
from tubeclimb.mission.play import env_builder, env_settings, play_episode
from tubeclimb.mission.validate import validate_plan
from tubeclimb.robot.kinematics import leg_fk, stance_links
from tubeclimb.robot.pybullet_check import PyBulletStanceChecker
from tubeclimb.robot.stance import StanceChecker

ReferenceWorld = Callable[[TubeClimbEnv], World]
SWING = int(Reason.SWING_COLLIDES)


@pytest.fixture(scope="module")
def hot_env() -> TubeClimbEnv:
    """The CPR1000 hot-half task with its circle and rectangle keep-outs."""
    return TubeClimbEnv("cpr1000_hot_legs")


_states = random_states


def _near_circle(env: TubeClimbEnv, seed: int) -> tuple[EpisodeSpec, np.random.Generator]:
    """An episode starting 40-200 mm outside the task's circle keep-out, its goal 250 mm
    along the circle's tangent (so the walk skirts the zone), drawn from ``seed``; and the
    generator, to draw the walk's actions on from."""
    rng = np.random.default_rng(seed)
    cx, cy, r = env.world.plate.keepouts.circles[0]
    ang, d = rng.uniform(-np.pi, np.pi), r + rng.uniform(40.0, 200.0)
    stance = env.world.sampler.stance_at(
        np.array([cx + d * np.cos(ang), cy + d * np.sin(ang)]), env.world.plate
    )
    assert stance is not None, f"seed {seed}: no start stance there"
    base, feet = stance
    tangent = np.array([-np.sin(ang), np.cos(ang)]) * (1.0 if rng.random() < 0.5 else -1.0)
    return EpisodeSpec(base, feet, base + 250.0 * tangent), rng


def _link_distance(links: np.ndarray, point: np.ndarray) -> float:
    """Distance (mm) from ``point`` to the link centre lines of a stance (4, 3, 2)."""
    return float(
        np.min(
            point_segment_distance(point, links[:, :-1].reshape(-1, 2), links[:, 1:].reshape(-1, 2))
        )
    )


def test_samples_are_the_validators(tiny_env: TubeClimbEnv) -> None:
    """The rule's samples are the validator's: plan settings carry the same count, and the
    foot positions follow from the plan builder's keyframe joints interpolated as
    ``PlanReplay.swing`` does."""
    env = tiny_env
    assert env_settings(env).swing_samples == SWING_SAMPLES
    env.reset(seed=3)
    st, table = env.state, env.landing_table
    base, swing = st["base"], st["swing"]
    feet = env.lattice.to_xy(st["feet_ij"])
    idx = np.flatnonzero(table.mask)
    ends = env.lattice.to_xy(table.targets_ij[idx])
    got = swing_links(env.world.robot, swing, base, env.yaw, feet[swing], ends)[1]
    assert got.shape == (len(idx), SWING_SAMPLES, 2)
    q0 = stance_joints(env.world.robot, base, env.yaw, feet)[swing]
    for row, end in enumerate(ends):
        landed = feet.copy()
        landed[swing] = end
        q1 = stance_joints(env.world.robot, base, env.yaw, landed)[swing]
        for s in range(1, SWING_SAMPLES + 1):
            q = q0 + (q1 - q0) * s / (SWING_SAMPLES + 1)
            _, foot_b = leg_fk(env.world.robot, swing, q)
            c, sn = np.cos(env.yaw), np.sin(env.yaw)
            foot = base + np.array([c * foot_b[0] - sn * foot_b[1], sn * foot_b[0] + c * foot_b[1]])
            np.testing.assert_allclose(got[row, s - 1], foot, rtol=0, atol=1e-9)
    # A swing that does not move has all its samples on its hole.
    still = swing_links(env.world.robot, swing, base, env.yaw, feet[swing], feet[swing][None])[1]
    np.testing.assert_allclose(still[0], np.repeat(feet[swing][None], SWING_SAMPLES, 0), atol=1e-9)


def _swing_through_a_zone(env: TubeClimbEnv) -> Iterator[tuple[tuple, int, np.ndarray]]:
    """(state, landable action, point) with the point on the swing foot at the middle sample,
    at least 25 mm from every link of the stances before and after the swing (so a 2 mm
    zone there leaves both alone): the longest swings first."""
    robot, yaw = env.world.robot, env.yaw
    for state in _states(env, 60, seed=11):
        plate, base, feet_ij, swing, goal = state
        table = env.oracle.evaluate(plate, base, feet_ij, swing, goal)
        feet = env.lattice.to_xy(feet_ij)
        idx = np.flatnonzero(table.mask)
        ends = env.lattice.to_xy(table.targets_ij[idx])
        order = np.argsort(-np.hypot(*(ends - feet[swing]).T))
        samples = swing_links(robot, swing, base, yaw, feet[swing], ends)[1]
        before = stance_links(robot, base, yaw, feet)
        for k in order:
            point = samples[k, SWING_SAMPLES // 2]
            landed = feet.copy()
            landed[swing] = ends[k]
            after = stance_links(robot, base, yaw, landed)
            if min(_link_distance(before, point), _link_distance(after, point)) >= 25.0:
                yield state, int(idx[k]), point


def test_a_swing_through_a_keepout_is_not_landable(
    tiny_env: TubeClimbEnv, reference_world: ReferenceWorld
) -> None:
    """A 2 mm zone on the path of a swing foot, clear of both end stances: PyBullet accepts the
    landing stance but not the swing; the foot-point, landable without the zone, is rejected
    with SWING_COLLIDES on both routes."""
    env = tiny_env
    state, a, point = next(_swing_through_a_zone(env))
    plate, base, feet_ij, swing, goal = state
    assert env.oracle.evaluate(*state).mask[a]  # without the zone: landable
    zone = CircleKeepOut(kind="circle", center=(float(point[0]), float(point[1])), radius=2.0)
    task = env.task.model_copy(
        update={"plate": env.task.plate.model_copy(update={"keepouts": (zone,)})}
    )
    ko_env = TubeClimbEnv(task)
    ko_plate = ko_env.world.plate
    feet = env.lattice.to_xy(feet_ij)
    landed = feet.copy()
    landed[swing] = env.lattice.to_xy(feet_ij[swing] + env.oracle.offsets[a])
    samples = swing_links(env.world.robot, swing, base, env.yaw, feet[swing], landed[swing][None])[
        1
    ]
    pb = PyBulletStanceChecker(env.world.robot, ko_plate.keepouts)
    try:
        assert pb.check(base, env.yaw, feet).feasible
        assert pb.check(base, env.yaw, landed).feasible
        verdicts = [pb.check(base, env.yaw, f) for f in swing_stances(feet, swing, samples)[0]]
    finally:
        pb.close()
    assert not all(v.feasible for v in verdicts)
    assert any(v.reason == "keep-out" for v in verdicts), [v.reason for v in verdicts]
    for oracle in (ko_env.oracle, reference_world(ko_env).oracle):
        table = oracle.evaluate(ko_plate, base, feet_ij, swing, goal)
        assert table.reasons[a] == SWING, Reason(int(table.reasons[a]))
        assert not table.mask[a]


def test_routes_agree_near_keepouts(hot_env: TubeClimbEnv, reference_world: ReferenceWorld) -> None:
    """Compiled and reference routes give the same tables on states of episodes skirting the
    circle keep-out and of drawn episodes, with the memo off and on (the memo must not carry
    a table the swing test changed); the swing test does reject actions there."""
    env = hot_env
    states = []
    for seed in (1, 12, 34):
        spec, rng = _near_circle(env, seed)
        env.reset(options={"episode": spec})
        for _ in range(16):
            st = env.state
            states.append((st["plate"], st["base"], st["feet_ij"], st["swing"], st["goal"]))
            if env.landing_table.n_landable == 0:
                break
            _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(env.action_masks()))))
            if term or trunc:
                break
    states += _states(env, 20, seed=7)
    oracle, ref_oracle = env.oracle, reference_world(env).oracle
    saved = [(o, o.use_memo, o.memo) for o in (oracle, ref_oracle)]
    try:
        oracle.use_memo = ref_oracle.use_memo = False
        compiled = [oracle.evaluate(*s) for s in states]
        reference = [ref_oracle.evaluate(*s) for s in states]
        oracle.use_memo = ref_oracle.use_memo = True
        oracle.memo, ref_oracle.memo = {}, {}
        memo = [oracle.evaluate(*s) for s in states + states]
    finally:
        for o, use_memo, store in saved:
            o.use_memo, o.memo = use_memo, store
    for got, ref, again, hit in zip(compiled, reference, memo, memo[len(states) :], strict=False):
        for table in (got, again, hit):
            np.testing.assert_array_equal(table.reasons, ref.reasons)
            np.testing.assert_allclose(table.base_target, ref.base_target, rtol=0, atol=1e-9)
    rejected = sum(int(np.sum(t.reasons == SWING)) for t in reference)
    assert rejected > 0


def test_swing_rejections_fail_in_pybullet(hot_env: TubeClimbEnv) -> None:
    """Near the circle keep-out, a foot-point rejected for its swing has a swing sample that
    PyBullet rejects too, and a landable one none (the analytic checker is the stricter)."""
    env = hot_env
    robot, yaw = env.world.robot, env.yaw
    pb = env.world.pybullet_checker()
    spec, rng = _near_circle(env, 1)
    env.reset(options={"episode": spec})
    rejected = landable = 0
    for _ in range(16):
        st, table = env.state, env.landing_table
        feet = env.lattice.to_xy(st["feet_ij"])
        for reason, cap in ((SWING, 6), (0, 6)):
            pool = np.flatnonzero(table.reasons == reason)[:cap]
            ends = env.lattice.to_xy(table.targets_ij[pool])
            pts = swing_links(robot, st["swing"], st["base"], yaw, feet[st["swing"]], ends)[1]
            for stances in swing_stances(feet, st["swing"], pts):
                ok = all(pb.check(st["base"], yaw, f).feasible for f in stances)
                assert ok == (reason == 0)
                rejected, landable = rejected + (reason == SWING), landable + (reason == 0)
        if table.n_landable == 0:
            break
        _, _, term, trunc, _ = env.step(int(rng.choice(np.flatnonzero(table.mask))))
        if term or trunc:
            break
    assert rejected > 0 and landable > 0


@pytest.mark.parametrize("seed", [1, 34, 39])
def test_plans_near_a_keepout_pass_the_validator(hot_env: TubeClimbEnv, seed: int) -> None:
    """Random masked walks skirting the circle keep-out, made into plans, pass the PyBullet
    plan validator (its swing samples included). With the landing stance as the only test
    these walks swung a leg through the zone (seed 39: 'during the swing (sample 1): rb:
    keep-out'); here the swing test removes actions along each of them."""
    env = hot_env
    spec, rng = _near_circle(env, seed)
    rejected = [0]

    def policy(env: TubeClimbEnv, obs: object) -> int:
        table = env.landing_table
        rejected[0] += int(np.sum(table.reasons == SWING))
        return int(rng.choice(np.flatnonzero(table.mask)))

    stances, _ = play_episode(env, policy, {"episode": spec}, max_steps=25)
    rejected[0] += int(np.sum(env.landing_table.reasons == SWING))
    assert len(stances) >= 8
    assert rejected[0] > 0
    result = validate_plan(env_builder(env).build(stances))
    assert result.ok, result.violation


@pytest.mark.parametrize("fixture", ["tiny_env", "default_env"])
def test_swings_clear_without_keepouts(fixture: str, request: pytest.FixtureRequest) -> None:
    """What lets the swing test check keep-out zones only: away from any zone, the swings of
    landable foot-points pass the analytic checker as whole stances (no self-collision in
    mid-swing), on random states of keep-out-free tasks."""
    env: TubeClimbEnv = request.getfixturevalue(fixture)
    robot, yaw = env.world.robot, env.yaw
    checker = StanceChecker(robot)
    swings = 0
    for plate, base, feet_ij, swing, goal in _states(env, 120, seed=23):
        table = env.oracle.evaluate(plate, base, feet_ij, swing, goal)
        idx = np.flatnonzero(table.mask)
        if not len(idx):
            continue
        feet = env.lattice.to_xy(feet_ij)
        ends = env.lattice.to_xy(table.targets_ij[idx])
        pts = swing_links(robot, swing, base, yaw, feet[swing], ends)[1]
        stances = swing_stances(feet, swing, pts).reshape(-1, 4, 2)
        assert checker.check(np.broadcast_to(base, (len(stances), 2)), yaw, stances).ok.all()
        swings += len(idx)
    assert swings > 1000
