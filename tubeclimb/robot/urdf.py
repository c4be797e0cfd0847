"""URDF generated from the robot description (never kept by hand).

The YAML is the single source of truth; this module writes it out as URDF so PyBullet sees the
same base box, link lengths, capsule radius and joint limits as the analytic checker. URDF is
SI, so lengths are converted from mm to m here. The base link's origin is the base frame,
placed in the world at ``leg_height`` above the plate, so every link centre line lies in the
leg plane. Per leg: ``<leg>_hip_yaw`` (revolute z) -> ``<leg>_link1`` (capsule) ->
``<leg>_knee_yaw`` (revolute z) -> ``<leg>_link2`` (capsule) -> ``<leg>_toe`` (prismatic along
-z, 0 = retracted) -> ``<leg>_toe`` link whose origin is the toe tip. The toe has no collision
shape: its radius is smaller than the link radius and it hangs below link 2's end cap, so its
footprint (all that matters against vertical keep-out bodies and other legs) lies inside the
capsule's and a collision of the toe implies one of link 2.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import escape

from tubeclimb.robot.legs import LEGS
from tubeclimb.robot.model import Robot

MM = 1e-3  #: metres per millimetre


def _inertial(mass: float, ixx: float) -> str:
    return (
        f'<inertial><mass value="{mass:.6g}"/>'
        f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{ixx:.6g}" iyz="0" izz="{ixx:.6g}"/>'
        "</inertial>"
    )


def _capsule_link(name: str, length_mm: float, radius_mm: float) -> str:
    """A link whose capsule runs along local +x from the joint axis to the next joint."""
    length, radius = length_mm * MM, radius_mm * MM
    geom = f'<capsule radius="{radius:.6g}" length="{length:.6g}"/>'
    origin = f'<origin xyz="{length / 2:.6g} 0 0" rpy="0 {math.pi / 2:.9f} 0"/>'
    return (
        f'<link name="{name}">'
        f"<visual>{origin}<geometry>{geom}</geometry></visual>"
        f"<collision>{origin}<geometry>{geom}</geometry></collision>"
        f"{_inertial(0.2, 1e-4)}</link>"
    )


def _joint(
    name: str,
    kind: str,
    parent: str,
    child: str,
    xyz: tuple[float, float, float],
    axis: str,
    lower: float,
    upper: float,
) -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" rpy="0 0 0"/>'
        f'<axis xyz="{axis}"/>'
        f'<limit lower="{lower:.9g}" upper="{upper:.9g}" effort="50" velocity="2"/></joint>'
    )


def robot_urdf(robot: Robot) -> str:
    """The URDF text (metres, radians) of ``robot``."""
    hx, hy = (robot.base_half_size * 2 * MM).tolist()
    hz = robot.base_thickness * MM
    box = f'<box size="{hx:.6g} {hy:.6g} {hz:.6g}"/>'
    parts = [
        '<?xml version="1.0"?>',
        f'<robot name="{escape(robot.name)}">',
        f'<link name="base_link"><visual><geometry>{box}</geometry></visual>'
        f"<collision><geometry>{box}</geometry></collision>{_inertial(2.0, 1e-2)}</link>",
    ]
    toe_len = robot.leg_height - robot.toe_retracted_clearance
    toe_geom = f'<cylinder radius="{robot.toe_radius * MM:.6g}" length="{toe_len * MM:.6g}"/>'
    for i, leg in enumerate(LEGS):
        l1, l2 = float(robot.link1[i]), float(robot.link2[i])
        hip = robot.hips[i] * MM
        parts += [
            _joint(
                f"{leg}_hip_yaw",
                "revolute",
                "base_link",
                f"{leg}_link1",
                (hip[0], hip[1], 0.0),
                "0 0 1",
                *robot.hip_limits[i].tolist(),
            ),
            _capsule_link(f"{leg}_link1", l1, robot.link_radius),
            _joint(
                f"{leg}_knee_yaw",
                "revolute",
                f"{leg}_link1",
                f"{leg}_link2",
                (l1 * MM, 0.0, 0.0),
                "0 0 1",
                *robot.knee_limits[i].tolist(),
            ),
            _capsule_link(f"{leg}_link2", l2, robot.link_radius),
            _joint(
                f"{leg}_toe",
                "prismatic",
                f"{leg}_link2",
                f"{leg}_toe",
                (l2 * MM, 0.0, -toe_len * MM),
                "0 0 -1",
                0.0,
                robot.toe_stroke * MM,
            ),
            f'<link name="{leg}_toe"><visual>'
            f'<origin xyz="0 0 {toe_len * MM / 2:.6g}"/><geometry>{toe_geom}</geometry>'
            f"</visual>{_inertial(0.05, 1e-5)}</link>",
        ]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"
