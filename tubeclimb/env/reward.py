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

The environment computes these inputs in compiled code (:mod:`tubeclimb.env.compiled.step`);
their definitions in plain numpy, which the tests hold the compiled code to, are in
:mod:`tubeclimb.env.reference`.
"""

from __future__ import annotations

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
        return RewardTerms(
            self.step, self.progress, self.centroid_base, self.centroid_line, terminal
        )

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
