"""Content hashes that tie a plan to the plate and robot it was made for.

A plan replayed against another plate or robot would be checked against the wrong holes or
joint limits, so the plan records hashes and validation refuses a mismatch before any check.
Hashes are of parsed values (sorted-key JSON), not of file text: comments and formatting do
not matter, any changed number does.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from tubeclimb.config.plate import PlateConfig
from tubeclimb.plate.plate import TubePlate
from tubeclimb.robot.model import Robot


def _digest(value: Any) -> str:
    text = json.dumps(value, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def plate_config_hash(config: PlateConfig) -> str:
    """Hash of a validated plate config (mm)."""
    return _digest(config.model_dump(mode="json"))


def plugging_hash(plate: TubePlate) -> str:
    """Hash of the plate's plugged holes as a sorted list of (row, column)."""
    rc = plate.lattice.ij_to_rowcol(plate.plugged_holes()).reshape(-1, 2)
    return _digest(sorted((int(r), int(c)) for r, c in rc))


def robot_hash(robot: Robot) -> str:
    """Hash of the robot description, the actuator speeds included (they set the duration)."""
    data = robot.config.model_dump(mode="json")
    data["speeds"] = robot.config.speeds.model_dump(mode="json")
    return _digest(data)
