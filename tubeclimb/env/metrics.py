"""Per-step and per-episode metrics, one definition for every method (see notes/domain.md).

- stride length (mm): distance the swing foot moved in the step (centre to centre of holes).
- stability margin (mm): signed distance from the base centre, after the step's base motion, to
  the nearest edge of the support triangle that holds the robot during the next swing
  (positive inside); the step is *stable* when the margin is at least the threshold.
- steps: valid foot moves in the episode (an invalid action is counted apart, not as a step).
- stability rate: share of steps that were stable.
- overall return: undiscounted sum of the rewards of the episode (the "overall score").
- deviation (mm): distance of the base to the straight start-goal *segment*, over every sample
  of the base trajectory (the start included); samples are evenly spaced along the path, so
  the mean approximates the path-length average. Max and mean are reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.geometry import point_segment_distance

FloatArray = NDArray[np.float64]
#: Smallest squared segment length (mm^2): a zero-length segment is its start point.
_EPS = 1e-12


@dataclass
class EpisodeMetrics:
    """Accumulates one episode; :meth:`summary` is ``info["episode_metrics"]`` at its end."""

    start: FloatArray
    goal: FloatArray
    stability_threshold: float
    steps: int = 0
    invalid_actions: int = 0
    episode_return: float = 0.0
    strides: list[float] = field(default_factory=list)
    margins: list[float] = field(default_factory=list)
    deviations: list[float] = field(default_factory=list)
    pybullet_rejections: int = 0

    def __post_init__(self) -> None:
        self.deviations.append(0.0)  # the start is an end of the start-goal segment
        ax, ay = float(self.start[0]), float(self.start[1])
        ux, uy = float(self.goal[0]) - ax, float(self.goal[1]) - ay
        self._segment = (ax, ay, ux, uy, max(ux * ux + uy * uy, _EPS))

    def deviation(self, points: FloatArray) -> FloatArray:
        """Distances (mm) of ``points`` (K, 2) to the start-goal segment."""
        return point_segment_distance(points, self.start, self.goal)

    def _deviations(self, points: list[list[float]]) -> list[float]:
        """:meth:`deviation` of a few points as plain floats (the per-step path: a trajectory
        has a handful of samples, too few for numpy to pay off)."""
        ax, ay, ux, uy, den = self._segment
        out = []
        for x, y in points:
            px, py = x - ax, y - ay
            t = min(max((px * ux + py * uy) / den, 0.0), 1.0)
            dx, dy = px - t * ux, py - t * uy
            out.append(math.sqrt(dx * dx + dy * dy))
        return out

    def record_step(
        self,
        stride: float,
        margin: float,
        trajectory: FloatArray,
        reward: float,
        deviations: FloatArray | None = None,
    ) -> None:
        """Add one valid step; ``trajectory`` (K, 2) starts at the previous base position.

        ``deviations`` (K - 1,): :meth:`deviation` of ``trajectory[1:]`` when the caller has
        them already (the environment's compiled step computes them).
        """
        self.steps += 1
        self.strides.append(stride)
        self.margins.append(margin)
        if deviations is None:
            self.deviations.extend(self._deviations(trajectory[1:].tolist()))
        else:
            self.deviations.extend(deviations.tolist())
        self.episode_return += reward

    def record_invalid(self, reward: float) -> None:
        """Add an invalid action (no move happens)."""
        self.invalid_actions += 1
        self.episode_return += reward

    def summary(self, success: bool, reason: str) -> dict[str, Any]:
        """The episode's metrics as plain Python values.

        Means by ``math.fsum`` over plain lists (exactly rounded sums): an episode has a few
        dozen values, for which numpy's per-call overhead is most of the cost.
        """
        n, margins = self.steps, self.margins
        stable = sum(1 for m in margins if m >= self.stability_threshold)
        return {
            "success": bool(success),
            "steps": n,
            "mean_stride_length": _mean(self.strides),
            "stability_rate": stable / len(margins) if margins else 0.0,
            "mean_stability_margin": _mean(margins),
            "overall_return": float(self.episode_return),
            "max_deviation": float(max(self.deviations)),
            "mean_deviation": _mean(self.deviations),
            "invalid_actions": self.invalid_actions,
            "pybullet_rejections": self.pybullet_rejections,
            "termination_reason": reason,
        }


def _mean(values: list[float]) -> float:
    """Mean of a list (0.0 for an empty one), exactly rounded sum."""
    return math.fsum(values) / len(values) if values else 0.0
