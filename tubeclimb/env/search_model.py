"""The gait MDP as a deterministic transition model, for search planners.

A search needs what the environment decides at every step, and nothing it decides must be
copied: a copy drifts. So :class:`SearchModel` asks the environment's own objects, the task's
:class:`~tubeclimb.env.masks.LandingOracle` (landability and the base target of every landable
foot-point, i.e. the base motion planner's outcome) and the
:class:`~tubeclimb.env.termination.OscillationMonitor` (swing backtrack and no-progress rules).
The step itself is the environment's: after action ``a`` of swing leg ``k`` the swing foot is in
``table.target_ij(a)``, the base at ``table.base_target[a]``, the swing leg ``(k + 1) % 4``; the
episode succeeds when the base is within ``success_tolerance_mm`` of the goal and is truncated
after ``max_steps`` moves.

It also exposes the constants of the rules an admissible heuristic may rely on (the action
offsets of each leg, the ``max_offset`` square around the feet centre that every base target
lies in), with the reason each holds, so that the planner argues from the model, not from a
second reading of the env's code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.episodes import EpisodeSpec
from tubeclimb.env.gait_env import TubeClimbEnv
from tubeclimb.env.support import REGION_TOL
from tubeclimb.env.termination import OscillationMonitor
from tubeclimb.geometry import triangle_margin

FloatArray = NDArray[np.float64]
#: Rounding of the base in a state key, 1/mm (1 nm), as the landability memo rounds it: two
#: routes to one stance may differ in the last bits of the base.
KEY_SCALE = 1e6


@dataclass(frozen=True, slots=True)
class Stance:
    """A state of the MDP without its history: base (mm), feet holes (ij), swing leg index."""

    base: tuple[float, float]
    feet: tuple[tuple[int, int], ...]
    swing: int

    def key(self) -> tuple[Any, ...]:
        """Hashable identity (base rounded to 1 nm)."""
        return (
            self.swing,
            self.feet,
            round(self.base[0] * KEY_SCALE),
            round(self.base[1] * KEY_SCALE),
        )

    @property
    def feet_array(self) -> NDArray[np.int64]:
        """The feet as an int array (4, 2)."""
        return np.array(self.feet, dtype=np.int64)

    @property
    def base_array(self) -> FloatArray:
        """The base as a float array (2,)."""
        return np.array(self.base, dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Move:
    """One landable action of a stance and where the env's step takes the robot."""

    action: int
    stance: Stance
    #: the moved foot's old and new hole (for the swing backtrack rule)
    from_ij: tuple[int, int]
    to_ij: tuple[int, int]
    #: base-to-goal distance after the move (mm)
    distance: float
    #: stability margin of the base in the next support triangle (mm)
    margin: float


