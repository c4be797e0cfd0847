"""What the environment layer needs of a plate, its lattice, a stance checker and a planner.

``tubeclimb.env`` passes these objects around (:mod:`tubeclimb.env.masks`,
:mod:`tubeclimb.env.world`) but only calls a few of their members. The protocols name those
members, so that the type checker holds the env to them, and a stand-in (a faster backend, a
test double) needs only these, not a subclass of :class:`~tubeclimb.plate.TubePlate` or
:class:`~tubeclimb.robot.StanceChecker`. Units: mm, rad; lattice coordinates ``ij`` are
integer pairs (..., 2).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: The search planners of :mod:`tubeclimb.planners.search` by name: the values of ``--planner``
#: (``tubeclimb evaluate``, ``tubeclimb plan``) and of a study entry's ``planner``.
SEARCH_PLANNERS = ("exact", "greedy")

if TYPE_CHECKING:
    from tubeclimb.planners.plans import BatchPlan
    from tubeclimb.plate.keepouts import KeepOuts


class LatticeLike(Protocol):
    """A hole lattice: its kind and pitch (mm) key caches; ``to_xy`` places holes."""

    @property
    def kind(self) -> str: ...

    @property
    def pitch(self) -> float: ...

    @property
    def a1(self) -> NDArray[np.float64]:
        """First basis vector (mm): hole ``ij`` is at ``i * a1 + j * a2``."""
        ...

    @property
    def a2(self) -> NDArray[np.float64]: ...

    def to_xy(self, ij: ArrayLike) -> NDArray[np.float64]:
        """Hole centres (mm, (..., 2)) of lattice coordinates ``ij`` (..., 2)."""
        ...

    def ij_to_rowcol(self, ij: ArrayLike) -> NDArray[np.int64]:
        """User-facing (row, column) addresses of lattice coordinates (..., 2)."""
        ...


class PlateLike(Protocol):
    """A tube plate as the environment reads it: its holes, plugging and keep-out zones."""

    name: str
    hole_diameter: float

    @property
    def lattice(self) -> LatticeLike: ...

    @property
    def keepouts(self) -> KeepOuts: ...

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the hole centres, mm."""
        ...

    def all_holes(self) -> NDArray[np.int64]: ...

    def plugged_holes(self) -> NDArray[np.int64]: ...

    def is_plugged(self, ij: ArrayLike) -> NDArray[np.bool_]: ...

    def in_keepout(self, ij: ArrayLike) -> NDArray[np.bool_]: ...

    def with_plugged(self, ij: ArrayLike) -> PlateLike:
        """The same plate with the holes ``ij`` plugged as well (a new plate)."""
        ...


class StanceReportLike(Protocol):
    """The verdicts of a batch of stances."""

    @property
    def ok(self) -> np.ndarray:
        """(M,) bool: every leg of the stance feasible."""
        ...


class CheckerLike(Protocol):
    """A stance checker: M stances (base (M, 2), feet (M, 4, 2), mm) at one yaw (rad)."""

    def check(self, base_xy: ArrayLike, yaw: float, feet_world: ArrayLike) -> StanceReportLike: ...


class PlannerLike(Protocol):
    """A base-motion planner that plans C candidate landings in one call."""

    @property
    def trajectory_step(self) -> float:
        """Largest distance (mm) between two samples of a planned base trajectory."""
        ...

    def plan_batch(
        self,
        current_base: np.ndarray,
        yaw: float,
        support_feet_world: np.ndarray,
        destination: np.ndarray,
        feasible_batch: Callable[[np.ndarray, np.ndarray], np.ndarray],
        *,
        desired: np.ndarray | None = None,
        endpoint_batch: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    ) -> BatchPlan: ...
