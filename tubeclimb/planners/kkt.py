"""Optimal desired base position of the paper's base motion planner (section 4.2), mm.

With three feet holding and one swinging, the base should move as far toward the
motion-direction destination ``d`` as the support allows. The paper keeps the base inside the
bounding rectangle of the three supporting feet, axis-aligned with the base heading, and
solves

    minimise ||x - d||   subject to   lo <= x <= hi

through its Lagrangian and KKT conditions, keeping the KKT candidate nearest the destination.

Objective and multipliers. ``||x - d||`` is not differentiable at ``x = d`` (the interior
case), so we state the KKT conditions for ``f(x) = 1/2 ||x - d||^2``, which has the same
minimiser. Its multipliers are plain lengths: the millimetres by which the constraint holds
``x`` back from ``d`` along its axis. The multipliers of the paper's ``||x - d||`` objective are
these divided by ``||x - d||`` (stationarity ``(x - d)/||x - d|| + sum mu' grad g = 0``);
:meth:`KKTSolution.norm_multipliers` converts. The cvxpy reference uses the same squared
objective, so its constraint duals are directly comparable with the closed form.

Constraints ``g(x) <= 0`` in the order :data:`CONSTRAINT_NAMES`, in the base-heading frame
(x forward, y left of the base yaw): ``lo_x - x_x``, ``x_x - hi_x``, ``lo_y - x_y``,
``x_y - hi_y``. Stationarity per axis a: ``x_a - d_a - mu_lo_a + mu_hi_a = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tubeclimb.geometry import to_base, to_world

#: Names of the four rectangle constraints, in the order of every multiplier / active array.
CONSTRAINT_NAMES: tuple[str, str, str, str] = ("x_lo", "x_hi", "y_lo", "y_hi")

#: Primal / dual feasibility tolerance of the closed form, mm. Plate coordinates stay below
#: ~10^4 mm, where float64 rounding is ~10^-12 mm, so this only absorbs rounding.
KKT_TOL = 1e-9

# The nine KKT active sets: per axis free, lower bound or upper bound active (both bounds of
# one axis at once is only possible for a zero-width rectangle, where a one-sided set already
# gives the same point). Ordered by the number of active constraints so that, on ties of the
# selection criterion, the smallest working set wins (interior, then edges, then corners).
_AXIS_STATES = ((0, 0), (1, 0), (2, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 1), (2, 2))
#: (9, 4) bool: which constraints each enumerated active set holds as equalities.
ACTIVE_SETS = np.array(
    [[sx == 1, sx == 2, sy == 1, sy == 2] for sx, sy in _AXIS_STATES], dtype=bool
)


class EmptySupportRectangleError(ValueError):
    """The margin leaves no room inside the support rectangle: no base position is admissible."""


@dataclass(frozen=True)
class KKTSolution:
    """Minimiser of ``1/2||x - d||^2`` over the rectangle, with its KKT certificate.

    Arrays may carry leading batch dimensions. ``x`` (..., 2) is in the frame of the inputs
    (mm); ``multipliers`` (..., 4) follow :data:`CONSTRAINT_NAMES` (mm, squared objective);
    ``active`` (..., 4) marks the constraints of the working set (held with equality).
    """

    x: np.ndarray
    multipliers: np.ndarray
    active: np.ndarray
    destination: np.ndarray

    @property
    def active_names(self) -> tuple[str, ...]:
        """Names of the active constraints (single solution only)."""
        if self.active.ndim != 1:
            raise ValueError("active_names is defined for a single solution, not a batch")
        return tuple(n for n, a in zip(CONSTRAINT_NAMES, self.active, strict=True) if a)

    def norm_multipliers(self) -> np.ndarray:
        """Multipliers for the paper's unsquared objective ``||x - d||`` (dimensionless).

        They are ours divided by ``||x - d||``; in the interior case both are zero.
        """
        dist = np.linalg.norm(self.x - self.destination, axis=-1, keepdims=True)
        safe = np.where(dist > 0.0, dist, 1.0)
        return np.where(dist > 0.0, self.multipliers / safe, 0.0)


def rotate_to_heading(xy: np.ndarray, yaw: float) -> np.ndarray:
    """Plate-frame points (..., 2) -> base-heading frame (x along the yaw), same origin, mm."""
    return to_base(xy, 0.0, yaw)


def rotate_from_heading(uv: np.ndarray, yaw: float) -> np.ndarray:
    """Inverse of :func:`rotate_to_heading`."""
    return to_world(uv, 0.0, yaw)


def support_rectangles(
    support_feet_world: np.ndarray, yaw: float, margin: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Batch form of :func:`support_rectangle` that flags empty rectangles instead of raising.

    ``support_feet_world`` (..., 3, 2) -> ``lo``, ``hi`` (..., 2) in the base-heading frame and
    ``empty`` (...,) bool, true where the margin exceeds half the extent on some axis.
    """
    feet = rotate_to_heading(np.asarray(support_feet_world, dtype=np.float64), yaw)
    lo = feet.min(axis=-2) + margin
    hi = feet.max(axis=-2) - margin
    return lo, hi, np.any(hi < lo, axis=-1)


