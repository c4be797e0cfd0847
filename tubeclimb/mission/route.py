"""``tubeclimb plan``: a whole inspection path becomes one validated plan (turns, legs, gait).

The hierarchy of the paper, joined:

1. **Start.** The robot stands at the path's first waypoint, its base yaw the lattice direction
   nearest the first segment's direction (the headings where a policy trained at yaw 0 applies
   unchanged, docs/headings.md), in the nominal stance around that point.
2. **Corners.** At the start of every segment the TOPSIS turning planner
   (:func:`tubeclimb.planners.corner.corner_heading`) ranks the lattice directions the robot can
   actually turn to (each turn planned in place, :mod:`tubeclimb.planners.turn_in_place`) and
   the current yaw (no turn: walk the segment sideways or backwards), and the chosen turn's
   stances join the plan: every rotation increment and every foot re-placement checked by the
   same stance checker and support rule as a gait step. With a learned policy, only headings
   within its training task's direction range of the segment are candidates (a policy trained
   on goals ahead walks badly sideways); when none of them can be reached, every heading is.
3. **Legs.** A segment of length L becomes ``ceil(L / d)`` equal legs (:mod:`~.path`): ``d``
   is the longest start-to-goal distance of the learned policy's training task (a distance it
   has seen), or the search planner's sub-leg length. Each leg is walked by
   :class:`~tubeclimb.mission.gait.LegWalker`: the learned policy, with the exact planner
   taking over a leg the policy gives up (``fallback``), or a search planner alone.
4. **Validation.** The plan is replayed in PyBullet (:mod:`tubeclimb.mission.validate`) before
   anything is written; a plan that fails is an error, not a file.

A path that cannot be followed fails with :class:`~tubeclimb.mission.gait.PlanFailed`: one
line naming the leg or corner, the position and the reason.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.base import PROJECT_ROOT, ConfigError, load_model, resolve_path
from tubeclimb.config.plate import MapPlugging, PlateConfig
from tubeclimb.config.task import TaskConfig, load_task
from tubeclimb.mission.builder import Stance
from tubeclimb.mission.gait import LegWalker, PlanFailed, SearchGait, surroundings
from tubeclimb.mission.path import Segment, parse_path, segments, split_legs
from tubeclimb.mission.play import Policy, env_builder
from tubeclimb.mission.schema import Plan, Point, Route, RouteLeg, RouteTurn
from tubeclimb.mission.validate import validate_plan
from tubeclimb.planners.turn_in_place import FootMove, Rotate, Shift, TurnPlan
from tubeclimb.planners.turning import lattice_directions, wrap_angle
from tubeclimb.plate.build import build_plate, plate_path

FloatArray = NDArray[np.float64]

#: The task whose rules (termination, base motion, stability) a search planner plays under.
DEFAULT_TASK = PROJECT_ROOT / "envs" / "tasks" / "square_patch.yaml"

__all__ = ["PlanFailed", "RoutePlanner", "plan_route"]


@dataclass(frozen=True)
class Gait:
    """What walks the legs: a learned ``policy`` (with its training task) or a search planner."""

    search: SearchGait
    policy: Policy | None = None
    task: TaskConfig | None = None
    fallback: bool = True


def plate_config(plate: str, plugging: str | None) -> PlateConfig:
    """The plate YAML's config with its relative paths made absolute (and ``--plugging``)."""
    file = plate_path(plate)
    cfg = load_model(PlateConfig, file)
    plug = cfg.plugging
    if plugging is not None:
        csv = Path(plugging)
        if not csv.is_file():
            raise ConfigError(f"--plugging {plugging}: file not found")
        plug = MapPlugging(kind="map", csv=str(csv.resolve()))
    elif isinstance(plug, MapPlugging):
        plug = MapPlugging(kind="map", csv=str(resolve_path(plug.csv, file.parent).resolve()))
    return cfg.model_copy(update={"plugging": plug})


