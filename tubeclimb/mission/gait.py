"""One leg of an inspection path, walked by a gait planner: a learned policy or a search planner.

Every leg is an episode of the gait environment, at the base yaw the robot has on that leg, from
the stance the previous leg (or turn) ended in. The join between legs: a leg continues the swing
cycle where the previous one stopped (an episode may start at any swing leg), since a gait step
always leaves the base supported for the next swing. After a turn, whose last stance was not
made for any particular swing, the first leg in cycle order whose support triangle holds the
base with the stability threshold swings first; when none does, the base shifts onto lf's
support triangle (the start placement of the environment's own sampler, every sample of the
shift checked by the stance checker), a short base translation validated like any other.

- **policy**: the learned policy plays the leg. When it does not reach the leg's end (stuck,
  oscillation, out of steps) and the fallback is on, the exact planner takes the leg over from
  the same start stance; the leg records why (``fallback_reason``).
- **exact** / **greedy**: the search planners of :mod:`tubeclimb.planners.search` on the
  environment's own model. The exact search grows quickly with distance (docs/plan.md gives
  times), so a search planner walks a leg as sub-legs of at most ``max_leg_mm`` (default
  :data:`SEARCH_LEG_MM`), each optimal for its own start and end; their sum bounds the leg's
  optimum from above. A sub-leg whose search exhausts its node budget is halved; a split point
  the search proves unreachable (the base cannot end within the tolerance there) is skipped. A
  search plan is replayed through the environment, so a leg's stances and base trajectories are
  always the environment's.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.geometry import triangle_margin
from tubeclimb.mission.builder import Stance
from tubeclimb.mission.path import split_legs
from tubeclimb.mission.play import Policy, play_episode

FloatArray = NDArray[np.float64]

#: Longest sub-leg of a search planner, mm: exact search on the default rules takes about a
#: second at this distance (``make bench``: bench_search), and minutes beyond 300 mm.
SEARCH_LEG_MM = 150.0
#: Expanded-node budget of one exact sub-leg search. A node budget, not a time budget, so that
#: a plan does not depend on how busy the machine is.
SEARCH_NODE_BUDGET = 10_000
#: A sub-leg whose exact search exhausts its budget is halved, down to this length (mm).
MIN_SEARCH_LEG_MM = 40.0
#: How :meth:`SearchGait.episode`'s outcome starts when the exact search ran out of budget.
BUDGET_REASON = "exact search budget exhausted"
#: How the outcome starts when the exact search proved the sub-leg's end unreachable.
UNREACHABLE_REASON = "no plan within the task's max_steps"


class PlanFailed(Exception):
    """The path cannot be followed: one line naming the leg, the position and the reason."""


@dataclass(frozen=True)
class LegWalk:
    """A walked leg: its stances (the first is the stance before the join), who planned it."""

    stances: list[Stance]
    gait: str
    fallback_reason: str | None
    seconds: float
    #: the leg that swings next after the leg's last stance (0 = lf)
    next_swing: int

    @property
    def foot_moves(self) -> int:
        """Foot swings of the leg."""
        return sum(
            int(np.any(a.feet_ij != b.feet_ij, axis=1).sum())
            for a, b in zip(self.stances[:-1], self.stances[1:], strict=True)
        )


@dataclass(frozen=True)
class SearchGait:
    """A search planner (``exact`` or ``greedy``) with its sub-leg length and budgets."""

    kind: str
    max_leg_mm: float = SEARCH_LEG_MM
    node_budget: int = SEARCH_NODE_BUDGET
    #: seconds; a guard against a pathological case, far above what the node budget takes
    time_budget: float = 600.0

    def episode(self, env: Any, spec: EpisodeSpec, yaw: float) -> tuple[list[Stance], str]:
        """Plan one sub-leg on the environment's model and replay it: stances and outcome."""
        from tubeclimb.env.search_model import SearchModel
        from tubeclimb.planners import search

        options = {"episode": spec, "yaw": yaw}
        env.reset(options=options)  # the heading's world, so that the model reads its oracle
        model = SearchModel(env, spec)
        if self.kind == "exact":
            result = search.exact_plan(model, self.node_budget, self.time_budget)
        else:
            result = search.greedy_plan(model)
        if not result.solved:
            start = Stance(np.asarray(spec.start_base, float), yaw, np.asarray(spec.feet_ij))
            return [start], _search_failure(result)
        return play_episode(env, _scripted(result.actions), options)


