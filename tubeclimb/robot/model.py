"""The robot as numpy arrays, built from its validated YAML description.

The YAML (``envs/robots/spibot.yaml``) is the single source of truth: the arrays here, the
analytic kinematics and the generated URDF all come from the same :class:`RobotConfig`, so
the fast analytic checker and the PyBullet model cannot drift apart. Per-leg arrays are
indexed in the order of :data:`tubeclimb.robot.legs.LEGS`. Units: mm and rad.

Reference dimensions (``spibot.yaml``) and why: the action set of the gait planner is the set
of lattice offsets one foot can make with the base still, so the foot's reach fixes both the
stride and N. Each leg is sized to cover a disc of 3 CPR1000 pitches (82.3 mm) around its
nominal foot (166 mm from the hip): hip-to-foot distances 84..249 mm, covered by two 140 mm
links with the knee kept 54.5 deg away from straight, and the joint limits are the tightest box
that contains the disc. That gives N = 340 offsets on the 27.43 mm square lattice and 462 on
the 24.89 mm triangular one (strides up to ~8 pitches across the crescent-shaped region), a
220 x 110 mm body, feet 400 x 360 mm apart at rest, and room for the base to shift between
steps. The knee limits exclude 0, fixing one elbow branch per leg so the IK is unique.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tubeclimb.config.base import PROJECT_ROOT, load_model, validate
from tubeclimb.config.robot import RobotConfig
from tubeclimb.geometry import point_rect_distance
from tubeclimb.robot.legs import LEGS

#: The reference robot description.
DEFAULT_ROBOT_PATH = PROJECT_ROOT / "envs" / "robots" / "spibot.yaml"


@dataclass(frozen=True, eq=False)
class Robot:
    """Arrays of one robot description (mm, rad); build with :func:`load_robot`."""

    config: RobotConfig
    name: str = field(init=False)
    hips: np.ndarray = field(init=False)  #: (4, 2) hip positions, base frame
    link1: np.ndarray = field(init=False)  #: (4,) hip-to-knee lengths
    link2: np.ndarray = field(init=False)  #: (4,) knee-to-toe lengths
    hip_limits: np.ndarray = field(init=False)  #: (4, 2) [lo, hi]
    knee_limits: np.ndarray = field(init=False)  #: (4, 2) [lo, hi]
    knee_sign: np.ndarray = field(init=False)  #: (4,) +1 / -1: the elbow branch
    nominal_feet: np.ndarray = field(init=False)  #: (4, 2) base frame
    link_radius: float = field(init=False)
    base_half_size: np.ndarray = field(init=False)  #: (2,)
    base_thickness: float = field(init=False)
    leg_height: float = field(init=False)
    toe_radius: float = field(init=False)
    toe_stroke: float = field(init=False)
    toe_retracted_clearance: float = field(init=False)
    toe_insertion_depth: float = field(init=False)

    def __post_init__(self) -> None:
        cfg = self.config
        legs = [getattr(cfg.legs, name) for name in LEGS]

        def arr(values: list) -> np.ndarray:
            out = np.asarray(values, dtype=np.float64)
            out.setflags(write=False)
            return out

        set_ = object.__setattr__
        set_(self, "name", cfg.name)
        set_(self, "hips", arr([leg.hip for leg in legs]))
        set_(self, "link1", arr([leg.link1 for leg in legs]))
        set_(self, "link2", arr([leg.link2 for leg in legs]))
        set_(self, "hip_limits", arr([leg.hip_limits for leg in legs]))
        set_(self, "knee_limits", arr([leg.knee_limits for leg in legs]))
        set_(self, "knee_sign", arr([np.sign(leg.knee_limits[0]) for leg in legs]))
        set_(self, "nominal_feet", arr([leg.nominal_foot for leg in legs]))
        set_(self, "link_radius", float(cfg.link_radius))
        set_(self, "base_half_size", arr(list(cfg.base.half_size)))
        set_(self, "base_thickness", float(cfg.base.thickness))
        set_(self, "leg_height", float(cfg.base.leg_height))
        set_(self, "toe_radius", float(cfg.toe.radius))
        set_(self, "toe_stroke", float(cfg.toe.stroke))
        set_(self, "toe_retracted_clearance", float(cfg.toe.retracted_clearance))
        set_(self, "toe_insertion_depth", float(cfg.toe.insertion_depth))

    @property
    def config_hash(self) -> str:
        """SHA-256 (16 hex digits) of the validated description's content.

        Hashing the parsed values rather than the file text means comments and formatting do
        not invalidate caches, while any change of a number does.
        """
        text = json.dumps(self.config.model_dump(mode="json"), sort_keys=True)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]

    @property
    def max_reach(self) -> np.ndarray:
        """(4,) hip-to-toe distance of a straight leg, mm (a bound for culling)."""
        return self.link1 + self.link2

    @property
    def hip_on_body(self) -> np.ndarray:
        """(4,) bool: the hip lies within ``link_radius`` of the base rectangle, mm.

        Link 1 of such a leg touches the body at its hip by construction, so both stance
        checkers skip that one link-body pair instead of reporting a collision.
        """
        half = self.base_half_size
        return point_rect_distance(self.hips, -half, half) < self.link_radius

    @property
    def toe_target_z(self) -> float:
        """Plate-frame z of a held toe's tip (inside the hole), mm."""
        return -self.toe_insertion_depth

    @property
    def toe_hold_extension(self) -> float:
        """Prismatic joint value of a held toe, mm from retracted."""
        return self.toe_retracted_clearance + self.toe_insertion_depth


def robot_from_dict(data: dict, source: str = "<robot>") -> Robot:
    """Validate a description given as a mapping (e.g. a modified copy in a test)."""
    return Robot(validate(RobotConfig, data, source))


def load_robot(path: str | Path | None = None) -> Robot:
    """Load a robot YAML (default ``envs/robots/spibot.yaml``); raises a one-line ConfigError."""
    return Robot(load_model(RobotConfig, DEFAULT_ROBOT_PATH if path is None else Path(path)))
