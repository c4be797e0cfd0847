"""Planners above the gait: base motion (KKT desired point, local search, trajectory) and base
turning (TOPSIS over candidate yaws). They take feasibility and criteria as callbacks, so they
depend on neither the robot nor the plate model."""

from tubeclimb.planners.base_motion import (
    BaseMotionPlan,
    BaseMotionPlanner,
    BasePlanStatus,
    BatchPlan,
    straight_trajectory,
)
from tubeclimb.planners.kkt import (
    CONSTRAINT_NAMES,
    CvxpyDesiredBase,
    EmptySupportRectangleError,
    KKTSolution,
    desired_base_position,
    desired_base_position_cvxpy,
    support_rectangle,
    support_rectangles,
)
from tubeclimb.planners.topsis import TopsisResult, topsis
from tubeclimb.planners.turning import (
    BaseTurningPlanner,
    TurningCriteria,
    TurningPlan,
    TurningWeights,
    lattice_directions,
)

__all__ = [
    "CONSTRAINT_NAMES",
    "BaseMotionPlan",
    "BaseMotionPlanner",
    "BasePlanStatus",
    "BaseTurningPlanner",
    "BatchPlan",
    "CvxpyDesiredBase",
    "EmptySupportRectangleError",
    "KKTSolution",
    "TopsisResult",
    "TurningCriteria",
    "TurningPlan",
    "TurningWeights",
    "desired_base_position",
    "desired_base_position_cvxpy",
    "lattice_directions",
    "straight_trajectory",
    "support_rectangle",
    "support_rectangles",
    "topsis",
]
