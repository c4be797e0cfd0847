"""Base rotations in a plan: a small turn in place validates clean; a yaw jump is caught.

Turning planners are elsewhere; this only checks that the plan format, the builder, the
replay and the picture handle rotation events.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from tubeclimb.geometry import to_base
from tubeclimb.mission.builder import PlanBuilder, Stance
from tubeclimb.mission.draw import save_plan_png
from tubeclimb.mission.io import plan_text
from tubeclimb.mission.schema import BaseRotation, Plan
from tubeclimb.mission.validate import validate_plan
from tubeclimb.robot.kinematics import leg_ik

ANGLE = 0.03  # rad: within the joint limits with the feet held, on this stance


@pytest.fixture(scope="module")
def turned(builder: PlanBuilder, clean_stances: list[Stance]) -> Plan:
    s = clean_stances[2]
    turned = dataclasses.replace(s, yaw=s.yaw + ANGLE, trajectory=None)
    return builder.build([*clean_stances[:3], turned])


def test_small_turn_validates(turned: Plan, tmp_path: Path) -> None:
    last = turned.events[-1]
    assert isinstance(last, BaseRotation) and last.angle == pytest.approx(ANGLE)
    assert turned.summary.turns == 1 and turned.summary.turned_rad == pytest.approx(ANGLE)
    result = validate_plan(turned)
    assert result.ok, result.violation
    assert save_plan_png(turned, tmp_path / "turn.png").stat().st_size > 10_000


def test_yaw_jump_is_a_base_jump(turned: Plan) -> None:
    data = json.loads(plan_text(turned))
    data["settings"]["max_yaw_step_rad"] = 0.01
    index = len(data["events"]) - 1
    result = validate_plan(Plan.model_validate(data))
    assert result.violation is not None and result.violation.event == index
    assert result.violation.reason.startswith("base jump: poses 0 and 1")


def test_too_far_a_turn_hits_a_joint_limit(
    builder: PlanBuilder, clean_stances: list[Stance]
) -> None:
    """Turning 0.15 rad with the feet held drives a hip out of its range (as computed by the
    analytic IK at the end pose; the replay must find it, at a sample or at the end)."""
    s = clean_stances[2]
    far = dataclasses.replace(s, yaw=s.yaw + 0.15, trajectory=None)
    feet = builder.plate.lattice.to_xy(far.feet_ij)
    assert not all(
        bool(leg_ik(builder.robot, k, to_base(feet[k], far.base, far.yaw))[1]) for k in range(4)
    )
    plan = builder.build([*clean_stances[:3], far])
    result = validate_plan(plan)
    assert result.violation is not None and result.violation.event == len(plan.events) - 1
    assert "joint limit" in result.violation.reason
