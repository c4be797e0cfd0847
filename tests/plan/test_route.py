"""The whole planner: turns in place joined into plans, a two-turn path, the exact fallback.

Every plan here is replayed by the PyBullet validator (not the analytic checker that made it),
so a clean verdict is a second method's agreement, not the planner grading itself.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from plan_helpers import plan_exact

from tubeclimb.env import TubeClimbEnv
from tubeclimb.mission.builder import Stance
from tubeclimb.mission.gait import PlanFailed, SearchGait
from tubeclimb.mission.play import env_builder
from tubeclimb.mission.route import Gait, RoutePlanner, plate_config, turn_stances
from tubeclimb.mission.schema import BaseRotation, FootSwing
from tubeclimb.mission.validate import validate_plan
from tubeclimb.planners.turn_in_place import plan_turn

PLATE = """\
name: route_test_patch
lattice: {kind: square, pitch: 27.43}
hole_diameter: 16.87
tube_od: 19.05
outline: {kind: patch, rows: 30, columns: 30}
"""


@pytest.fixture(scope="module")
def plate_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("route") / "plate.yaml"
    path.write_text(PLATE, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "task, angle", [("square_patch", math.pi / 2), ("triangular_patch", math.pi / 3)]
)
def test_turn_in_place_validates_clean(task: str, angle: float) -> None:
    """A 90 deg turn on square pitch and 60 deg on triangular, as plan events, pass PyBullet."""
    env = TubeClimbEnv(task)
    env.reset(seed=0)
    st = env.state
    turn = plan_turn(env.world, st["base"], 0.0, st["feet_ij"], angle)
    assert turn.ok, turn.reason
    stances = [Stance(st["base"], 0.0, st["feet_ij"]), *turn_stances(turn)]
    plan = env_builder(env).build(stances)
    result = validate_plan(plan)
    assert result.ok, result.violation
    assert plan.summary.turned_rad == pytest.approx(angle, abs=1e-9)
    assert plan.events[-1].keyframe.pose.yaw == pytest.approx(angle, abs=1e-12)
    assert sum(isinstance(e, FootSwing) for e in plan.events) == turn.foot_moves > 0


def test_two_turn_path_planned_and_validated(
    plate_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "plan.json"
    path = "250,260;370,260;370,380;250,380"  # +90 deg, then +90 deg again
    plan = plan_exact(plate_file, path, out, capsys)
    route = plan.route
    assert route is not None and len(route.path) == 4
    # Each segment's legs end where the path says, within the env's success tolerance (10 mm).
    end = plan.events[-1].keyframe.pose
    assert math.hypot(end.x - 250.0, end.y - 380.0) <= 10.0 + 1e-9
    assert {leg.segment for leg in route.legs} == {1, 2, 3}
    # The robot turned at the corners (TOPSIS may also keep a heading and walk sideways, but
    # over two 90 deg corners it must have turned at least once), with rotation events.
    assert route.turns and any(isinstance(e, BaseRotation) for e in plan.events)
    yaws = [t.to_yaw for t in route.turns]
    assert all(abs(math.remainder(y, math.pi / 2)) < 1e-9 for y in yaws)  # lattice directions
    assert sum(leg.foot_moves for leg in route.legs) + sum(t.foot_moves for t in route.turns) == (
        plan.summary.foot_moves
    )


def _worst_policy(env: Any, obs: Any) -> int:
    """The landable action whose base target is farthest from the goal: never gets there."""
    table = env.landing_table
    dist = np.hypot(*(np.asarray(table.base_target, float) - env.state["goal"]).T)
    return int(np.argmax(np.where(np.asarray(table.action_mask(), bool), dist, -np.inf)))


def test_exact_takes_over_a_leg_the_policy_gives_up(plate_file: Path) -> None:
    cfg = plate_config(str(plate_file), None)
    points = np.array([[250.0, 260.0], [370.0, 260.0]])
    planner = RoutePlanner(cfg, Gait(SearchGait("exact"), _worst_policy, None, True))
    plan = planner.plan(points)
    assert validate_plan(plan).ok
    assert plan.route is not None
    (leg,) = plan.route.legs
    assert leg.gait == "exact" and leg.fallback_reason is not None
    # Without the fallback the same leg fails, in one line naming the leg and the position.
    alone = RoutePlanner(cfg, Gait(SearchGait("exact"), _worst_policy, None, False))
    with pytest.raises(PlanFailed) as info:
        alone.plan(points)
    text = str(info.value)
    assert "\n" not in text and text.startswith("leg 1 of 1 (segment 1): stopped at (")


def test_yaw_beyond_two_pi_makes_no_spurious_full_turn(
    plate_file: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """After turns the same way the plan's yaw leaves [-2 pi, 2 pi] while the environment keeps
    its own yaw 2 pi k away: the legs must follow the plan's yaw, not rotate by 2 pi."""
    planner = RoutePlanner(plate_config(str(plate_file), None), Gait(SearchGait("exact")))
    start = planner.start

    def wound(first: Any) -> tuple:
        base, yaw, feet = start(first)
        return base, yaw + 2.0 * math.pi, feet  # the same heading, one full turn later

    monkeypatch.setattr(planner, "start", wound)
    plan = planner.plan(np.array([[330.0, 250.0], [330.0, 360.0]]))  # along +y: yaw pi / 2
    assert plan.events and not any(isinstance(e, BaseRotation) for e in plan.events)
    assert plan.events[-1].keyframe.pose.yaw == pytest.approx(2.5 * math.pi)
    assert validate_plan(plan).ok


