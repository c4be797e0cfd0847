"""Duration estimate of plan events from the robot's actuator speeds (s, rad/s, mm/s).

The joints of an event move together and each at most at its top speed, so an event lasts as
long as its slowest joint: the largest summed |delta q| of any joint along the event's samples,
divided by ``max_joint_speed_rad_s``. A swing also lifts the toe out of its hole and inserts
it in the next one (twice the held toe extension, at ``toe_speed_mm_s``). Accelerations are
ignored: the figure is a lower bound of the real duration, useful to compare plans.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tubeclimb.robot.model import Robot


def joint_path_time(robot: Robot, joints: NDArray[np.float64]) -> float:
    """Seconds for the joint samples ``joints`` (S, 4, 2) rad; NaN entries count as no motion."""
    q = np.asarray(joints, dtype=np.float64)
    if len(q) < 2:
        return 0.0
    travel = np.nansum(np.abs(np.diff(q, axis=0)), axis=0)
    return float(np.max(travel)) / robot.config.speeds.max_joint_speed_rad_s


def toe_cycle_time(robot: Robot) -> float:
    """Seconds to pull a held toe out of its hole and insert it in another."""
    return 2.0 * robot.toe_hold_extension / robot.config.speeds.toe_speed_mm_s
