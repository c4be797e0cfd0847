"""Episode sampling: start stance, goal and per-episode plugging, and the fixed evaluation cases.

A start stance is placed by one rule everywhere (random resets, generated and explicit
evaluation cases): each foot goes to the hole nearest its nominal position around the requested
base position; the base goes where the four feet are, on average, exactly at their nominal
offsets, and from there to the nearest point with stability margin >= threshold in the support
triangle of the first swing (snapped to the lattice grid of :mod:`tubeclimb.env.support`).
That keeps starts centred (every leg mid-workspace) and on a discrete set of relative
positions, which also helps the landability memo. A stance is accepted when its holes are
free and distinct, the stance checker accepts it and the support triangle of the first swing
(lf swings first, so rf, rb, lb) has a stability margin at least the threshold. A goal is
accepted when the nominal stance around it has four distinct free holes, so it is not off the
plate or inside a plugged region.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.base import ConfigError
from tubeclimb.config.task import LegName, TaskConfig
from tubeclimb.env.support import project_onto_region, snap_inside, support_halfplanes
from tubeclimb.geometry import to_world, triangle_margin

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything that fixes an episode: start base (mm), feet holes (ij), goal (mm), plugging.

    ``swing``: the leg that swings first (0 = lf, as every drawn episode starts); a path's next
    leg continues the swing cycle where the previous one stopped.
    """

    start_base: FloatArray
    feet_ij: IntArray
    goal: FloatArray
    plugging_seed: int | None = None
    swing: int = 0

    def as_dict(self) -> dict[str, Any]:
        """Plain values for ``info`` and result files."""
        return {
            "start_base": [float(v) for v in self.start_base],
            "feet_ij": [[int(v) for v in row] for row in self.feet_ij],
            "goal": [float(v) for v in self.goal],
            "plugging_seed": self.plugging_seed,
            # Only when set, so that the records (and cache keys) of drawn episodes stay as
            # they were.
            **({"swing": int(self.swing)} if self.swing else {}),
        }

    def same_as(self, other: EpisodeSpec) -> bool:
        """Equality on values (numpy fields make ``==`` ambiguous)."""
        return (
            np.array_equal(self.start_base, other.start_base)
            and np.array_equal(self.feet_ij, other.feet_ij)
            and np.array_equal(self.goal, other.goal)
            and self.plugging_seed == other.plugging_seed
            and self.swing == other.swing
        )


