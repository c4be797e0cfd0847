"""TOPSIS at a corner: turn when the next segment is across, stay (walk on) when it is ahead."""

from __future__ import annotations

import math

import numpy as np

from tubeclimb.env import TubeClimbEnv
from tubeclimb.planners.corner import corner_heading
from tubeclimb.planners.turning import BaseTurningPlanner


def test_corner_turns_only_when_the_path_turns() -> None:
    env = TubeClimbEnv("square_patch")
    env.reset(seed=0)
    st = env.state
    # The two quarter turns and, always added, the current yaw (no turn).
    planner = BaseTurningPlanner(candidate_yaws=np.array([math.pi / 2, 3 * math.pi / 2]))
    across = corner_heading(env.world, st["base"], 0.0, st["feet_ij"], math.pi / 2, planner)
    assert across.ranking.ok and across.turn is not None and across.turn.ok
    assert across.ranking.yaw == math.pi / 2
    assert across.turn.yaw == math.pi / 2
    # All admissible; the decision matrix holds the hand-computed alignment and rotation:
    # staying at 0 faces 90 deg off the segment (alignment 0.5, rotation 0), turning left
    # faces it (1, pi/2), turning right faces away (0, pi/2).
    assert across.ranking.admissible.all()
    np.testing.assert_allclose(
        across.ranking.matrix[:, :2], [[0.5, 0.0], [1.0, math.pi / 2], [0.0, math.pi / 2]]
    )
    ahead = corner_heading(env.world, st["base"], 0.0, st["feet_ij"], 0.0, planner)
    assert ahead.ranking.ok and ahead.turn is None and ahead.ranking.yaw == 0.0