def support_rectangle(
    support_feet_world: np.ndarray, yaw: float, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """Bounding rectangle of the three supporting feet in the base-heading frame, shrunk by margin.

    The rectangle is axis-aligned with the base heading (``yaw``, rad) because the paper bounds
    the base along its own axes; ``margin`` (mm) keeps the base away from the feet's extremes.
    Returns ``(lo, hi)`` (2,) each, coordinates of the plate-frame points rotated by ``-yaw``.
    Raises :class:`EmptySupportRectangleError` when the margin empties the rectangle.
    """
    feet = np.asarray(support_feet_world, dtype=np.float64)
    if feet.shape != (3, 2):
        raise ValueError(f"support_feet_world must have shape (3, 2), got {feet.shape}")
    lo, hi, empty = support_rectangles(feet, yaw, margin)
    if empty:
        extent = hi - lo + 2.0 * margin
        raise EmptySupportRectangleError(
            f"support rectangle empty after {margin:.1f} mm margin (feet span "
            f"{extent[0]:.1f} x {extent[1]:.1f} mm along base x, y)"
        )
    return lo, hi


def kkt_candidates(
    destination: np.ndarray, rect_lo: np.ndarray, rect_hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All nine KKT active-set candidates, with whether each satisfies the KKT conditions.

    For each active set in :data:`ACTIVE_SETS`, the active constraints hold with equality and
    stationarity fixes ``x`` on the free axes (``x = d``) and the multipliers on the active ones
    (``mu_lo = lo - d``, ``mu_hi = d - hi``); complementary slackness holds by construction
    (inactive multipliers are zero). A candidate is a KKT point when it is primal feasible
    (inside the rectangle) and dual feasible (multipliers >= 0).

    Returns ``x`` (..., 9, 2), ``multipliers`` (..., 9, 4) and ``valid`` (..., 9) bool.
    """
    d = np.asarray(destination, dtype=np.float64)[..., None, :]
    lo = np.asarray(rect_lo, dtype=np.float64)[..., None, :]
    hi = np.asarray(rect_hi, dtype=np.float64)[..., None, :]
    act_lo = ACTIVE_SETS[:, [0, 2]]  # (9, 2): lower bound active, per axis
    act_hi = ACTIVE_SETS[:, [1, 3]]
    x = np.where(act_lo, lo, np.where(act_hi, hi, d))
    mu_lo = np.where(act_lo, lo - d, 0.0)
    mu_hi = np.where(act_hi, d - hi, 0.0)
    mult = np.stack([mu_lo[..., 0], mu_hi[..., 0], mu_lo[..., 1], mu_hi[..., 1]], axis=-1)
    primal = np.all((x >= lo - KKT_TOL) & (x <= hi + KKT_TOL), axis=-1)
    dual = np.all(mult >= -KKT_TOL, axis=-1)
    return x, mult, primal & dual


def desired_base_position(
    destination: np.ndarray, rect_lo: np.ndarray, rect_hi: np.ndarray
) -> KKTSolution:
    """Closed-form KKT solution: the point of the rectangle nearest ``destination`` (mm).

    Enumerates the interior, edge and corner active sets (:func:`kkt_candidates`) and keeps,
    as the paper does, the KKT candidate nearest the destination (ties: fewest active
    constraints). The problem is convex, so that candidate is the global optimum. All inputs
    share one frame (the base-heading frame of :func:`support_rectangle`) and may be batched
    (..., 2). Raises :class:`EmptySupportRectangleError` if some rectangle has ``hi < lo``.
    """
    lo = np.asarray(rect_lo, dtype=np.float64)
    hi = np.asarray(rect_hi, dtype=np.float64)
    if np.any(hi < lo):
        raise EmptySupportRectangleError("rectangle is empty (hi < lo on some axis)")
    d = np.asarray(destination, dtype=np.float64)
    if d.shape == lo.shape == hi.shape == (2,):
        return _desired_single(d, lo, hi)
    x, mult, valid = kkt_candidates(d, lo, hi)
    dist = np.where(valid, np.linalg.norm(x - d[..., None, :], axis=-1), np.inf)
    best = np.argmin(dist, axis=-1)
    take = best[..., None, None]
    x_best = np.take_along_axis(x, take, axis=-2)[..., 0, :]
    mult_best = np.take_along_axis(mult, take, axis=-2)[..., 0, :]
    active = ACTIVE_SETS[best]
    d_out = np.broadcast_to(d, x_best.shape).copy()
    return KKTSolution(x=x_best, multipliers=mult_best, active=active, destination=d_out)


def _desired_single(d: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> KKTSolution:
    """:func:`desired_base_position` for one instance, on Python floats.

    The same enumeration as :func:`kkt_candidates`; numpy's per-call overhead on (9, 2)
    arrays is ~20x the arithmetic, and ``plan`` solves one instance per call.
    """
    dv, lv, hv = d.tolist(), lo.tolist(), hi.tolist()
    best: tuple[float, int, list[float], list[float]] | None = None
    for k, states in enumerate(_AXIS_STATES):
        x = [0.0, 0.0]
        mu = [0.0, 0.0, 0.0, 0.0]
        for axis, state in enumerate(states):
            if state == 0:
                x[axis] = dv[axis]
            elif state == 1:
                x[axis] = lv[axis]
                mu[2 * axis] = lv[axis] - dv[axis]
            else:
                x[axis] = hv[axis]
                mu[2 * axis + 1] = dv[axis] - hv[axis]
        primal = all(lv[a] - KKT_TOL <= x[a] <= hv[a] + KKT_TOL for a in (0, 1))
        if primal and min(mu) >= -KKT_TOL:
            dist = math.hypot(x[0] - dv[0], x[1] - dv[1])
            if best is None or dist < best[0]:
                best = (dist, k, x, mu)
    if best is None:  # pragma: no cover - a non-empty box always has a KKT point
        raise RuntimeError("no KKT point found for a non-empty rectangle")
    _, k, x, mu = best
    return KKTSolution(
        x=np.array(x),
        multipliers=np.array(mu),
        active=ACTIVE_SETS[k].copy(),
        destination=np.array(dv),
    )


class CvxpyDesiredBase:
    """The same problem in cvxpy, solved by Clarabel: the reference formulation.

    The parameterised problem is built once (cvxpy's canonicalisation costs milliseconds, and
    DPP lets later solves reuse it); each call only sets the parameters. The problem is
    translated to the rectangle centre before solving, which does not change ``x - d`` or the
    duals but keeps Clarabel's tolerances relative to the rectangle size rather than to plate
    coordinates. Constraint duals are the multipliers of ``1/2||x - d||^2``, as in
    :func:`desired_base_position`.
    """

    def __init__(self, active_tol: float = 1e-6, **solver_options: Any) -> None:
        import cvxpy as cp

        self._cp = cp
        self._d = cp.Parameter(2, name="destination")
        self._lo = cp.Parameter(2, name="rect_lo")
        self._hi = cp.Parameter(2, name="rect_hi")
        self._x = cp.Variable(2, name="x")
        self._lower = self._x >= self._lo
        self._upper = self._x <= self._hi
        objective = cp.Minimize(0.5 * cp.sum_squares(self._x - self._d))
        self._problem = cp.Problem(objective, [self._lower, self._upper])
        # cvxpy annotates is_dcp without the ``dpp`` keyword its caching decorator passes on.
        if not self._problem.is_dcp(dpp=True):  # type: ignore[call-arg]  # pragma: no cover
            raise RuntimeError("desired-base problem is not DPP; it would be rebuilt per call")
        self.active_tol = active_tol
        self.solver_options = {
            "tol_gap_abs": 1e-10,
            "tol_gap_rel": 1e-10,
            "tol_feas": 1e-10,
            **solver_options,
        }

    def solve(
        self, destination: np.ndarray, rect_lo: np.ndarray, rect_hi: np.ndarray
    ) -> KKTSolution:
        """Solve one instance (2,) each; ``active`` marks duals above ``active_tol`` (mm)."""
        d = np.asarray(destination, dtype=np.float64)
        lo = np.asarray(rect_lo, dtype=np.float64)
        hi = np.asarray(rect_hi, dtype=np.float64)
        if np.any(hi < lo):
            raise EmptySupportRectangleError("rectangle is empty (hi < lo on some axis)")
        centre = 0.5 * (lo + hi)
        self._d.value = d - centre
        self._lo.value = lo - centre
        self._hi.value = hi - centre
        self._problem.solve(solver=self._cp.CLARABEL, **self.solver_options)
        if self._problem.status not in ("optimal", "optimal_inaccurate"):
            raise RuntimeError(f"Clarabel returned status {self._problem.status!r}")
        mu_lo = np.asarray(self._lower.dual_value, dtype=np.float64)
        mu_hi = np.asarray(self._upper.dual_value, dtype=np.float64)
        mult = np.array([mu_lo[0], mu_hi[0], mu_lo[1], mu_hi[1]])
        x = np.asarray(self._x.value, dtype=np.float64) + centre
        return KKTSolution(x=x, multipliers=mult, active=mult > self.active_tol, destination=d)


_DEFAULT_CVXPY: CvxpyDesiredBase | None = None


def desired_base_position_cvxpy(
    destination: np.ndarray, rect_lo: np.ndarray, rect_hi: np.ndarray
) -> KKTSolution:
    """:func:`desired_base_position` via cvxpy + Clarabel, on a module-wide prebuilt problem."""
    global _DEFAULT_CVXPY
    if _DEFAULT_CVXPY is None:
        _DEFAULT_CVXPY = CvxpyDesiredBase()
    return _DEFAULT_CVXPY.solve(destination, rect_lo, rect_hi)