class LegWalker:
    """Walks legs on one environment with a policy (and fallback) or a search planner."""

    def __init__(
        self,
        env: Any,
        policy: Policy | None,
        search: SearchGait,
        fallback: bool = True,
    ) -> None:
        self.env = env
        self.policy = policy
        self.search = search
        self.fallback = fallback

    def walk(
        self,
        where: str,
        base: FloatArray,
        yaw: float,
        feet: Any,
        goal: FloatArray,
        swing: int | None = None,
    ) -> LegWalk:
        """Walk from the stance (``base`` mm, ``yaw`` rad, ``feet`` ij) to ``goal`` (mm).

        ``swing``: the leg due to swing next (None after a turn: see the module docstring).
        ``where`` names the leg in errors ("leg 3 of 7 (segment 2)").
        """
        started = time.perf_counter()
        feet = np.asarray(feet, dtype=np.int64)
        fallback_reason = None
        if self.policy is not None:
            joined, k = self.join(where, base, yaw, feet, swing)
            options = {"episode": _spec(joined[-1], goal, k), "yaw": yaw}
            stances, reason = play_episode(self.env, self.policy, options)
            if reason == "success":
                stances = joined[:-1] + stances
                seconds = time.perf_counter() - started
                return LegWalk(stances, "policy", None, seconds, self._next_swing())
            if not self.fallback:
                raise PlanFailed(_stopped(where, stances[-1], goal, reason, self.env))
            fallback_reason = reason
        stances = [Stance(np.asarray(base, float), yaw, feet)]
        todo = list(split_legs(base, goal, self.search.max_leg_mm))
        while todo:
            sub = todo[0]
            last = stances[-1]
            joined, k = self.join(where, last.base, yaw, last.feet_ij, swing)
            part, reason = self.search.episode(self.env, _spec(joined[-1], sub, k), yaw)
            if (
                reason.startswith(BUDGET_REASON)
                and _length(joined[-1].base, sub) > MIN_SEARCH_LEG_MM
            ):
                todo.insert(0, (joined[-1].base + sub) / 2.0)  # halve the sub-leg, try again
                continue
            if reason.startswith(UNREACHABLE_REASON) and len(todo) > 1:
                # The base cannot end within the tolerance of this split point (the search
                # proved it): aim for the next one instead. The leg's own end is never dropped.
                todo.pop(0)
                continue
            stances += joined[1:] + part[1:]
            if reason != "success":
                raise PlanFailed(_stopped(where, stances[-1], sub, reason, self.env))
            swing = self._next_swing()
            todo.pop(0)
        seconds = time.perf_counter() - started
        return LegWalk(stances, self.search.kind, fallback_reason, seconds, self._next_swing())

    def join(
        self, where: str, base: FloatArray, yaw: float, feet: Any, swing: int | None
    ) -> tuple[list[Stance], int]:
        """The stances from ``base`` to where an episode can start, and its first swing leg
        (see the module docstring)."""
        here = Stance(np.asarray(base, float), yaw, np.asarray(feet, dtype=np.int64))
        if swing is not None:
            return [here], int(swing)
        world = self.env.task_world.at_heading(yaw)
        plate = world.plate
        feet_xy = plate.lattice.to_xy(here.feet_ij)
        threshold = float(self.env.task.stability_threshold_mm)
        if bool(world.checker.check(here.base[None], np.array([yaw]), feet_xy[None]).ok[0]):
            for k in range(4):
                support = np.delete(feet_xy, k, axis=0)
                if float(triangle_margin(here.base, support)) >= threshold:
                    return [here], k
        placed = world.sampler.start_base(feet_xy, here.base, plate)
        if placed is not None:
            step = float(world.planner.trajectory_step)
            n = max(1, math.ceil(float(np.hypot(*(placed - here.base))) / step))
            samples = here.base + (placed - here.base) * (np.arange(n + 1) / n)[:, None]
            if world.checker.check(samples, np.full(n + 1, yaw), feet_xy).ok.all():
                return [here, Stance(np.asarray(placed, float), yaw, here.feet_ij, samples)], 0
        raise PlanFailed(
            f"{where}: no base position near ({base[0]:.1f}, {base[1]:.1f}) mm that holds the "
            f"first swing (lf) with the stability threshold; {surroundings(plate, base)}"
        )

    def _next_swing(self) -> int:
        return int(self.env.state["swing"])


def surroundings(plate: Any, xy: FloatArray, radius: float = 300.0) -> str:
    """What is around ``xy`` (mm) for an error line: plugged and blocked holes within
    ``radius`` mm, and the nearest hole's (row, column)."""
    holes = np.asarray(plate.holes_within(np.asarray(xy, float), radius), dtype=np.int64)
    holes = holes.reshape(-1, 2)
    plugged = int(np.sum(plate.is_plugged(holes))) if len(holes) else 0
    blocked = int(np.sum(plate.in_keepout(holes))) if len(holes) else 0
    near = plate.nearest_hole(np.asarray(xy, float))
    if near is None:
        return f"no hole within {radius:.0f} mm"
    row, column = (int(v) for v in plate.lattice.ij_to_rowcol(near))
    text = f"{plugged} plugged holes"
    if blocked:
        text += f" and {blocked} holes in keep-outs"
    return f"{text} within {radius:.0f} mm of (row {row}, column {column})"


def _length(a: FloatArray, b: FloatArray) -> float:
    return float(np.hypot(*(np.asarray(b, float) - np.asarray(a, float))))


def _spec(stance: Stance, goal: FloatArray, swing: int) -> EpisodeSpec:
    return EpisodeSpec(
        np.asarray(stance.base, float),
        np.asarray(stance.feet_ij, np.int64),
        np.asarray(goal, float),
        swing=swing,
    )


def _scripted(actions: tuple[int, ...]) -> Policy:
    """A policy that plays ``actions`` in order (a search plan replayed through the env)."""
    it: Iterator[int] = iter(actions)

    def act(env: Any, obs: Any) -> int:
        return next(it)

    return act


def _search_failure(result: Any) -> str:
    from tubeclimb.planners import search

    if result.status == search.BUDGET:
        return (
            f"{BUDGET_REASON} after {result.expanded} nodes in "
            f"{result.seconds:.1f} s (at least {result.lower_bound} foot moves needed)"
        )
    if result.status == search.UNREACHABLE:
        return f"{UNREACHABLE_REASON} (exact search: unreachable)"
    return str(result.reason or result.status).replace("_", " ")


def _stopped(where: str, last: Stance, goal: FloatArray, reason: str, env: Any) -> str:
    gap = float(np.hypot(*(np.asarray(goal) - last.base)))
    why = reason.replace("_", " ")
    if reason == "stuck":
        why = "no landable foot-point"
    return (
        f"{where}: stopped at ({last.base[0]:.1f}, {last.base[1]:.1f}) mm, {gap:.1f} mm before "
        f"its end ({goal[0]:.1f}, {goal[1]:.1f}): {why}; "
        f"{surroundings(env.world.plate, last.base)}"
    )
