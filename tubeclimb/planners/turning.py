"""Base turning planner: TOPSIS over candidate base orientations (yaw, rad).

When the path turns, the base should turn with it, but a turn is only worth making to a pose the
robot can stand in and walk from. The paper ranks candidate orientations with TOPSIS; its
criteria and weights are not public, so these are ours (the decision matrix columns, in the
order of :data:`CRITERIA`):

==============  =======  ==============================================================
criterion       kind     value for candidate yaw ``psi``
==============  =======  ==============================================================
alignment       benefit  ``1 - |wrap(psi - heading)| / pi`` in [0, 1]: 1 facing the next path
                         segment, 0 facing away (the gait order lf, rf, rb, lb is defined
                         along the base heading, so facing the path is what the gait expects).
                         Linear in the angle like the rotation cost: with a cosine, alignment
                         is flat near the heading and any rotation weight stops the turn short
rotation        cost     ``|wrap(psi - current_yaw)|`` in [0, pi] rad: turning costs steps
stability       benefit  stability margin after the turn, mm (signed distance from the base
                         to the nearest support-triangle edge; callback)
footholds       benefit  number of feasible foot-points after the turn (callback): future
                         mobility, the size of the next action mask
joint_margin    benefit  smallest distance of any joint to its limit after the turn, rad
                         (callback): room left for the next steps
==============  =======  ==============================================================

Default weights (:class:`TurningWeights`): alignment 0.30 (the purpose of turning), stability
0.25 (safety of the pose), footholds 0.20 (mobility), joint margin 0.15 (room for the next
steps), rotation 0.10. Rotation is weighted least so that, when the robot-side criteria are
equal, the planner turns all the way to the path (tested for 15 deg grid turns up to 180 deg)
instead of stopping half-way; it still decides between poses that are otherwise alike.

TOPSIS is compensatory, so a pose that cannot be used must not be able to buy its way up with
alignment: infeasible orientations (``feasible`` false or no feasible foothold) are removed
before ranking rather than scored. The current yaw is
always a candidate (not turning costs nothing). The criteria values come from a callback so
this module knows nothing about robots or plates.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import astuple, dataclass, field

import numpy as np

from tubeclimb.planners.topsis import TopsisResult, topsis

#: Decision-matrix columns, in order.
CRITERIA: tuple[str, ...] = ("alignment", "rotation", "stability", "footholds", "joint_margin")
#: True where larger is better.
BENEFIT = np.array([True, False, True, True, True])

_YAW_TOL = 1e-9


@dataclass(frozen=True)
class TurningWeights:
    """TOPSIS weights per criterion (any non-negative scale; normalised to sum 1)."""

    alignment: float = 0.30
    rotation: float = 0.10
    stability: float = 0.25
    footholds: float = 0.20
    joint_margin: float = 0.15

    def as_array(self) -> np.ndarray:
        """Weights (5,) in the order of :data:`CRITERIA`."""
        w = np.array(astuple(self), dtype=np.float64)
        if np.any(w < 0.0) or not w.sum() > 0.0:
            raise ValueError(f"turning weights must be >= 0 with a positive sum, got {w}")
        return w


@dataclass(frozen=True)
class TurningCriteria:
    """Per-candidate criteria from the robot/plate side, arrays (A,).

    ``stability_margin`` mm, ``feasible_footholds`` counts, ``joint_limit_margin`` rad;
    ``feasible`` (optional) says whether the stance after the turn is feasible at all.
    """

    stability_margin: np.ndarray
    feasible_footholds: np.ndarray
    joint_limit_margin: np.ndarray
    feasible: np.ndarray | None = None


#: ``evaluate(yaws (A,) rad) -> TurningCriteria`` for those yaws.
TurningEvaluator = Callable[[np.ndarray], TurningCriteria]


@dataclass(frozen=True)
class TurningPlan:
    """Chosen yaw (rad; the current yaw when ``ok`` is false) and the ranking behind it.

    ``yaws`` (A,) all candidates; ``matrix`` (A, 5) their decision matrix; ``admissible`` (A,);
    ``closeness`` (A,) NaN for inadmissible candidates; ``ranking`` indices into ``yaws`` of the
    admissible candidates, best first.
    """

    ok: bool
    yaw: float
    yaws: np.ndarray
    matrix: np.ndarray
    admissible: np.ndarray
    closeness: np.ndarray
    ranking: np.ndarray
    reason: str
    topsis: TopsisResult | None = field(default=None, repr=False)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi, pi) rad."""
    return (np.asarray(angle, dtype=np.float64) + np.pi) % (2.0 * np.pi) - np.pi


def heading_of(start: np.ndarray, end: np.ndarray) -> float:
    """Direction (rad, plate frame) of the path segment ``start -> end`` (mm)."""
    d = np.asarray(end, dtype=np.float64) - np.asarray(start, dtype=np.float64)
    if not np.hypot(d[0], d[1]) > 0.0:
        raise ValueError("path segment has zero length; its heading is undefined")
    return float(np.arctan2(d[1], d[0]))


