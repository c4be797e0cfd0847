"""The gait reward of the paper (section 4.4), as pure functions of a step's geometry.

Per step, with ``u`` the unit vector from the base (at the start of the step) to the goal:

    r = -c_step
        + w_prog * d / d_max                      progress, in [-1, 1] times w_prog
        - w_cb * l_cb / pitch                     centroid to base
        - w_cl * l_cl / pitch                     centroid to the start-goal line
        (+ success_reward | - failure_penalty | - invalid_action_penalty, terminal only)

- ``d = (foot_after - foot_before) . u`` (mm): positive when the swing foot moved toward the
  goal, negative away from it, zero across the motion direction. Measuring along the direction
  *to the goal* (not the fixed start-goal direction) makes overshooting cost reward, as the
  paper's "positive value indicates proximity to the target" asks.
- ``d_max = max_a offsets[a] . u`` over the swing leg's reachable offsets (the action set of
  that leg, fixed by the workspace): the largest progress one move could make.
- ``l_cb``: distance (mm) from the centroid of the support triangle that holds the robot while
  the *next* leg swings to the base centre after the base motion. Small means the base is well
  inside the triangle, so the toes carry even loads.
- ``l_cl``: distance (mm) from that centroid to the straight start-goal line: a support that
  stays on the path keeps the robot from drifting.
Both stability terms are penalties (subtracted, weights >= 0) normalised by the pitch so the
coefficients mean the same on every plate.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.task import RewardConfig

FloatArray = NDArray[np.float64]


class RewardTerms(NamedTuple):
    """The signed contributions of one step; ``total`` is what the agent receives.

    A named tuple (immutable, and built several times faster than a frozen dataclass: the
    environment makes two per step)."""

    step: float = 0.0
    progress: float = 0.0
    centroid_base: float = 0.0
    centroid_line: float = 0.0
    terminal: float = 0.0

    def with_terminal(self, terminal: float) -> RewardTerms:
        """The same step terms with the episode's terminal term."""
        return RewardTerms(self.step, self.progress, self.centroid_base, self.centroid_line,
                           terminal)

    @property
    def total(self) -> float:
        """Sum of the terms."""
        return self.step + self.progress + self.centroid_base + self.centroid_line + self.terminal

    def as_dict(self) -> dict[str, float]:
        """The terms and their total, for ``info``."""
        return {
            "step": self.step,
            "progress": self.progress,
            "centroid_base": self.centroid_base,
            "centroid_line": self.centroid_line,
            "terminal": self.terminal,
            "total": self.total,
        }


def motion_direction(base: FloatArray, goal: FloatArray, fallback: FloatArray) -> FloatArray:
    """Unit vector from ``base`` to ``goal``; ``fallback`` (a unit vector) when they coincide.

    Plain floats: per step this is a 2-vector, for which numpy's call overhead is most of the
    cost.
    """
    dx, dy = float(goal[0]) - float(base[0]), float(goal[1]) - float(base[1])
    norm = math.hypot(dx, dy)
    if norm < 1e-9:
        return np.asarray(fallback, dtype=np.float64)
    return np.array([dx / norm, dy / norm])


def max_progress(offsets_xy: FloatArray, valid: NDArray[np.bool_], direction: FloatArray) -> float:
    """``d_max``: the largest displacement along ``direction`` among the leg's valid offsets (mm).

    If no valid offset moves forward at all (never on a sane workspace), the longest offset is
    used so the progress term stays bounded.
    """
    return max_progress_of(offsets_xy[valid], direction)


def max_progress_of(valid_offsets_xy: FloatArray, direction: FloatArray) -> float:
    """:func:`max_progress` over the leg's valid offsets (K, 2) already selected (mm).

    The environment selects them once per leg instead of at every step.
    """
    along = valid_offsets_xy @ direction
    if along.size and float(along.max()) > 1e-9:
        return float(along.max())
    lengths = np.linalg.norm(valid_offsets_xy, axis=-1) if along.size else np.ones(1)
    return float(max(lengths.max(), 1e-9))


def point_line_distance(point: FloatArray, line_a: FloatArray, line_b: FloatArray) -> float:
    """Distance (mm) from ``point`` to the infinite line through ``line_a`` and ``line_b``."""
    ax, ay = float(line_a[0]), float(line_a[1])
    dx, dy = float(line_b[0]) - ax, float(line_b[1]) - ay
    rx, ry = float(point[0]) - ax, float(point[1]) - ay
    norm = math.hypot(dx, dy)
    if norm < 1e-9:
        return math.hypot(rx, ry)
    return abs(dx * ry - dy * rx) / norm


def centroid_distances(
    support_tri: FloatArray, base: FloatArray, line_a: FloatArray, line_b: FloatArray
) -> tuple[float, float]:
    """``(l_cb, l_cl)`` in mm for the support triangle (3, 2) and the base after the motion."""
    (ax, ay), (bx, by), (cx, cy) = np.asarray(support_tri, dtype=np.float64).tolist()
    centroid = (((ax + bx) + cx) / 3.0, ((ay + by) + cy) / 3.0)
    l_cb = math.hypot(centroid[0] - float(base[0]), centroid[1] - float(base[1]))
    return l_cb, point_line_distance(centroid, line_a, line_b)  # type: ignore[arg-type]


def step_reward(
    cfg: RewardConfig, pitch: float, progress_mm: float, d_max: float, l_cb: float, l_cl: float
) -> RewardTerms:
    """The non-terminal reward terms of a valid step (see the module docstring)."""
    return RewardTerms(
        step=-cfg.step_penalty,
        progress=cfg.progress_weight * progress_mm / d_max,
        centroid_base=-cfg.centroid_base_weight * l_cb / pitch,
        centroid_line=-cfg.centroid_line_weight * l_cl / pitch,
    )