def mission_env(task: TaskConfig | None, cfg: PlateConfig) -> Any:
    """The gait environment of ``task`` (default: :data:`DEFAULT_TASK`'s rules) on plate
    ``cfg``."""
    from tubeclimb.env import TubeClimbEnv

    base = task if task is not None else load_task(DEFAULT_TASK)[0]
    robot = str(resolve_path(base.robot, PROJECT_ROOT))
    return TubeClimbEnv(base.model_copy(update={"plate": cfg, "robot": robot}))


class RoutePlanner:
    """Plans whole paths on one plate with one gait (see the module docstring)."""

    def __init__(
        self,
        cfg: PlateConfig,
        gait: Gait,
        max_leg_mm: float | None = None,
        progress: Callable[[str], None] | None = None,
    ) -> None:
        self.env = mission_env(gait.task, cfg)
        self.gait = gait
        self.walker = LegWalker(
            self.env, gait.policy, gait.search, fallback=gait.fallback and gait.policy is not None
        )
        if max_leg_mm is None:
            trained = float(self.env.task.start_goal.distance_mm[1])
            max_leg_mm = trained if gait.policy is not None else gait.search.max_leg_mm
        if not max_leg_mm > 0:
            raise ConfigError(f"--leg-mm {max_leg_mm}: must be a positive length in mm")
        self.max_leg_mm = float(max_leg_mm)
        #: The largest angle (rad) between base heading and travel the gait handles: a learned
        #: policy's training directions; a search planner walks any direction.
        self.max_misalignment = math.pi
        if gait.policy is not None:
            self.max_misalignment = float(np.max(np.abs(self.env.task.start_goal.direction_rad)))
        self.progress = progress or (lambda _: None)
        lat = self.env.lattice
        self.directions = lattice_directions(lat.a1, lat.a2)

    @property
    def plate(self) -> Any:
        """The plate the plan is made on."""
        return self.env.task_world.plate

    def plan(self, points: FloatArray) -> Plan:
        """The validated plan of the path through ``points`` (K, 2) mm."""
        segs = segments(points)
        base, yaw, feet = self.start(segs[0])
        stances = [Stance(base, yaw, feet)]
        legs: list[RouteLeg] = []
        turns: list[RouteTurn] = []
        n_legs = sum(len(split_legs(s.start, s.end, self.max_leg_mm)) for s in segs)
        swing: int | None = None  # the leg due to swing next; None: free to choose
        for seg in segs:
            turned = self.corner(seg, stances[-1], turns)
            if turned:
                stances += turned
                swing = None
            ends = split_legs(seg.start, seg.end, self.max_leg_mm)
            for goal in ends:
                where = f"leg {len(legs) + 1} of {n_legs} (segment {seg.waypoint})"
                last = stances[-1]
                walk = self.walker.walk(where, last.base, last.yaw, last.feet_ij, goal, swing)
                # A leg keeps its heading. After several turns the same way the plan's yaw has
                # left [-2 pi, 2 pi], where the environment keeps its own, 2 pi k away: the plan
                # keeps the continuous yaw (no spurious full turn between a turn and a leg).
                stances += [dataclasses.replace(st, yaw=last.yaw) for st in walk.stances[1:]]
                swing = walk.next_swing
                legs.append(
                    RouteLeg(
                        segment=seg.waypoint,
                        start=_point(last.base),
                        goal=_point(goal),
                        gait=walk.gait,
                        fallback_reason=walk.fallback_reason,
                        foot_moves=walk.foot_moves,
                        seconds=walk.seconds,
                    )
                )
                used = walk.gait + (
                    f" (policy: {walk.fallback_reason})" * bool(walk.fallback_reason)
                )
                self.progress(
                    f"{where}: {walk.foot_moves} foot moves, {used}, {walk.seconds:.1f} s"
                )
        route = Route(
            path=[_point(p) for p in points],
            max_leg_mm=self.max_leg_mm,
            legs=legs,
            turns=turns,
        )
        plan = env_builder(self.env).build(stances, route)
        result = validate_plan(plan, "the new plan")
        if result.violation is not None:
            v = result.violation
            raise PlanFailed(f"the plan fails validation at event {v.event}: {v.reason}")
        return plan

    def start(self, first: Segment) -> tuple[FloatArray, float, NDArray[np.int64]]:
        """The start stance at the path's first waypoint, facing the lattice direction nearest
        the first segment (the task's yaw when no stance fits that heading)."""
        task_yaw = float(self.env.task.base_yaw_rad)
        order = np.argsort(np.abs(wrap_angle(self.directions - first.heading)), kind="stable")
        for yaw in [*(float(wrap_angle(self.directions[k])) for k in order[:1]), task_yaw]:
            world = self.env.task_world.at_heading(yaw)
            found = world.sampler.stance_at(first.start, world.plate)
            if found is not None:
                return np.asarray(found[0], float), yaw, np.asarray(found[1], np.int64)
        x, y = first.start
        raise PlanFailed(
            f"waypoint 1: no feasible stance around the path's start ({x:.1f}, {y:.1f}) mm "
            "(plugged or missing holes, or the plate edge); "
            f"{surroundings(self.plate, first.start)}"
        )

    def corner(self, seg: Segment, here: Stance, turns: list[RouteTurn]) -> list[Stance]:
        """TOPSIS's heading for ``seg`` from stance ``here``; the turn's stances (may be none)."""
        from tubeclimb.planners.corner import corner_heading

        started = time.perf_counter()
        world = self.env.task_world
        args = (world, here.base, here.yaw, here.feet_ij, seg.heading)
        decision = corner_heading(*args, max_misalignment=self.max_misalignment)
        if not decision.ranking.ok and self.max_misalignment < math.pi:
            # No heading the policy walks well can be reached: any heading, the leg walked
            # sideways or backwards (by the fallback where the policy gives it up).
            decision = corner_heading(*args, planned=decision.turns)
        if not decision.ranking.ok:
            reasons = "; ".join(
                f"{math.degrees(float(wrap_angle(y - here.yaw))):+.0f} deg: {t.reason}"
                for y, t in decision.turns.items()
            )
            x, y = here.base
            raise PlanFailed(
                f"waypoint {seg.waypoint}: no heading the robot can take at ({x:.1f}, {y:.1f}) "
                f"mm for the segment toward ({seg.end[0]:.1f}, {seg.end[1]:.1f}): {reasons}"
            )
        turn = decision.turn
        if turn is None:
            return []
        stances = turn_stances(turn)
        turns.append(
            RouteTurn(
                waypoint=seg.waypoint,
                at=_point(here.base),
                from_yaw=here.yaw,
                to_yaw=turn.yaw,
                foot_moves=turn.foot_moves,
                seconds=time.perf_counter() - started,
            )
        )
        self.progress(
            f"waypoint {seg.waypoint}: turn {math.degrees(turn.yaw - here.yaw):+.1f} deg with "
            f"{turn.foot_moves} foot moves ({decision.ranking.reason})"
        )
        return stances


