"""Schema of a robot description YAML (``envs/robots/*.yaml``); mm and rad throughout.

The robot is described once, here, and everything else derives from it: the numpy
:class:`tubeclimb.robot.model.Robot`, the analytic kinematics and the generated URDF. The
validators encode the assumptions the analytic stance checker relies on (one elbow branch per
leg, joint ranges shorter than a full turn, a nominal stance that is itself reachable), so a
description that would make the fast path silently wrong is rejected at load time instead.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from tubeclimb.config.base import StrictModel

Positive = Annotated[float, Field(gt=0.0)]
Vec2 = tuple[float, float]
Limits = tuple[float, float]


class BaseConfig(StrictModel):
    """The base body: a box centred on the base frame origin."""

    half_size: tuple[Positive, Positive] = Field(
        description="half length (x) and half width (y) of the base rectangle, mm"
    )
    thickness: Positive = Field(description="base box height (z), centred on the leg plane, mm")
    leg_height: Positive = Field(description="height of the leg plane above the plate, mm")


class ToeConfig(StrictModel):
    """The prismatic toe that slides along -z into a tube hole."""

    radius: Positive = Field(description="toe radius, mm; must fit in a tube hole")
    stroke: Positive = Field(description="prismatic travel along -z, mm")
    retracted_clearance: float = Field(
        ge=0.0, description="toe tip height above the plate when retracted, mm"
    )
    insertion_depth: float = Field(ge=0.0, description="depth of the tip inside a held hole, mm")

    @model_validator(mode="after")
    def _insertion_within_stroke(self) -> ToeConfig:
        if self.retracted_clearance + self.insertion_depth > self.stroke:
            raise ValueError(
                "retracted_clearance + insertion_depth must not exceed stroke "
                f"({self.retracted_clearance} + {self.insertion_depth} > {self.stroke} mm)"
            )
        return self


def _check_limits(name: str, lim: Limits) -> None:
    lo, hi = lim
    if not lo < hi:
        raise ValueError(f"{name}: need lo < hi, got [{lo}, {hi}] rad")
    if hi - lo >= 2.0 * math.pi:
        raise ValueError(f"{name}: range must be shorter than a full turn (2*pi rad)")


class LegConfig(StrictModel):
    """One planar 2R leg (hip yaw, knee yaw) ending in the toe axis."""

    hip: Vec2 = Field(description="hip yaw axis position in the base frame, mm")
    link1: Positive = Field(description="hip-to-knee link length, mm")
    link2: Positive = Field(description="knee-to-toe link length, mm")
    hip_limits: Limits = Field(description="hip yaw limits [lo, hi], rad, 0 = base +x")
    knee_limits: Limits = Field(
        description="knee yaw limits [lo, hi], rad, relative to link 1; must not contain 0 "
        "(one elbow branch, unique IK)"
    )
    nominal_foot: Vec2 = Field(description="nominal foot position in the base frame, mm")

    @model_validator(mode="after")
    def _limits_sane(self) -> LegConfig:
        _check_limits("hip_limits", self.hip_limits)
        _check_limits("knee_limits", self.knee_limits)
        lo, hi = self.knee_limits
        if not (lo > 0.0 and hi < math.pi) and not (-math.pi < lo and hi < 0.0):
            raise ValueError(
                "knee_limits must lie strictly inside (0, pi) or (-pi, 0) rad so the elbow "
                f"branch is fixed, got [{lo}, {hi}]"
            )
        return self


class SpeedsConfig(StrictModel):
    """Actuator speed limits, used only to estimate how long a plan takes (not its geometry).

    The defaults (1.0 rad/s per revolute joint, 20 mm/s for the toe) are conservative figures
    for small geared servos of a climbing robot of this size; a robot description may omit the
    block and get them.
    """

    max_joint_speed_rad_s: Positive = Field(
        1.0, description="top speed of every hip and knee joint, rad/s"
    )
    toe_speed_mm_s: Positive = Field(20.0, description="top speed of the prismatic toe, mm/s")


class LegsConfig(StrictModel):
    """The four legs, in the fixed order lf, rf, rb, lb."""

    lf: LegConfig
    rf: LegConfig
    rb: LegConfig
    lb: LegConfig


class RobotConfig(StrictModel):
    """A whole robot description (one YAML file)."""

    name: str = Field(min_length=1, description="robot name")
    base: BaseConfig
    link_radius: Positive = Field(description="collision radius of every link capsule, mm")
    toe: ToeConfig
    legs: LegsConfig
    # Excluded from model_dump: the speeds do not change any geometry, so they must not change
    # Robot.config_hash and invalidate the workspace caches keyed by it.
    speeds: SpeedsConfig = Field(
        default_factory=SpeedsConfig,
        exclude=True,
        description="actuator speeds for duration estimates (rad/s, mm/s)",
    )

    @model_validator(mode="after")
    def _nominal_stance_reachable(self) -> RobotConfig:
        # Closed-form IK on the nominal feet: a description whose own stance is infeasible is
        # almost certainly a typo (a sign or a degree/radian mix-up).
        for name in ("lf", "rf", "rb", "lb"):
            leg: LegConfig = getattr(self.legs, name)
            q1, q2, ok = (float(v[0]) for v in leg_ik(leg, np.array([leg.nominal_foot])))
            if math.isnan(q2):
                raise ValueError(f"legs.{name}.nominal_foot is out of reach of the two links")
            if not ok:
                raise ValueError(
                    f"legs.{name}.nominal_foot needs joint angles ({q1:.3f}, {q2:.3f}) rad "
                    "outside hip_limits/knee_limits"
                )
        if self.toe.radius >= self.link_radius:
            raise ValueError("toe.radius must be smaller than link_radius (mm)")
        return self


def leg_ik(leg: LegConfig, feet: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form IK of ``leg`` for toe points ``feet`` (N, 2) in the base frame (mm).

    Returns the hip and knee angles (N,) in rad on the leg's elbow branch (NaN where the point
    is beyond the two links) and whether the point is reachable within the joint limits (N,).
    """
    pts = np.asarray(feet, dtype=np.float64).reshape(-1, 2)
    dx = pts[:, 0] - leg.hip[0]
    dy = pts[:, 1] - leg.hip[1]
    c = (dx * dx + dy * dy - leg.link1**2 - leg.link2**2) / (2 * leg.link1 * leg.link2)
    in_reach = np.abs(c) <= 1.0
    q2 = np.where(
        in_reach, np.copysign(np.arccos(np.clip(c, -1.0, 1.0)), leg.knee_limits[0]), np.nan
    )
    q1 = np.arctan2(dy, dx) - np.arctan2(leg.link2 * np.sin(q2), leg.link1 + leg.link2 * np.cos(q2))
    lo, hi = leg.hip_limits
    q1 = lo + np.mod(q1 - lo, 2 * math.pi)
    ok = in_reach & (q1 <= hi) & (q2 >= leg.knee_limits[0]) & (q2 <= leg.knee_limits[1])
    return q1, q2, ok