def test_turn_swings_clear_keepouts(monkeypatch: pytest.MonkeyPatch) -> None:
    """Near a keep-out a turn's foot re-placements are chosen among swings that clear it: the
    swing rule rejected some, none of the rejected ones was chosen, and the turns validate clean
    in PyBullet."""
    import tubeclimb.planners.turn_in_place as tip

    rejected: set[tuple] = set()
    real = tip.swing_clear

    def key(leg: int, base: Any, yaw: float, start: Any, end: Any) -> tuple:
        return (leg, *np.round(np.concatenate([base, [yaw], start, end]), 6).tolist())

    def spy(checker: Any, robot: Any, base: Any, yaw: float, feet_xy: Any, leg: int, ends: Any):
        ok = real(checker, robot, base, yaw, feet_xy, leg, ends)
        rejected.update(key(leg, base, yaw, feet_xy[leg], end) for end in ends[~ok])
        return ok

    monkeypatch.setattr(tip, "swing_clear", spy)
    env = TubeClimbEnv("cpr1000_hot_legs")  # circle keep-out of radius 120 mm at (411.45, 713.18)
    env.reset(seed=0)  # the plate of the plan (a plugging map: the same for every episode)
    world = env.world
    checked = 0
    for dx, dy in ((-411.45, 0.0), (0.0, -400.0), (400.0, 0.0), (0.0, 400.0)):
        found = world.sampler.stance_at(np.array([411.45 + dx, 713.18 + dy]), world.plate)
        if found is None:
            continue
        base, feet = found
        turn = plan_turn(world, base, 0.0, feet, math.pi / 2)
        lat = world.plate.lattice
        for at, move, _ in turn.swings():
            swing = key(move.leg, at, move.yaw, lat.to_xy(move.from_ij), lat.to_xy(move.to_ij))
            assert swing not in rejected, f"leg {move.leg} swings where the rule said no"
        if not turn.ok:
            continue
        plan = env_builder(env).build([Stance(base, 0.0, feet), *turn_stances(turn)])
        result = validate_plan(plan)
        assert result.ok, result.violation
        checked += 1
    assert checked >= 2
    assert rejected, "no swing came near the keep-out: the test does not test the rule"