def turn_stances(turn: TurnPlan) -> list[Stance]:
    """The stances of a planned turn in place, after its start stance: one per foot move, base
    shift and rotation run, rotations carrying the poses the turning planner checked."""
    feet = turn.start_feet().copy()
    base = np.asarray(turn.base, float)
    yaw = float(turn.start_yaw)
    out: list[Stance] = []
    for event in turn.events:
        if isinstance(event, FootMove):
            feet = feet.copy()
            feet[event.leg] = event.to_ij
            out.append(Stance(base, yaw, feet))
        elif isinstance(event, Shift):
            base = np.asarray(event.end, float)
            out.append(Stance(base, yaw, feet, np.asarray(event.samples, float)))
        elif isinstance(event, Rotate):
            yaw = float(event.yaws[-1])
            out.append(Stance(base, yaw, feet, yaws=np.asarray(event.yaws, float)))
    return out


def plan_route(
    plate: str,
    path: str,
    gait: Gait,
    plugging: str | None = None,
    max_leg_mm: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> Plan:
    """The validated plan of ``path`` on ``plate`` (names or files, as on the command line)."""
    cfg = plate_config(plate, plugging)
    points = parse_path(path, build_plate(cfg, None))
    return RoutePlanner(cfg, gait, max_leg_mm, progress).plan(points)


def _point(xy: Any) -> Point:
    return Point(x=float(xy[0]), y=float(xy[1]))
