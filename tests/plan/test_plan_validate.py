"""``validate`` on a clean plan and on hand-broken ones: the right reason at the right event.

Every broken plan is a small, deliberate change of the clean motion (its stances or its JSON),
so the event where the plan first goes wrong is known before validating.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from tubeclimb.cli import main
from tubeclimb.config.base import ConfigError
from tubeclimb.config.plate import PlateConfig
from tubeclimb.geometry import to_base
from tubeclimb.mission.builder import PlanBuilder, Stance
from tubeclimb.mission.io import save_plan
from tubeclimb.mission.schema import Plan
from tubeclimb.mission.validate import validate_plan
from tubeclimb.plate.build import build_plate
from tubeclimb.robot.kinematics import leg_ik


def swings(plan: Plan) -> list[int]:
    """Event indices of the foot swings; swing n is the move into stance n + 1."""
    return [i for i, e in enumerate(plan.events) if e.kind == "foot_swing"]


def moved_leg(a: Stance, b: Stance) -> int:
    changed = np.flatnonzero(np.any(a.feet_ij != b.feet_ij, axis=1))
    assert len(changed) == 1
    return int(changed[0])


def with_foot(stance: Stance, leg: int, ij: np.ndarray) -> Stance:
    feet = stance.feet_ij.copy()
    feet[leg] = ij
    return dataclasses.replace(stance, feet_ij=feet)


def verdict(plan: Plan) -> tuple[int, str]:
    result = validate_plan(plan)
    assert result.violation is not None, "the broken plan was accepted"
    return result.violation.event, result.violation.reason


def test_clean_plan_passes(clean_plan: Plan, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    result = validate_plan(clean_plan)
    assert result.ok, result.violation
    assert result.keyframes == len(clean_plan.events) + 1
    assert result.stances > result.keyframes  # samples in between were checked too
    path = save_plan(clean_plan, tmp_path / "clean.json")
    assert main(["validate", str(path)]) == 0
    out = capsys.readouterr().out
    assert "valid plan" in out and f"{clean_plan.summary.foot_moves} foot moves" in out


def test_summary(clean_plan: Plan, clean_stances: list[Stance]) -> None:
    s = clean_plan.summary
    assert s.foot_moves == len(clean_stances) - 1 == len(swings(clean_plan))
    # The environment's base trajectories are straight segments between the stances.
    pairs = zip(clean_stances[:-1], clean_stances[1:], strict=True)
    path = sum(float(np.hypot(*(b.base - a.base))) for a, b in pairs)
    assert s.distance_mm == pytest.approx(path, rel=1e-9)
    assert s.turns == 0
    # At least the toe cycles: lift and insert the held extension (30 mm) at 20 mm/s per move.
    assert s.duration_s > s.foot_moves * 2 * 30.0 / 20.0


@pytest.mark.parametrize("blocker", ["plugged", "keep-out"])
def test_foot_on_a_blocked_hole(
    clean_plan: Plan,
    clean_stances: list[Stance],
    builder: PlanBuilder,
    tmp_path: Path,
    blocker: str,
) -> None:
    n = 3
    event = swings(clean_plan)[n]
    hole = clean_plan.events[event].to_hole
    earlier = [clean_plan.start, *(e.keyframe for e in clean_plan.events[:event])]
    held = {
        (h.row, h.column)
        for kf in earlier
        for h in (kf.feet.lf, kf.feet.rf, kf.feet.rb, kf.feet.lb)
    }
    assert (hole.row, hole.column) not in held  # so this swing is the first use of the hole
    if blocker == "plugged":
        (tmp_path / "map.csv").write_text(f"row,column\n{hole.row},{hole.column}\n")
        change = {"plugging": {"kind": "map", "csv": "map.csv"}}
        expected = "is plugged"
    else:  # a 5 mm zone on the hole centre: no neighbour and no link of the motion is near
        change = {"keepouts": [{"kind": "circle", "center": [hole.x, hole.y], "radius": 5.0}]}
        expected = "lies in a keep-out zone"
    cfg = PlateConfig.model_validate(dict(clean_plan.plate.config, **change))
    plate = build_plate(cfg, tmp_path)
    blocked = PlanBuilder(
        plate, cfg, tmp_path, builder.robot, builder.robot_ref.path, builder.settings
    ).build(clean_stances)
    index, reason = verdict(blocked)
    assert index == event
    assert expected in reason and f"(row {hole.row}, column {hole.column})" in reason


def test_joint_past_its_limit(
    clean_plan: Plan, clean_stances: list[Stance], builder: PlanBuilder
) -> None:
    n = 2
    before, after = clean_stances[n], clean_stances[n + 1]
    leg = moved_leg(before, after)
    plate, robot = builder.plate, builder.robot
    # A free hole the leg's two links reach, but only with a joint outside its limits.
    holes = plate.holes_within(plate.lattice.to_xy(before.feet_ij[leg]), 150.0, free_only=True)
    q, ok = leg_ik(robot, leg, to_base(plate.lattice.to_xy(holes), before.base, before.yaw))
    bad = holes[np.flatnonzero(~np.isnan(q[:, 0]) & ~ok)[0]]
    stances = [*clean_stances[: n + 1], with_foot(after, leg, bad)]
    index, reason = verdict(builder.build(stances))
    assert index == swings(clean_plan)[n]
    assert "joint limit" in reason


def test_two_feet_in_one_hole(
    clean_plan: Plan, clean_stances: list[Stance], builder: PlanBuilder
) -> None:
    n = 1
    before, after = clean_stances[n], clean_stances[n + 1]
    leg = moved_leg(before, after)
    other = (leg + 1) % 4
    stances = [*clean_stances[: n + 1], with_foot(after, leg, before.feet_ij[other])]
    index, reason = verdict(builder.build(stances))
    assert index == swings(clean_plan)[n]
    assert "two feet in one hole" in reason


def test_swing_without_support(
    clean_plan: Plan, clean_stances: list[Stance], builder: PlanBuilder
) -> None:
    """Swing the leg opposite the planned one: the base sits on the wrong side of its triangle."""
    n = 2
    before, after = clean_stances[n], clean_stances[n + 1]
    leg = (moved_leg(before, after) + 2) % 4
    stances = [
        *clean_stances[: n + 1],
        with_foot(before, leg, before.feet_ij[leg] + np.array([1, 0])),
    ]
    index, reason = verdict(builder.build(stances))
    assert index == swings(clean_plan)[n]
    assert "swing without support" in reason


def test_base_jump_between_samples(
    clean_dict: dict, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    index = next(
        i
        for i, e in enumerate(clean_dict["events"])
        if e["kind"] == "base_translation" and len(e["samples"]) > 2
    )
    samples = clean_dict["events"][index]["samples"]
    clean_dict["events"][index]["samples"] = [samples[0], samples[-1]]
    path = tmp_path / "jump.json"
    path.write_text(json.dumps(clean_dict))
    assert main(["validate", str(path)]) == 1
    err = capsys.readouterr().err
    assert f"event {index}: base jump" in err


def test_base_jump_missing_translation(clean_dict: dict) -> None:
    index = next(i for i, e in enumerate(clean_dict["events"]) if e["kind"] == "base_translation")
    del clean_dict["events"][index]
    index_, reason = verdict(Plan.model_validate(clean_dict))
    assert index_ == index and reason.startswith("base jump")


def test_recorded_joints_past_limit(clean_dict: dict, builder: PlanBuilder) -> None:
    index = 2
    hi = float(builder.robot.knee_limits[0, 1])
    clean_dict["events"][index]["keyframe"]["joints"]["lf"]["knee"] = hi + 0.1
    index_, reason = verdict(Plan.model_validate(clean_dict))
    assert index_ == index and reason.startswith("joint limit: lf knee")


@pytest.mark.parametrize("where", ["plate", "robot"])
def test_hash_mismatch_is_one_line(
    clean_dict: dict, tmp_path: Path, where: str, capsys: pytest.CaptureFixture
) -> None:
    if where == "plate":
        clean_dict["plate"]["config"]["hole_diameter"] = 16.0
    else:
        clean_dict["robot"]["config_hash"] = "0" * 16
    path = tmp_path / "other.json"
    path.write_text(json.dumps(clean_dict))
    with pytest.raises(ConfigError, match=f"{where}.config_hash"):
        validate_plan(Plan.model_validate(clean_dict), str(path))
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err.count("\n") == 1