def yaw_grid(step: float = np.pi / 12) -> np.ndarray:
    """Candidate yaws every ``step`` rad over [0, 2 pi) (default 15 deg)."""
    n = int(round(2.0 * np.pi / step))
    if n < 1 or not np.isclose(n * step, 2.0 * np.pi):
        raise ValueError(f"yaw step must divide 2 pi, got {step} rad")
    return np.arange(n) * step


def lattice_directions(a1: np.ndarray, a2: np.ndarray) -> np.ndarray:
    """Yaws (rad, [0, 2 pi), sorted) of the shortest non-zero lattice vectors.

    These are the lattice's nearest-neighbour directions (4 for square, 6 for triangular):
    facing one of them keeps the feet's hole pattern the same after the turn.
    """
    a1 = np.asarray(a1, dtype=np.float64)
    a2 = np.asarray(a2, dtype=np.float64)
    k = np.arange(-2, 3)
    ij = np.stack(np.meshgrid(k, k, indexing="ij"), axis=-1).reshape(-1, 2)
    ij = ij[np.any(ij != 0, axis=1)]
    vec = ij[:, :1] * a1 + ij[:, 1:] * a2
    length = np.linalg.norm(vec, axis=1)
    short = vec[length <= length.min() * (1.0 + 1e-9)]
    yaws = np.mod(np.arctan2(short[:, 1], short[:, 0]), 2.0 * np.pi)
    yaws[np.isclose(yaws, 2.0 * np.pi)] = 0.0
    return np.unique(np.round(yaws, 12))


class BaseTurningPlanner:
    """Rank candidate base yaws by TOPSIS over the criteria of the module docstring.

    ``candidate_yaws`` (rad): fixed candidates (e.g. :func:`lattice_directions`); by default
    :func:`yaw_grid` with ``yaw_step``. ``weights``: :class:`TurningWeights`.
    """

    def __init__(
        self,
        candidate_yaws: np.ndarray | None = None,
        yaw_step: float = np.pi / 12,
        weights: TurningWeights | None = None,
    ) -> None:
        self.weights = weights or TurningWeights()
        self._w = self.weights.as_array()
        yaws = yaw_grid(yaw_step) if candidate_yaws is None else np.asarray(candidate_yaws, float)
        if yaws.ndim != 1 or len(yaws) == 0:
            raise ValueError("candidate_yaws must be a non-empty 1-D array of rad")
        self.candidate_yaws = yaws

    def candidates(self, current_yaw: float) -> np.ndarray:
        """The candidate yaws plus the current yaw (first) unless it is already among them."""
        same = np.abs(wrap_angle(self.candidate_yaws - current_yaw)) < _YAW_TOL
        if same.any():
            return self.candidate_yaws.copy()
        return np.concatenate([[current_yaw], self.candidate_yaws])

    @staticmethod
    def decision_matrix(
        yaws: np.ndarray, current_yaw: float, heading: float, criteria: TurningCriteria
    ) -> np.ndarray:
        """Decision matrix (A, 5), columns :data:`CRITERIA`, for candidate ``yaws`` (A,) rad."""
        yaws = np.asarray(yaws, dtype=np.float64)
        cols = [
            1.0 - np.abs(wrap_angle(yaws - heading)) / np.pi,
            np.abs(wrap_angle(yaws - current_yaw)),
            np.asarray(criteria.stability_margin, dtype=np.float64),
            np.asarray(criteria.feasible_footholds, dtype=np.float64),
            np.asarray(criteria.joint_limit_margin, dtype=np.float64),
        ]
        for name, col in zip(CRITERIA, cols, strict=True):
            if col.shape != yaws.shape:
                raise ValueError(f"criterion {name}: expected shape {yaws.shape}, got {col.shape}")
        return np.stack(cols, axis=1)

    def plan(self, current_yaw: float, heading: float, evaluate: TurningEvaluator) -> TurningPlan:
        """Choose the base yaw for the next path segment of direction ``heading`` (rad)."""
        yaws = self.candidates(current_yaw)
        crit = evaluate(yaws)
        matrix = self.decision_matrix(yaws, current_yaw, heading, crit)
        admissible = matrix[:, 3] > 0
        if crit.feasible is not None:
            admissible &= np.asarray(crit.feasible, dtype=bool)
        closeness = np.full(len(yaws), np.nan)
        if not admissible.any():
            return TurningPlan(
                ok=False,
                yaw=float(current_yaw),
                yaws=yaws,
                matrix=matrix,
                admissible=admissible,
                closeness=closeness,
                ranking=np.empty(0, dtype=np.int64),
                reason=f"no feasible orientation among {len(yaws)} candidate yaws",
            )
        idx = np.flatnonzero(admissible)
        result = topsis(matrix[idx], self._w, BENEFIT)
        closeness[idx] = result.closeness
        ranking = idx[result.ranking]
        best = int(ranking[0])
        turn = float(np.rad2deg(wrap_angle(yaws[best] - current_yaw)))
        return TurningPlan(
            ok=True,
            yaw=float(yaws[best]),
            yaws=yaws,
            matrix=matrix,
            admissible=admissible,
            closeness=closeness,
            ranking=ranking,
            reason=(
                f"best of {len(idx)} feasible yaws (of {len(yaws)}): turn {turn:+.1f} deg, "
                f"closeness {closeness[best]:.3f}"
            ),
            topsis=result,
        )
