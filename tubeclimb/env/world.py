"""Everything static about a task, built once per process and shared by its environments.

Loading a plate, the robot and its workspace table and setting up the checkers costs far more
than an episode; vectorised training makes several environments of one task, and evaluation
makes another. They share one :class:`World` (and therefore one landability memo, which is
valid for all of them: it depends only on robot, lattice, yaw, threshold and planner).

A :class:`World` is shared, so it is frozen: what an environment keeps for itself (its
evaluation cases, its state) lives on the environment. What the world still changes are its
caches, each a pure function of its key: the landability memo, the plates of plugging seeds,
the PyBullet checker made on first use. Here too the route is chosen, once per task: the
compiled landing oracle and episode sampler (:mod:`tubeclimb.env.compiled`) or their numpy
references.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import InitVar, dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any, cast

import numpy as np

from tubeclimb.config.base import ConfigError, validate
from tubeclimb.config.plate import PlateConfig
from tubeclimb.config.task import TaskConfig, robot_path
from tubeclimb.env.compiled.oracle import CompiledLandingOracle
from tubeclimb.env.compiled.sampler import CompiledEpisodeSampler
from tubeclimb.env.episodes import EpisodeSampler
from tubeclimb.env.fastcheck import TableFeasibility
from tubeclimb.env.masks import LandingOracle
from tubeclimb.geometry import to_world
from tubeclimb.protocols import CheckerLike, PlannerLike, PlateLike


@dataclass(frozen=True, eq=False)
class World:
    """Plate, robot, workspace, checkers, planner and landability oracle of one task.

    ``make_sampler(world)`` builds the episode sampler, which needs :meth:`plate_for`.
    """

    task: TaskConfig
    base_dir: Path
    plate: PlateLike
    robot: Any
    workspace: Any
    checker: CheckerLike
    planner: PlannerLike
    oracle: LandingOracle
    make_sampler: InitVar[Callable[[World], EpisodeSampler]]
    sampler: EpisodeSampler = field(init=False)
    _plates: dict[int | None, PlateLike] = field(default_factory=dict)

    def __post_init__(self, make_sampler: Callable[[World], EpisodeSampler]) -> None:
        object.__setattr__(self, "sampler", make_sampler(self))  # the frozen dataclass idiom

    def plate_for(self, seed: int | None) -> PlateLike:
        """The plate of an episode: the task's plate, plus random plugging drawn from ``seed``."""
        if seed is None or self.task.plugging is None:
            return self.plate
        got = self._plates.get(seed)
        if got is None:
            from tubeclimb.plate import TubePlate, random_plugging

            plug = self.task.plugging
            extra = random_plugging(
                cast(TubePlate, self.plate),  # built by _load_plate: a TubePlate
                plug.fraction,
                plug.mode,
                np.random.default_rng(seed),
                n_clusters=plug.n_clusters,
                cluster_radius=plug.cluster_radius_mm,
                edge_scale=plug.edge_scale_mm,
            )
            holes = np.unique(np.vstack([self.plate.plugged_holes(), extra]), axis=0)
            got = self.plate.with_plugged(holes)
            if len(self._plates) > 256:
                self._plates.clear()
            self._plates[seed] = got
        return got

    def at_heading(self, yaw: float) -> World:
        """The world of the same task at base yaw ``yaw`` (rad), built once and cached.

        Its workspace, oracle, checkers and sampler are those of the new heading; the plate is
        the same plate.
        """
        yaw = float(yaw)
        if abs(yaw) > 2 * math.pi:  # after several turns: the task's range is [-2 pi, 2 pi]
            yaw = math.remainder(yaw, 2 * math.pi)
        if yaw == float(self.task.base_yaw_rad):
            return self
        task = self.task.model_copy(update={"base_yaw_rad": yaw})
        return build_world(task, self.base_dir)

    def pybullet_checker(self) -> Any:
        """The PyBullet stance checker (DIRECT), created on first use."""
        return self._pybullet

    @cached_property
    def _pybullet(self) -> Any:
        from tubeclimb.robot.pybullet_check import PyBulletStanceChecker

        return PyBulletStanceChecker(self.robot, self.plate.keepouts)


