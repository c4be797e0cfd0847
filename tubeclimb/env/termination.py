"""Failure by oscillation: the paper's "base oscillated repeatedly, or the swing foot oscillated
back and forth", made precise so it can be tested.

Two independent rules, checked after every valid step (success is checked first):

- **swing oscillation** (``swing_backtrack``): the swing foot lands in the hole it left on its
  own previous move, A -> B -> A. Moves of the other legs in between do not matter; the
  comparison is per leg, on lattice indices (exact).
- **base oscillation**: with ``D_t`` the base-to-goal distance after ``t`` steps (``D_0`` at
  reset), the episode fails at step ``t >= W`` when ``D_{t-W} - D_t <= epsilon``: over the last
  W steps the base came less than epsilon mm closer to the goal (it went back and forth, or
  stood still). W and epsilon are ``oscillation_window`` and ``oscillation_min_progress_mm``.
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.task import TerminationConfig

SWING_OSCILLATION = "swing_oscillation"
BASE_OSCILLATION = "base_oscillation"


class OscillationMonitor:
    """Keeps the little history both oscillation rules need, one instance per episode."""

    def __init__(self, cfg: TerminationConfig) -> None:
        self.window = cfg.oscillation_window
        self.epsilon = cfg.oscillation_min_progress_mm
        self.swing_backtrack = cfg.swing_backtrack
        self._left: list[tuple[int, int] | None] = [None] * 4
        self._dist: deque[float] = deque(maxlen=self.window + 1)

    def reset(self, distance_to_goal: float) -> None:
        """Start a new episode whose base is ``distance_to_goal`` mm from the goal."""
        self._left = [None] * 4
        self._dist.clear()
        self._dist.append(float(distance_to_goal))

    def copy(self) -> OscillationMonitor:
        """An independent copy (search planners branch an episode's history)."""
        twin = OscillationMonitor.__new__(OscillationMonitor)
        twin.window, twin.epsilon = self.window, self.epsilon
        twin.swing_backtrack = self.swing_backtrack
        twin._left = list(self._left)
        twin._dist = deque(self._dist, maxlen=self.window + 1)
        return twin

    def history_key(self) -> tuple:
        """What the rules still depend on, hashable (distances rounded to 1 nm)."""
        return (tuple(self._left), tuple(round(d * 1e6) for d in self._dist))

    def update(
        self,
        leg: int,
        from_ij: NDArray[np.int64],
        to_ij: NDArray[np.int64],
        distance_to_goal: float,
    ) -> str | None:
        """Record one move of ``leg`` and the base distance after it; the failure reason, if any."""
        came_from = (int(from_ij[0]), int(from_ij[1]))
        target = (int(to_ij[0]), int(to_ij[1]))
        backtracked = self._left[leg] == target
        self._left[leg] = came_from
        self._dist.append(float(distance_to_goal))
        if self.swing_backtrack and backtracked:
            return SWING_OSCILLATION
        if len(self._dist) == self.window + 1 and self._dist[0] - self._dist[-1] <= self.epsilon:
            return BASE_OSCILLATION
        return None
