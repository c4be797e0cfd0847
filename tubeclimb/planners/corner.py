"""The heading at a path corner: TOPSIS over the turns the robot can actually make.

:class:`~tubeclimb.planners.turning.BaseTurningPlanner` ranks candidate yaws from criteria it
gets through a callback; this module supplies that callback for a real stance on a real plate.
For each candidate yaw the turn is planned in place (:mod:`tubeclimb.planners.turn_in_place`);
a yaw the robot cannot turn to is infeasible (removed before ranking), and for the others the
criteria are read off the stance after the turn:

- stability: signed distance (mm) of the base inside the support triangle of the first swing
  (lf swings first, so the triangle of rf, rb, lb);
- footholds: the number of landable actions of that swing at the new heading, from the landing
  oracle of that heading, toward a goal far along the next path segment;
- joint margin: the smallest distance of any joint to its limit (rad).

The current yaw is always a candidate (no turn: walk the next segment sideways or backwards),
so the planner decides between turning and not turning from the same criteria. Candidates
default to the lattice's nearest-neighbour directions, the headings where a policy trained at
yaw 0 applies unchanged (:mod:`tubeclimb.robot.headings`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.planners.turn_in_place import TurnPlan, plan_turn, support_margin
from tubeclimb.planners.turning import (
    BaseTurningPlanner,
    TurningCriteria,
    TurningPlan,
    lattice_directions,
    wrap_angle,
)

#: Distance (mm) of the goal used to count footholds along the next segment.
FAR_GOAL = 1000.0


@dataclass(frozen=True)
class CornerDecision:
    """The chosen heading (``ranking.yaw``) and the turn that reaches it (None: no turn)."""

    ranking: TurningPlan
    turn: TurnPlan | None
    turns: dict[float, TurnPlan]


def _criteria(
    world: Any,
    base: NDArray[np.float64],
    feet_ij: NDArray[np.int64],
    yaw: float,
    heading: float,
    turn: TurnPlan | None,
) -> tuple[bool, float, float, float]:
    """(feasible, stability mm, footholds, joint margin rad) after turning to ``yaw``."""
    lat = world.plate.lattice
    if turn is not None and not turn.ok:
        return False, 0.0, 0.0, 0.0
    end_base = base if turn is None or turn.end_base is None else turn.end_base
    feet = feet_ij if turn is None else turn.feet_ij
    feet_xy = lat.to_xy(feet)
    rep = world.checker.check(end_base, yaw, feet_xy)
    if not rep.ok[0]:
        return False, 0.0, 0.0, 0.0
    q = rep.q[0]
    rb = world.robot
    margin_q = float(
        np.min(
            np.minimum(
                np.minimum(q[:, 0] - rb.hip_limits[:, 0], rb.hip_limits[:, 1] - q[:, 0]),
                np.minimum(q[:, 1] - rb.knee_limits[:, 0], rb.knee_limits[:, 1] - q[:, 1]),
            )
        )
    )
    stab = support_margin(end_base, feet_xy[1:])
    goal = end_base + FAR_GOAL * np.array([math.cos(heading), math.sin(heading)])
    oracle = world.at_heading(yaw).oracle
    table = oracle.evaluate(world.plate, end_base, feet, 0, goal)
    return True, stab, float(table.n_landable), margin_q


def corner_heading(
    world: Any,
    base: NDArray[np.float64],
    yaw: float,
    feet_ij: NDArray[np.int64],
    heading: float,
    planner: BaseTurningPlanner | None = None,
    max_misalignment: float = math.pi,
    planned: dict[float, TurnPlan] | None = None,
    **turn_options: Any,
) -> CornerDecision:
    """Choose the base yaw for a path segment of direction ``heading`` (rad) from the stance
    (``base`` mm, ``yaw`` rad, ``feet_ij``), and plan the turn to it.

    ``max_misalignment`` (rad): the largest angle between the base heading and the direction of
    travel that the gait planner handles (a learned policy: the direction range of its training
    task); candidates beyond it are infeasible and not even planned. When no candidate is that
    well aligned, the best-aligned ones stay candidates.

    ``planned``: turns already planned from this stance, by candidate yaw (a previous
    decision's ``turns``, e.g. under a tighter ``max_misalignment``); they are not planned again.
    """
    lat = world.plate.lattice
    planner = planner or BaseTurningPlanner(candidate_yaws=lattice_directions(lat.a1, lat.a2))
    base = np.asarray(base, dtype=np.float64)
    feet_ij = np.asarray(feet_ij, dtype=np.int64)
    turns: dict[float, TurnPlan] = dict(planned or {})

    def evaluate(yaws: NDArray[np.float64]) -> TurningCriteria:
        off = np.abs(wrap_angle(yaws - heading))
        allowed = off <= max_misalignment + 1e-9
        if not allowed.any():
            allowed = off <= off.min() + 1e-9
        rows = []
        for y, ok in zip(yaws.tolist(), allowed.tolist(), strict=True):
            if not ok:
                rows.append((False, 0.0, 0.0, 0.0))
                continue
            if abs(float(wrap_angle(y - yaw))) < 1e-9:
                rows.append(_criteria(world, base, feet_ij, yaw, heading, None))
                continue
            # The candidate as the yaw the turn ends at (the shorter way from ``yaw``).
            target = yaw + float(wrap_angle(y - yaw))
            turn = turns.get(y)
            if turn is None:
                turn = turns[y] = plan_turn(world, base, yaw, feet_ij, target, **turn_options)
            rows.append(_criteria(world, base, feet_ij, target, heading, turn))
        arr = np.array(rows, dtype=np.float64).reshape(-1, 4)
        return TurningCriteria(
            stability_margin=arr[:, 1],
            feasible_footholds=arr[:, 2],
            joint_limit_margin=arr[:, 3],
            feasible=arr[:, 0].astype(bool),
        )

    ranking = planner.plan(yaw, heading, evaluate)
    chosen = None if abs(float(wrap_angle(ranking.yaw - yaw))) < 1e-9 else turns[ranking.yaw]
    return CornerDecision(ranking, chosen, turns)
