"""Search planners on the gait MDP's own model: the exact optimum and a greedy baseline.

Both plan on :class:`tubeclimb.env.search_model.SearchModel`, which asks the environment's
landing oracle and oscillation monitor, so a plan is a sequence of env actions that replays as
planned (tests replay every plan through the env, PyBullet re-check included).

**exact** (:func:`exact_plan`): A* over stances (base, four feet, swing leg), unit cost per foot
move, the goal being the env's success test, at most ``max_steps`` moves. The env also fails an
episode on oscillation (swing backtrack A -> B -> A, no progress over a window), rules that
depend on history, not on the stance. So the search runs in two phases:

1. A* over stances alone, a relaxation: its optimum is a lower bound of the true one. If its plan
   passes the oscillation rules (checked by the env's own monitor), it is optimal for the env too.
2. Otherwise A* again with the monitor's history in the state (exact, larger).

A budget (expanded nodes, seconds) that runs out gives status ``budget_exhausted`` with the best
lower bound (the smallest ``g + h`` left open: some state of an optimal plan is always open with
its optimal ``g``, so that minimum never exceeds the optimum) and no plan: a plan is returned as
optimal only when A* proved it so.

**Heuristic** (:class:`MoveBound`), admissible. Every base the env reaches after a move lies,
in the heading frame, in the square of half-size ``m`` around the feet centre minus the nominal
offset (the stable region's box, :meth:`SearchModel.centre_box`); success puts it within
``tol`` of the goal. So at the goal the feet centre ``c_T`` satisfies, for any unit direction
``u``, ``u . c_T >= u . (g + n) - m |u|_1 - tol``, while each move shifts ``u . c`` by at most
``max_o (u . o) / 4`` over the swing leg's valid offsets ``o``. The fewest moves (legs in their
fixed order) whose shifts add up to ``u . (g + n - c) - m |u|_1 - tol`` is a lower bound on the
moves left; the heuristic is the largest over 16 directions, and at least 1 off the goal. Without
a ``max_offset`` limit the square does not exist, and the bound is 1 (Dijkstra).

**greedy** (:func:`greedy_plan`): the landable foot-point whose base target advances most along
the start-goal direction, ties (to 1 nm) broken by the larger stability margin, then the smaller
action index; it plays until the env would end the episode.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tubeclimb.env.search_model import Move, SearchModel, Stance

OPTIMAL = "optimal"
BUDGET = "budget_exhausted"
UNREACHABLE = "unreachable"
SOLVED = "solved"
FAILED = "failed"

#: Default node and time budgets of :func:`exact_plan`.
NODE_BUDGET = 50_000
TIME_BUDGET_S = 30.0
#: Directions (heading frame) the heuristic's bound is taken over.
N_DIRECTIONS = 16


@dataclass(frozen=True)
class PlanResult:
    """A planner's answer for one case.

    ``status``: ``optimal`` (``cost`` is the exact minimum and ``actions`` a plan of that cost),
    ``budget_exhausted`` (no plan; ``lower_bound`` <= the minimum), ``unreachable`` (no plan
    within ``max_steps`` under the env's rules), or, for greedy, ``solved`` / ``failed``
    (``reason``: the env's termination reason).
    """

    status: str
    actions: tuple[int, ...] = ()
    stances: tuple[Stance, ...] = ()
    cost: int | None = None
    lower_bound: int = 0
    expanded: int = 0
    seconds: float = 0.0
    phase: int = 0
    reason: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def solved(self) -> bool:
        """Whether a plan reaching the goal came back."""
        return self.status in (OPTIMAL, SOLVED)


class MoveBound:
    """The admissible lower bound on the moves left (see the module docstring)."""

    def __init__(self, model: SearchModel) -> None:
        self.model = model
        angles = np.arange(N_DIRECTIONS) * (2.0 * math.pi / N_DIRECTIONS)
        self.dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)  # heading frame
        self.box = model.centre_box()
        # The feet centre is linear in the holes: heading-frame centre = mean(ij) @ basis_h.T.
        self.basis_h = model.to_heading(model.oracle.basis.T).T
        offsets = model.leg_offsets_heading()
        # reach[d, j]: the most one move of leg j can shift u_d . (feet centre), mm (>= 0)
        reach = np.array(
            [[max((o @ u).max() / 4.0, 0.0) if len(o) else 0.0 for o in offsets] for u in self.dirs]
        )
        steps = model.max_steps + 1
        # cum[k, d, t]: the most t moves from swing leg k can shift u_d . centre
        cum = np.zeros((4, N_DIRECTIONS, steps + 1))
        for k in range(4):
            order = [(k + i) % 4 for i in range(steps)]
            cum[k, :, 1:] = np.cumsum(reach[:, order], axis=1)
        self.cum = cum
        self.unreachable = steps
        if self.box is not None:
            m, n = self.box
            goal_h = model.to_heading(model.goal[None])[0]
            # u . (g + n) - m |u|_1 - tol, per direction
            self.target = (
                self.dirs @ (goal_h + n) - m * np.abs(self.dirs).sum(axis=1) - model.tolerance
            )

    def __call__(self, stance: Stance) -> int:
        """Lower bound on the moves from ``stance`` to a goal stance (0 at a goal)."""
        return self.batch([stance])[0]

    def batch(self, stances: list[Stance]) -> list[int]:
        """:meth:`__call__` of several stances in one vectorised pass."""
        model = self.model
        goal = [model.is_goal(s) for s in stances]
        if self.box is None:
            return [0 if g else 1 for g in goal]
        feet = np.array([s.feet for s in stances], dtype=np.float64)  # (C, 4, 2)
        centre = feet.mean(axis=1) @ self.basis_h.T  # (C, 2) heading frame
        need = self.target[None] - centre @ self.dirs.T  # (C, D) mm still to advance
        swing = np.array([s.swing for s in stances])
        enough = self.cum[swing] >= (need - 1e-9)[..., None]  # (C, D, T + 1)
        first = np.where(enough.any(axis=-1), enough.argmax(axis=-1), self.unreachable)
        bound = np.maximum(first.max(axis=1), 1)
        return [0 if g else int(b) for g, b in zip(goal, bound.tolist(), strict=True)]


@dataclass
class _Node:
    stance: Stance
    g: int
    parent: _Node | None
    action: int | None
    monitor: Any = None


def exact_plan(
    model: SearchModel,
    node_budget: int = NODE_BUDGET,
    time_budget: float = TIME_BUDGET_S,
    heuristic: MoveBound | None = None,
) -> PlanResult:
    """The minimum number of foot moves to the goal, and a plan (see the module docstring)."""
    start_time = time.perf_counter()
    h = MoveBound(model) if heuristic is None else heuristic
    first = _astar(model, h, node_budget, time_budget, history=False, started=start_time)
    if first.status != OPTIMAL or _passes_monitor(model, first.stances):
        return _with_time(first, start_time, phase=1)
    spent = first.expanded
    second = _astar(
        model,
        h,
        node_budget - spent,
        time_budget,
        history=True,
        started=start_time,
        floor=first.cost or 0,
    )
    return _with_time(second, start_time, phase=2, expanded=spent + second.expanded)


def _with_time(
    result: PlanResult, started: float, phase: int, expanded: int | None = None
) -> PlanResult:
    return PlanResult(
        result.status,
        result.actions,
        result.stances,
        result.cost,
        result.lower_bound,
        result.expanded if expanded is None else expanded,
        time.perf_counter() - started,
        phase,
        result.reason,
        result.extra,
    )


def _astar(
    model: SearchModel,
    h: MoveBound,
    node_budget: int,
    time_budget: float,
    history: bool,
    started: float,
    floor: int = 0,
) -> PlanResult:
    """A* with reopening (the bound is admissible; consistency is not needed for optimality)."""
    start = model.start()
    root = _Node(start, 0, None, None, model.monitor() if history else None)
    counter = itertools.count()
    best_g: dict[Any, int] = {_key(root, history): 0}
    open_heap = [(max(h(start), 1, floor), 0, next(counter), root)]
    expanded = 0
    limit = model.max_steps
    while open_heap:
        f, _, _, node = heapq.heappop(open_heap)
        if best_g.get(_key(node, history), math.inf) < node.g:
            continue  # a shorter route to this state was found after this entry was pushed
        if node.g > 0 and model.is_goal(node.stance):
            actions, stances = _path(node)
            return PlanResult(OPTIMAL, actions, stances, node.g, node.g, expanded)
        if expanded >= node_budget or time.perf_counter() - started > time_budget:
            return PlanResult(BUDGET, lower_bound=max(f, floor), expanded=expanded)
        expanded += 1
        moves = model.moves(node.stance)
        bounds = h.batch([m.stance for m in moves]) if moves else []
        for move, hv in zip(moves, bounds, strict=True):
            g = node.g + 1
            if g + hv > limit:
                continue
            monitor = None
            if history:
                monitor = node.monitor.copy()
                reason = monitor.update(
                    node.stance.swing, np.array(move.from_ij), np.array(move.to_ij), move.distance
                )
                if reason is not None and hv > 0:
                    continue  # the env ends the episode there as a failure
            child = _Node(move.stance, g, node, move.action, monitor)
            key = _key(child, history)
            if best_g.get(key, math.inf) <= g:
                continue
            best_g[key] = g
            heapq.heappush(open_heap, (g + hv, -g, next(counter), child))
    return PlanResult(UNREACHABLE, lower_bound=limit + 1, expanded=expanded)


def _key(node: _Node, history: bool) -> Any:
    key = node.stance.key()
    return (key, node.monitor.history_key()) if history else key


def _path(node: _Node) -> tuple[tuple[int, ...], tuple[Stance, ...]]:
    actions, stances = [], []
    cur: _Node | None = node
    while cur is not None:
        stances.append(cur.stance)
        if cur.action is not None:
            actions.append(cur.action)
        cur = cur.parent
    return tuple(reversed(actions)), tuple(reversed(stances))


def _passes_monitor(model: SearchModel, stances: tuple[Stance, ...]) -> bool:
    """Whether the env's oscillation monitor lets the plan through to its last (goal) stance."""
    monitor = model.monitor()
    for i, (a, b) in enumerate(itertools.pairwise(stances)):
        reason = monitor.update(
            a.swing, np.array(a.feet[a.swing]), np.array(b.feet[a.swing]), model.distance(b)
        )
        if reason is not None and i < len(stances) - 2:
            return False
    return True


def greedy_choice(moves: list[Move], before: Stance, direction: np.ndarray) -> Move:
    """The move of most progress along ``direction`` (mm, 1 nm ties), then margin, then index."""

    def score(m: Move) -> tuple[float, float, int]:
        progress = (m.stance.base[0] - before.base[0]) * direction[0] + (
            m.stance.base[1] - before.base[1]
        ) * direction[1]
        return (round(progress * 1e6), m.margin, -m.action)

    return max(moves, key=score)


def greedy_plan(model: SearchModel) -> PlanResult:
    """Play the greedy rule on the model until the env would end the episode."""
    started = time.perf_counter()
    stance = model.start()
    line = model.goal - stance.base_array
    norm = float(np.hypot(*line))
    direction = line / norm if norm > 0 else np.array([math.cos(model.yaw), math.sin(model.yaw)])
    monitor = model.monitor()
    actions: list[int] = []
    stances = [stance]
    reason: str | None = None
    while True:
        moves = model.moves(stance, margins=True)
        if not moves:
            reason = "stuck"
            break
        move = greedy_choice(moves, stance, direction)
        actions.append(move.action)
        stances.append(move.stance)
        prev, stance = stance, move.stance
        if model.is_goal(stance):
            reason = "success"
            break
        reason = monitor.update(
            prev.swing, np.array(move.from_ij), np.array(move.to_ij), move.distance
        )
        if reason is not None:
            break
        if len(actions) >= model.max_steps:
            reason = "max_steps"
            break
    solved = reason == "success"
    return PlanResult(
        SOLVED if solved else FAILED,
        tuple(actions),
        tuple(stances),
        len(actions) if solved else None,
        0,
        len(actions),
        time.perf_counter() - started,
        0,
        reason,
    )