class EpisodeSampler:
    """Draws :class:`EpisodeSpec` from a task's distribution and builds its evaluation list.

    ``plate_for(seed)`` returns the plate of an episode (plugged from ``seed`` when the task has
    random plugging); ``feasible(base (M, 2), feet (M, 4, 2)) -> (M,) bool`` is the stance
    test (the environment's, so starts obey the same model as every step); ``accept(spec,
    plate)`` is an extra test the environment adds (the first swing leg must have a landable
    foot-point).

    This class places starts with numpy, the reference route;
    :class:`tubeclimb.env.compiled.sampler.CompiledEpisodeSampler` overrides :meth:`start_base`
    and :meth:`free_holes` with their compiled twins (the same rules).
    """

    def __init__(
        self,
        task: TaskConfig,
        base_plate: Any,
        robot: Any,
        feasible: Callable[[FloatArray, FloatArray], NDArray[np.bool_]],
        plate_for: Callable[[int | None], Any],
    ) -> None:
        self.task = task
        self.base_plate = base_plate
        self.robot = robot
        self.feasible = feasible
        self.plate_for = plate_for
        #: Names the task in one-line errors (an environment passes its task file's path).
        self.source = f"task {task.name}"
        self.yaw = float(task.base_yaw_rad)
        self.threshold = float(task.stability_threshold_mm)
        self.subdivisions = 16
        self._nominal = np.asarray(robot.nominal_feet, dtype=np.float64)
        self._nominal_mean = to_world(self._nominal.mean(axis=0), np.zeros(2), self.yaw)
        #: The nominal feet rotated into the plate frame: ``+ centre`` is ``to_world(nominal,
        #: centre, yaw)`` to the bit, one array call instead of a dozen per start or goal draw.
        self._nominal_world = to_world(self._nominal, np.zeros(2), self.yaw)

    def nominal_holes(self, base_xy: FloatArray, plate: Any) -> IntArray | None:
        """The holes nearest the nominal feet around ``base_xy`` (mm): (4, 2) ij when they are
        four distinct free holes, else None (the test of start stances and goals alike)."""
        return self.free_holes(self._nominal_world + base_xy, plate)

    def free_holes(self, feet_xy: FloatArray, plate: Any) -> IntArray | None:
        """The holes nearest the points ``feet_xy`` (4, 2) (mm) when they are four distinct
        free holes, else None."""
        feet_ij = plate.lattice.nearest_ij(feet_xy)
        if len({(int(i), int(j)) for i, j in feet_ij}) < 4:
            return None
        if not bool(np.all(plate.is_free(feet_ij))):
            return None
        return feet_ij

    def stands(self, base_xy: FloatArray, feet_xy: FloatArray) -> bool:
        """The stance checker accepts base (2,) and feet (4, 2) (mm), and the first swing's
        support triangle (rf, rb, lb) holds the base with margin >= threshold."""
        if not bool(self.feasible(base_xy[None], feet_xy[None])[0]):
            return False
        return float(triangle_margin(base_xy, feet_xy[1:4])) >= self.threshold

    def stance_at(self, base_xy: FloatArray, plate: Any) -> tuple[FloatArray, IntArray] | None:
        """The start stance around ``base_xy`` (mm) on ``plate``: (base, feet ij), or None."""
        feet_ij = self.nominal_holes(base_xy, plate)
        if feet_ij is None:
            return None
        feet_xy = plate.lattice.to_xy(feet_ij)
        centred = feet_xy.mean(axis=0) - self._nominal_mean
        base = self.start_base(feet_xy, centred, plate)
        return None if base is None else (base, feet_ij)

    def start_base(self, feet_xy: FloatArray, centred: FloatArray, plate: Any) -> FloatArray | None:
        """The start base of feet ``feet_xy`` (4, 2) around ``centred`` (mm), or None (numpy,
        :mod:`tubeclimb.env.support`)."""
        # A centred base has margin 0 in every support triangle (it lies on both diagonals):
        # shift the weight onto the first support triangle, as before any first swing.
        normals, offsets = support_halfplanes(feet_xy[None, 1:4], self.yaw, 0.0, self.threshold)
        base, ok = project_onto_region(centred, normals, offsets)
        if not ok[0]:
            return None
        basis = np.column_stack([plate.lattice.a1, plate.lattice.a2])
        base = snap_inside(base, normals, offsets, basis, self.subdivisions)[0]
        return base if self.stands(base, feet_xy) else None

    def goal_ok(self, goal: FloatArray, plate: Any) -> bool:
        """A goal is usable when the nominal stance around it has four distinct free holes."""
        return self.nominal_holes(goal, plate) is not None

    def _draw_start(self, rng: np.random.Generator, plate: Any) -> FloatArray:
        x0, y0, x1, y1 = plate.bounds
        region = self.task.start_goal.start_region
        if region is not None:
            x0, y0 = max(x0, region[0]), max(y0, region[1])
            x1, y1 = min(x1, region[2]), min(y1, region[3])
        return np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)])

    def sample(
        self,
        rng: np.random.Generator,
        accept: Callable[[EpisodeSpec, Any], bool] | None = None,
        source: str | None = None,
    ) -> tuple[EpisodeSpec, Any]:
        """One episode and its plate; raise :class:`ConfigError` if the task cannot produce one.

        ``source`` names the task in errors (default :attr:`source`): the sampler is shared by
        every env of a task, so the file an env was built from is the env's to give.

        With random plugging, a plugging that leaves no start and goal in ``max_tries`` draws
        is redrawn (``plugging.max_redraws`` times at most): a heavily plugged plate sometimes
        blocks every start, and that is a property of the draw, not an error of the task. The
        redraws come from ``rng`` too, so a reset stays a function of its seed; a plugging that
        does yield an episode consumes ``rng`` exactly as without redraws.
        """
        source = self.source if source is None else source
        sg = self.task.start_goal
        plug = self.task.plugging
        pluggings = 1 if plug is None else 1 + plug.max_redraws
        for _ in range(pluggings):
            seed = int(rng.integers(0, 2**31 - 1)) if plug is not None else None
            plate = self.plate_for(seed)
            spec = self._sample_on(plate, seed, rng, accept)
            if spec is not None:
                return spec, plate
        if plug is not None:
            raise ConfigError(
                f"{source}: plugging.fraction: {plug.fraction:g}: no valid start and goal "
                f"on {pluggings} random pluggings of {sg.max_tries} draws each (allowed: a "
                "fraction that leaves room to stand, or a larger start_goal.start_region, "
                "max_tries or plugging.max_redraws)"
            )
        raise ConfigError(
            f"{source}: start_goal: no valid start and goal in {sg.max_tries} draws "
            "(start_region, distance_mm or direction_rad do not fit the plate)"
        )

    def _sample_on(
        self,
        plate: Any,
        seed: int | None,
        rng: np.random.Generator,
        accept: Callable[[EpisodeSpec, Any], bool] | None,
    ) -> EpisodeSpec | None:
        """An episode on ``plate`` within ``start_goal.max_tries`` draws, or None."""
        sg = self.task.start_goal
        for _ in range(sg.max_tries):
            stance = self.stance_at(self._draw_start(rng, plate), plate)
            if stance is None:
                continue
            base, feet = stance
            dist = rng.uniform(*sg.distance_mm)
            angle = self.yaw + rng.uniform(*sg.direction_rad)
            goal = base + dist * np.array([np.cos(angle), np.sin(angle)])
            if not self.goal_ok(goal, plate):
                continue
            spec = EpisodeSpec(base, feet, goal, seed)
            if accept is None or accept(spec, plate):
                return spec
        return None

    def evaluation_episodes(
        self, accept: Callable[[EpisodeSpec, Any], bool] | None = None, source: str | None = None
    ) -> list[EpisodeSpec]:
        """The task's fixed evaluation cases, identical on every call and machine; ``source``
        names the task in errors (default :attr:`source`)."""
        source = self.source if source is None else source
        ev = self.task.evaluation
        if ev.episodes is None:
            rng = np.random.default_rng(ev.seed)
            return [self.sample(rng, accept, source)[0] for _ in range(ev.count)]
        out = []
        for k, case in enumerate(ev.episodes):
            seed = case.plugging_seed if self.task.plugging is not None else None
            plate = self.plate_for(seed)
            start = np.asarray(case.start, dtype=np.float64)
            if case.feet is None:
                stance = self.stance_at(start, plate)
            else:
                feet_ij = start_holes(case.feet, plate, f"{source}: evaluation.episodes.{k}")
                stance = self.stance_with(start, feet_ij, plate)
            if stance is None:
                raise ConfigError(
                    f"{source}: evaluation.episodes.{k}.start: no valid stance "
                    f"around {case.start} mm on this plate"
                )
            out.append(EpisodeSpec(stance[0], stance[1], np.asarray(case.goal, float), seed))
        return out

    def stance_with(
        self, base_xy: FloatArray, feet_ij: IntArray, plate: Any
    ) -> tuple[FloatArray, IntArray] | None:
        """The given stance (base mm, feet holes) when it :meth:`stands`."""
        return (base_xy, feet_ij) if self.stands(base_xy, plate.lattice.to_xy(feet_ij)) else None


def start_holes(feet: dict[LegName, tuple[int, int]], plate: Any, source: str) -> IntArray:
    """Lattice coordinates (4, 2) of explicit start holes given as (row, column) per leg.

    A hole that cannot take a toe (off the plate, plugged, in a keep-out) or one shared by two
    feet is a user mistake in the task file: one line naming the key and what is allowed.
    """
    legs: tuple[LegName, ...] = ("lf", "rf", "rb", "lb")
    rowcol = np.array([feet[leg] for leg in legs], dtype=np.int64)
    feet_ij = plate.lattice.rowcol_to_ij(rowcol)
    for leg, ij in zip(legs, feet_ij, strict=True):
        problem = plate.foothold_problem(ij)
        if problem is not None:
            raise ConfigError(f"{source}.feet.{leg}: {problem}; a foot needs a free hole")
    if len({tuple(int(v) for v in rc) for rc in rowcol}) < 4:
        raise ConfigError(f"{source}.feet: two feet share a hole; each foot needs its own hole")
    return feet_ij
