"""The plan file: a versioned pydantic model of a whole motion, exported as JSON Schema.

A plan must be checkable long after it was made, by someone who has only the file and the
repository: so it names the plate (its validated config, with a hash of the config and of the
plugged set) and the robot (its description file, with a hash), and it stores every keyframe's
joint angles next to the foot holes they are meant to reach, so that a validator can replay it
without re-running any planner. Everything is plain JSON (no pickles): loading a plan can never
execute code. Units: mm and rad (the field descriptions say which).

Event order is the motion order. Each event ends in a keyframe (the stance after the event);
:attr:`Plan.start` is the stance before the first event. Continuity rules (checked by
:mod:`tubeclimb.mission.validate`, not here, so that a broken plan still loads and gets a
precise verdict): each event starts at the previous keyframe; a foot swing leaves the base
still; a base translation or rotation leaves the feet in their holes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field

from tubeclimb.config.base import PROJECT_ROOT, StrictModel

#: Bumped whenever a field changes meaning or a required field is added.
SCHEMA_VERSION = 1

#: Where the exported JSON Schema is committed.
SCHEMA_PATH = PROJECT_ROOT / "docs" / "plan.schema.json"

LegName = Literal["lf", "rf", "rb", "lb"]


class Point(StrictModel):
    """A point of the plate frame."""

    x: float = Field(description="plate-frame x, mm")
    y: float = Field(description="plate-frame y, mm")


class Pose(StrictModel):
    """A base pose in the plate frame."""

    x: float = Field(description="base centre x in the plate frame, mm")
    y: float = Field(description="base centre y in the plate frame, mm")
    yaw: float = Field(description="angle of base +x from plate +x, rad (counter-clockwise)")


class Hole(StrictModel):
    """A tube hole, by its (row, column) address and its centre."""

    row: int = Field(description="row of the hole (the plate's lattice convention)")
    column: int = Field(description="column of the hole")
    x: float = Field(description="hole centre x, mm")
    y: float = Field(description="hole centre y, mm")


class LegJoints(StrictModel):
    """The revolute joints of one leg at a keyframe (the toe is held: fully inserted)."""

    hip: float | None = Field(
        description="hip yaw, rad, from base +x; null when the foot is out of the links' reach"
    )
    knee: float | None = Field(description="knee yaw relative to link 1, rad; null if unreachable")


class Joints(StrictModel):
    """Joint angles of the four legs (analytic IK of the keyframe's stance)."""

    lf: LegJoints
    rf: LegJoints
    rb: LegJoints
    lb: LegJoints


class Feet(StrictModel):
    """The hole each foot holds."""

    lf: Hole
    rf: Hole
    rb: Hole
    lb: Hole


class Keyframe(StrictModel):
    """A stance: the base pose, the four held holes and the joint angles that reach them."""

    pose: Pose
    feet: Feet
    joints: Joints


class BaseTranslation(StrictModel):
    """The base slides in the plate plane with all four feet held; the yaw does not change."""

    kind: Literal["base_translation"]
    start: Pose = Field(description="pose at the start (= the previous keyframe's pose)")
    end: Pose = Field(description="pose at the end (= this event's keyframe pose)")
    samples: list[Point] = Field(
        min_length=2,
        description="base centre along the trajectory, mm, from start to end inclusive; "
        "consecutive samples at most settings.max_base_step_mm apart",
    )
    keyframe: Keyframe = Field(description="the stance after the event")


class BaseRotation(StrictModel):
    """The base turns in place (its centre may shift) with all four feet held."""

    kind: Literal["base_rotation"]
    angle: float = Field(description="signed rotation end.yaw - start.yaw, rad")
    start: Pose = Field(description="pose at the start (= the previous keyframe's pose)")
    end: Pose = Field(description="pose at the end")
    poses: list[Pose] = Field(
        min_length=2,
        description="intermediate poses from start to end inclusive; consecutive yaws at most "
        "settings.max_yaw_step_rad apart",
    )
    keyframe: Keyframe = Field(description="the stance after the event")


class FootSwing(StrictModel):
    """One foot leaves its hole and enters another while the base stands still."""

    kind: Literal["foot_swing"]
    leg: LegName = Field(description="the swinging leg")
    from_hole: Hole = Field(description="the hole the toe leaves (the previous keyframe's)")
    to_hole: Hole = Field(description="the hole the toe enters")
    keyframe: Keyframe = Field(description="the stance after the event")


Event = Annotated[BaseTranslation | BaseRotation | FootSwing, Field(discriminator="kind")]


class PlateRef(StrictModel):
    """The plate the plan was made on."""

    config: dict[str, Any] = Field(
        description="the validated plate config (tubeclimb.config.plate.PlateConfig) as a "
        "mapping; lengths in mm"
    )
    base_dir: str = Field(
        description="folder that relative paths in the config (a plugging-map CSV) resolve "
        "against; relative to the repository unless absolute"
    )
    config_hash: str = Field(description="SHA-256 (16 hex) of the plate config, keys sorted")
    plugging_hash: str = Field(
        description="SHA-256 (16 hex) of the sorted (row, column) list of plugged holes of the "
        "built plate (covers maps and random plugging alike)"
    )


class RobotRef(StrictModel):
    """The robot the plan was made for."""

    path: str = Field(description="robot description YAML, relative to the repository or absolute")
    config_hash: str = Field(description="SHA-256 (16 hex) of the description, speeds included")


class Settings(StrictModel):
    """The rules the plan was made under, and that validation applies."""

    stability_threshold_mm: float = Field(
        ge=0,
        description="least distance of the base centre inside the support triangle "
        "during every swing, mm",
    )
    max_base_step_mm: float = Field(
        gt=0, description="largest distance between consecutive base samples, mm"
    )
    max_yaw_step_rad: float = Field(
        gt=0, description="largest yaw change between consecutive rotation poses, rad"
    )
    swing_samples: int = Field(
        ge=0, description="joint-space samples checked strictly between a swing's end stances"
    )


class Summary(StrictModel):
    """Totals of the plan."""

    foot_moves: int = Field(ge=0, description="number of foot swings")
    distance_mm: float = Field(ge=0, description="length of the base path, mm")
    turns: int = Field(ge=0, description="number of base rotations")
    turned_rad: float = Field(ge=0, description="total absolute base rotation, rad")
    duration_s: float = Field(
        ge=0,
        description="estimated duration, s: each event takes as long as its slowest "
        "joint at the robot's joint speed (rad/s), plus toe lift and insertion per swing at "
        "the toe speed (mm/s)",
    )


class RouteLeg(StrictModel):
    """One straight leg of the inspection path, as the gait planner walked it."""

    segment: int = Field(ge=1, description="the path segment (1 = first) the leg belongs to")
    start: Point = Field(description="base centre where the leg started, mm")
    goal: Point = Field(description="the leg's end on the path, mm")
    gait: Literal["policy", "exact", "greedy"] = Field(
        description="what planned the leg: the learned policy, or a search planner (exact A*, "
        "greedy)"
    )
    fallback_reason: str | None = Field(
        default=None,
        description="why the learned policy gave the leg up (stuck, oscillation, max_steps), "
        "when the exact planner took it over from the same stance",
    )
    foot_moves: int = Field(ge=0, description="foot swings of the leg")
    seconds: float = Field(ge=0, description="planning time of the leg, s")


class RouteTurn(StrictModel):
    """A turn in place at a path corner (or before the first segment)."""

    waypoint: int = Field(ge=1, description="the path waypoint (1 = first) the turn is made at")
    at: Point = Field(description="base centre when the turn starts, mm")
    from_yaw: float = Field(description="base yaw before the turn, rad")
    to_yaw: float = Field(description="base yaw after the turn, rad (TOPSIS's choice)")
    foot_moves: int = Field(ge=0, description="foot re-placements during the turn")
    seconds: float = Field(ge=0, description="planning time of the corner (TOPSIS and turn), s")


class Route(StrictModel):
    """How a whole inspection path was planned: its waypoints, legs and turns."""

    path: list[Point] = Field(min_length=2, description="the inspection path's waypoints, mm")
    max_leg_mm: float = Field(gt=0, description="longest leg of the split rule, mm")
    legs: list[RouteLeg] = Field(description="the legs in path order")
    turns: list[RouteTurn] = Field(description="the turns in path order")

    @property
    def planning_seconds(self) -> float:
        """Planning time of the legs and turns, s (validation excluded)."""
        return sum(leg.seconds for leg in self.legs) + sum(t.seconds for t in self.turns)

    @property
    def legs_taken_over(self) -> int:
        """Legs the exact planner took over from the learned policy."""
        return sum(leg.fallback_reason is not None for leg in self.legs)


class Plan(StrictModel):
    """A whole motion of the robot on one plate."""

    schema_version: Literal[1] = Field(description="version of this schema")
    plate: PlateRef
    robot: RobotRef
    settings: Settings
    start: Keyframe = Field(description="the stance before the first event")
    events: list[Event] = Field(description="the motion, in order")
    summary: Summary
    route: Route | None = Field(
        default=None,
        description="how ``tubeclimb plan`` made the plan (absent for hand-made plans)",
    )


def plan_json_schema() -> dict[str, Any]:
    """The JSON Schema of :class:`Plan` (what ``docs/plan.schema.json`` holds)."""
    schema = Plan.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["$id"] = "tubeclimb/plan.schema.json"
    return schema


def schema_text() -> str:
    """The schema as the committed file's text (sorted keys, two-space indent, newline)."""
    return json.dumps(plan_json_schema(), indent=2, sort_keys=True) + "\n"


def write_schema(path: str | Path = SCHEMA_PATH) -> Path:
    """Write the JSON Schema of plans to ``path`` (default ``docs/plan.schema.json``)."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(schema_text(), encoding="utf-8")
    return out