def _load_plate(task: TaskConfig, base_dir: Path) -> PlateLike:
    from tubeclimb.config.base import resolve_path
    from tubeclimb.plate import build_plate, load_plate

    if isinstance(task.plate, PlateConfig):
        return build_plate(task.plate, base_dir, source=f"task {task.name}: plate")
    return load_plate(resolve_path(task.plate, base_dir))


def build_world(task: TaskConfig, base_dir: Path) -> World:
    """Build (or reuse) the world of ``task``; its relative paths resolve against ``base_dir``."""
    return _cached_world(json.dumps(task.model_dump(mode="json"), sort_keys=True), str(base_dir))


@lru_cache(maxsize=16)
def _cached_world(task_json: str, base_dir: str) -> World:
    from tubeclimb.planners.base_motion import BaseMotionPlanner
    from tubeclimb.robot import StanceChecker, load_robot
    from tubeclimb.robot.headings import heading_workspace

    task = validate(TaskConfig, json.loads(task_json), f"task {task_json[:40]}")
    root = Path(base_dir)
    plate = _load_plate(task, root)
    robot = load_robot(robot_path(task, root))
    yaw = float(task.base_yaw_rad)
    # Per heading; at a symmetry angle the integer-rotated action set of the residual yaw, so
    # that action i means the same base-frame move at every symmetric heading (yaw 0: as is).
    workspace = heading_workspace(robot, plate.lattice, yaw)
    if workspace.offsets.shape[0] == 0:  # else Discrete(0) deep inside the environment
        raise ConfigError(
            f"task {task.name}: no candidate foot-point: the robot's workspace reaches no hole "
            f"of the {plate.lattice.kind} lattice of pitch {plate.lattice.pitch} mm at yaw "
            f"{yaw} rad, so the environment would have no action"
        )
    checker = StanceChecker(robot, plate.keepouts)
    bm = task.base_motion
    planner = BaseMotionPlanner(
        margin=bm.margin_mm,
        search_radius=bm.search_radius_mm,
        search_step=bm.search_step_mm,
        trajectory_step=bm.trajectory_step_mm,
        tie_break="grid",
    )
    # Beyond this distance from the base no link and no base motion can reach a keep-out zone.
    reach = float(
        np.max(np.linalg.norm(robot.hips, axis=1) + robot.link1 + robot.link2)
        + robot.link_radius
        + 4.0 * plate.lattice.pitch
        + bm.search_radius_mm
    )
    feasibility = TableFeasibility(
        robot,
        StanceChecker(robot),
        yaw,
        exact=checker,
        keepouts=plate.keepouts,
        keepout_radius=reach,
    )
    settings: dict[str, Any] = dict(
        offsets=workspace.offsets,
        leg_valid=workspace.leg_valid,
        lattice=plate.lattice,
        yaw=yaw,
        threshold=task.stability_threshold_mm,
        planner=planner,
        feasibility=feasibility,
        keepouts=plate.keepouts,
        keepout_radius=reach,
        use_memo=task.mask_cache,
        max_offset=bm.max_offset_mm,
        near_goal=bm.near_goal_mm,
        direction_bins=bm.direction_bins,
        nominal_offset=to_world(np.mean(robot.nominal_feet, axis=0), np.zeros(2), yaw),
    )
    make_sampler: Callable[[World], EpisodeSampler]
    if task.compiled_masks:  # the route, chosen once: compiled twins of the numpy reference
        compiled = CompiledLandingOracle(**settings)
        oracle: LandingOracle = compiled

        def make_sampler(world: World) -> EpisodeSampler:
            return CompiledEpisodeSampler(
                task, plate, robot, feasibility.feasible, world.plate_for, oracle=compiled
            )
    else:
        oracle = LandingOracle(**settings)

        def make_sampler(world: World) -> EpisodeSampler:
            return EpisodeSampler(task, plate, robot, feasibility.feasible, world.plate_for)

    return World(
        task=task,
        base_dir=root,
        plate=plate,
        robot=robot,
        workspace=workspace,
        checker=checker,
        planner=planner,
        oracle=oracle,
        make_sampler=make_sampler,
    )
