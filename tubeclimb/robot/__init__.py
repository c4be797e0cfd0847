"""The quadruped: description (YAML -> :class:`Robot`), kinematics, stance checks, workspace.

PyBullet-backed parts (:mod:`tubeclimb.robot.pybullet_check`, the workspace computation) are
imported lazily by their own modules, so importing this package stays cheap and silent.
"""

from __future__ import annotations

from tubeclimb.robot.kinematics import leg_fk, leg_ik, stance_links
from tubeclimb.robot.legs import LEG_INDEX, LEGS
from tubeclimb.robot.model import DEFAULT_ROBOT_PATH, Robot, load_robot, robot_from_dict
from tubeclimb.robot.stance import Failure, StanceChecker, StanceReport
from tubeclimb.robot.urdf import robot_urdf

__all__ = [
    "DEFAULT_ROBOT_PATH",
    "LEGS",
    "LEG_INDEX",
    "Failure",
    "Robot",
    "StanceChecker",
    "StanceReport",
    "leg_fk",
    "leg_ik",
    "load_robot",
    "robot_from_dict",
    "robot_urdf",
    "stance_links",
]
