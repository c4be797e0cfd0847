"""Whether a task's robot fits its plate: the checks a task needs before anything is built.

The schemas check each file on its own; these checks need the plate, the robot and the task
together, and they are cheap (the plate is built once, the robot's legs are solved in closed
form). They run when a task file is loaded, so a robot that cannot stand or step on a plate is a
one-line error naming the key, before a workspace table is computed and cached or a run folder
is written. The rules, each a necessary condition of any episode:

- the toe enters a hole: ``hole_diameter > 2 * toe.radius``;
- a foot can step to another hole: every leg reaches, from its nominal foot, at least one other
  lattice point within its joint limits. With ``hole_diameter < pitch`` from the plate schema,
  the allowed pitch is therefore ``2 * toe.radius < hole_diameter < pitch`` and at most about
  the feet's reach from their nominal place: for the reference robot (13 mm toe) the allowed
  range is 13 mm < hole_diameter < pitch <= about 132 mm on a square lattice and about 148 mm
  on a triangular one (at 132 mm each leg still has 8 actions; the 27.43 mm CPR1000 pitch
  gives dozens);
- the holes span the robot's nominal stance (the four feet at base_yaw_rad);
- ``start_goal.start_region`` meets the base positions at which that stance lies on the plate,
  and every explicit evaluation case starts and ends among them.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from tubeclimb.config.base import ConfigError, load_model, resolve_path
from tubeclimb.config.plate import PlateConfig
from tubeclimb.config.robot import LegConfig, RobotConfig, leg_ik
from tubeclimb.config.task import TaskConfig, robot_path
from tubeclimb.plate.build import build_plate, load_plate
from tubeclimb.plate.plate import TubePlate

LEGS = ("lf", "rf", "rb", "lb")


def check_task_fits(task: TaskConfig, base_dir: Path, source: str) -> None:
    """Raise a one-line :class:`ConfigError` when the task's robot cannot stand or step on its
    plate (see the module docstring); ``source`` names the task file in messages."""
    robot_file = robot_path(task, base_dir)
    robot = load_model(RobotConfig, robot_file)
    if isinstance(task.plate, PlateConfig):
        plate = build_plate(task.plate, base_dir, source=f"{source}: plate")
        where = f"{source}: plate."
    else:
        plate_file = resolve_path(task.plate, base_dir)
        plate = load_plate(plate_file)
        where = f"{plate_file} (plate of {source}): "
    _toe_fits(plate, robot, where)
    _foot_can_step(plate, robot, task.base_yaw_rad, where)
    box = _stance_fits(plate, robot, task.base_yaw_rad, where)
    _start_region_meets(task, box, source)
    _evaluation_cases_on_plate(task, box, source)


def _toe_fits(plate: TubePlate, robot: RobotConfig, where: str) -> None:
    toe = 2.0 * robot.toe.radius
    if plate.hole_diameter <= toe:
        raise ConfigError(
            f"{where}hole_diameter: {plate.hole_diameter:g} mm does not take the toe of robot "
            f"{robot.name!r} (allowed: more than its diameter 2 x toe.radius = {toe:g} mm)"
        )


def _lattice_offsets(plate: TubePlate, radius: float) -> np.ndarray:
    """Every non-zero lattice vector (plate frame, mm) no longer than ``radius``."""
    lattice = plate.lattice
    n = int(math.ceil(radius / (lattice.cell_area / lattice.pitch))) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="ij")
    ij = np.column_stack([i.ravel(), j.ravel()])
    xy = lattice.to_xy(ij)
    length = np.hypot(xy[:, 0], xy[:, 1])
    return xy[(length > 0) & (length <= radius)]


def _to_base_frame(xy: np.ndarray, yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([c * xy[:, 0] + s * xy[:, 1], -s * xy[:, 0] + c * xy[:, 1]])


def _reach_from_nominal(leg: LegConfig) -> float:
    """How far (mm) the toe of ``leg`` gets from its nominal foot, in its best direction
    (rays every degree, sampled every 0.1 % of twice the leg's length)."""
    angles = np.linspace(0.0, 2 * math.pi, 360, endpoint=False)
    radii = np.linspace(0.0, 2.0 * (leg.link1 + leg.link2), 1001)
    rays = (
        np.asarray(leg.nominal_foot)
        + radii[None, :, None] * np.column_stack([np.cos(angles), np.sin(angles)])[:, None]
    )
    ok = leg_ik(leg, rays.reshape(-1, 2))[2].reshape(len(angles), len(radii))
    # Along each ray, the reach ends at the first unreachable sample.
    first_miss = np.where(ok.all(axis=1), len(radii), np.argmin(ok, axis=1))
    return float(radii[np.maximum(first_miss - 1, 0)].max())


def _foot_can_step(plate: TubePlate, robot: RobotConfig, yaw: float, where: str) -> None:
    """Every leg reaches, from its nominal foot, another lattice point (a hole to step to)."""
    for name in LEGS:
        leg: LegConfig = getattr(robot.legs, name)
        offsets = _to_base_frame(_lattice_offsets(plate, 2.0 * (leg.link1 + leg.link2)), yaw)
        if len(offsets) and leg_ik(leg, np.asarray(leg.nominal_foot) + offsets)[2].any():
            continue
        reach = min(_reach_from_nominal(getattr(robot.legs, k)) for k in LEGS)
        raise ConfigError(
            f"{where}lattice.pitch: {plate.lattice.pitch:g} mm: foot {name} of robot "
            f"{robot.name!r} reaches no other hole from its nominal place (allowed: hole_diameter "
            f"{plate.hole_diameter:g} < pitch, with every foot reaching another hole: these "
            f"feet reach about {reach:.0f} mm from their nominal place)"
        )


def _stance_offsets(robot: RobotConfig, yaw: float) -> np.ndarray:
    """The nominal feet relative to the base, rotated into the plate frame (4, 2) mm."""
    feet = np.array([getattr(robot.legs, name).nominal_foot for name in LEGS], dtype=float)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([c * feet[:, 0] - s * feet[:, 1], s * feet[:, 0] + c * feet[:, 1]])


def _stance_fits(
    plate: TubePlate, robot: RobotConfig, yaw: float, where: str
) -> tuple[float, float, float, float]:
    """The box of base positions at which the nominal feet lie among the holes (each foot
    within the lattice's covering radius of the holes' bounding box), or a ConfigError."""
    xy = plate.lattice.to_xy(plate.all_holes())
    hx0, hy0 = xy.min(axis=0)
    hx1, hy1 = xy.max(axis=0)
    feet = _stance_offsets(robot, yaw)
    slack = plate.lattice.covering_radius
    bx0, by0 = hx0 - feet[:, 0].min() - slack, hy0 - feet[:, 1].min() - slack
    bx1, by1 = hx1 - feet[:, 0].max() + slack, hy1 - feet[:, 1].max() + slack
    if bx0 > bx1 or by0 > by1:
        span = feet.max(axis=0) - feet.min(axis=0)
        raise ConfigError(
            f"{where}outline: the holes span {hx1 - hx0:.0f} x {hy1 - hy0:.0f} mm, less than "
            f"the stance of robot {robot.name!r} ({span[0]:.0f} x {span[1]:.0f} mm at "
            f"base_yaw_rad {yaw:g}) (allowed: an outline whose holes span at least the stance)"
        )
    return float(bx0), float(by0), float(bx1), float(by1)


def _start_region_meets(
    task: TaskConfig, box: tuple[float, float, float, float], source: str
) -> None:
    region = task.start_goal.start_region
    if region is None:
        return
    x0, y0, x1, y1 = region
    bx0, by0, bx1, by1 = box
    if x0 > bx1 or x1 < bx0 or y0 > by1 or y1 < by0:
        shown = ", ".join(f"{v:g}" for v in region)
        allowed = ", ".join(f"{v:.0f}" for v in box)
        raise ConfigError(
            f"{source}: start_goal.start_region: [{shown}] mm holds no base position at which "
            f"the robot stands on the plate (allowed: a rectangle meeting [{allowed}] mm)"
        )


def _evaluation_cases_on_plate(
    task: TaskConfig, box: tuple[float, float, float, float], source: str
) -> None:
    cases = task.evaluation.episodes or []
    bx0, by0, bx1, by1 = box
    allowed = ", ".join(f"{v:.0f}" for v in box)
    for k, case in enumerate(cases):
        for key, (x, y) in (("start", case.start), ("goal", case.goal)):
            if not (bx0 <= x <= bx1 and by0 <= y <= by1):
                raise ConfigError(
                    f"{source}: evaluation.episodes.{k}.{key}: [{x:g}, {y:g}] mm is not a base "
                    f"position at which the robot stands on the plate (allowed: within "
                    f"[{allowed}] mm)"
                )