class SearchModel:
    """One episode case of one environment as a transition model (see the module docstring).

    ``env`` supplies the task's world (oracle, plates); it is not stepped here. The plate is the
    case's (``world.plate_for(spec.plugging_seed)``), or ``plate`` when given (constructed
    plates in tests and studies).
    """

    def __init__(self, env: TubeClimbEnv, spec: EpisodeSpec, plate: Any = None) -> None:
        self.env = env
        self.spec = spec
        self.oracle = env.oracle
        self.plate = env.world.plate_for(spec.plugging_seed) if plate is None else plate
        self.goal = np.asarray(spec.goal, dtype=np.float64)
        term = env.task.termination
        self.termination = term
        self.tolerance = float(term.success_tolerance_mm)
        self.max_steps = int(term.max_steps)
        self.yaw = float(env.yaw)
        self.lattice = env.lattice
        self.start_distance = float(np.hypot(*(self.goal - spec.start_base)))

    # ------------------------------------------------------------------ transitions
    def start(self) -> Stance:
        """The case's start stance (its first swing leg, as ``reset`` sets it)."""
        return _stance(self.spec.start_base, self.spec.feet_ij, int(self.spec.swing))

    def distance(self, stance: Stance) -> float:
        """Base-to-goal distance (mm)."""
        return math.hypot(self.goal[0] - stance.base[0], self.goal[1] - stance.base[1])

    def is_goal(self, stance: Stance) -> bool:
        """The env's success test, made after every move."""
        return self.distance(stance) <= self.tolerance

    def moves(self, stance: Stance, margins: bool = False) -> list[Move]:
        """Every landable action of ``stance``, by the env's oracle, with the resulting stance.

        ``margins``: also compute each move's stability margin (greedy's tie-break; the exact
        search does not need it, and it is a third of an expansion's cost).
        """
        feet = stance.feet_array
        k = stance.swing
        table = self.oracle.evaluate(self.plate, stance.base_array, feet, k, self.goal)
        actions = np.flatnonzero(table.mask)
        if len(actions) == 0:
            return []
        nxt = (k + 1) % 4
        targets = table.base_target[actions]
        new_ij = table.targets_ij[actions]
        margin = np.zeros(len(actions))
        if margins:
            support = [leg for leg in range(4) if leg != nxt]
            tri = np.repeat(self.lattice.to_xy(feet)[None], len(actions), axis=0)
            tri[:, k] = self.lattice.to_xy(new_ij)
            margin = triangle_margin(targets, tri[:, support])
        dist = np.hypot(self.goal[0] - targets[:, 0], self.goal[1] - targets[:, 1])
        old = stance.feet[k]
        out = []
        for a, (bx, by), (i, j), d, mg in zip(
            actions.tolist(),
            targets.tolist(),
            new_ij.tolist(),
            dist.tolist(),
            margin.tolist(),
            strict=True,
        ):
            moved = list(stance.feet)
            moved[k] = (i, j)
            out.append(Move(a, Stance((bx, by), tuple(moved), nxt), old, (i, j), d, mg))
        return out

    def monitor(self) -> OscillationMonitor:
        """A fresh oscillation monitor of the task, reset at the start distance."""
        mon = OscillationMonitor(self.termination)
        mon.reset(self.start_distance)
        return mon

    # ------------------------------------------------------------------ heuristic constants
    def leg_offsets_heading(self) -> list[FloatArray]:
        """Each leg's valid action offsets (K_j, 2) in the heading frame (mm).

        Why a bound may use them: a move changes only the swing foot, by one of its leg's valid
        offsets (test 1 of the landability order), so no foot ever moves by anything else.
        """
        xy, valid = self.oracle.offsets_xy, self.oracle.leg_valid
        return [_to_heading(xy[valid[j]], self.yaw) for j in range(4)]

    def centre_box(self) -> tuple[float, FloatArray] | None:
        """``(m, n)``: every base target lies, in the heading frame, within ``m`` (L-infinity) of
        the feet centre minus ``n`` (the nominal offset); None when the task sets no limit.

        Why: the stable region (test 5) is intersected with the square of half-size
        ``max_offset`` around that centre (:func:`~tubeclimb.env.support.support_halfplanes`),
        and the base motion's end point must be inside the region (``in_region``, with its
        rounding slack, added to ``m`` here).
        """
        if self.oracle.max_offset is None:
            return None
        m = float(self.oracle.max_offset) + 2.0 * REGION_TOL
        return m, _to_heading(np.asarray(self.oracle.nominal_offset, float)[None], self.yaw)[0]

    def feet_xy(self, stance: Stance) -> FloatArray:
        """Hole centres (4, 2) of the feet (mm)."""
        return self.lattice.to_xy(stance.feet_array)

    def to_heading(self, points: FloatArray) -> FloatArray:
        """Plate-frame points (..., 2) in the heading frame."""
        return _to_heading(points, self.yaw)


def _stance(base: Any, feet: Any, swing: int) -> Stance:
    b = np.asarray(base, dtype=np.float64)
    f = np.asarray(feet, dtype=np.int64)
    return Stance((float(b[0]), float(b[1])), tuple((int(r[0]), int(r[1])) for r in f), swing)


def _to_heading(points: FloatArray, yaw: float) -> FloatArray:
    c, s = math.cos(yaw), math.sin(yaw)
    p = np.asarray(points, dtype=np.float64)
    return np.stack([p[..., 0] * c + p[..., 1] * s, p[..., 1] * c - p[..., 0] * s], axis=-1)
