"""Keep-out zones: plate regions (mm) where no foot and no leg may go.

On a real tube sheet these are an inspection or plugging device parked on the plate, a manway
lip, instrumentation near the lane. They are kept as plain arrays (circles ``[cx, cy, r]``,
axis-aligned rectangles ``[xmin, ymin, xmax, ymax]``) because the robot's stance checker tests
thousands of leg segments against them per call and wants vectorised geometry, not objects.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _as_table(values: ArrayLike | None, width: int, what: str) -> NDArray[np.float64]:
    """A read-only (N, width) float table; empty input gives shape (0, width)."""
    table = np.zeros((0, width)) if values is None else np.asarray(values, dtype=np.float64)
    if table.size == 0:
        table = np.zeros((0, width))
    if table.ndim != 2 or table.shape[1] != width:
        raise ValueError(f"keep-out {what} must have shape (N, {width}), got {table.shape}")
    if not np.all(np.isfinite(table)):
        raise ValueError(f"keep-out {what} must be finite mm")
    table = np.array(table)
    table.setflags(write=False)
    return table


@dataclass(frozen=True, eq=False)
class KeepOuts:
    """Circles (C, 3) ``[cx, cy, r]`` and rectangles (R, 4) ``[xmin, ymin, xmax, ymax]``, mm.

    Zones are closed sets: a point on a boundary is inside (a toe touching the edge of a device
    is a collision).
    """

    circles: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    rects: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 4)))

    def __post_init__(self) -> None:
        circles = _as_table(self.circles, 3, "circles")
        rects = _as_table(self.rects, 4, "rectangles")
        if np.any(circles[:, 2] <= 0):
            raise ValueError("keep-out circle radii must be positive mm")
        if np.any(rects[:, 2] <= rects[:, 0]) or np.any(rects[:, 3] <= rects[:, 1]):
            raise ValueError("keep-out rectangles need xmin < xmax and ymin < ymax (mm)")
        object.__setattr__(self, "circles", circles)
        object.__setattr__(self, "rects", rects)

    @classmethod
    def from_shapes(
        cls, circles: Iterable[Sequence[float]] = (), rects: Iterable[Sequence[float]] = ()
    ) -> KeepOuts:
        """Build from plain lists, e.g. ``KeepOuts.from_shapes(circles=[(0, 0, 50)])``."""
        return cls(
            np.array(list(circles), dtype=np.float64).reshape(-1, 3),
            np.array(list(rects), dtype=np.float64).reshape(-1, 4),
        )

    def __len__(self) -> int:
        return len(self.circles) + len(self.rects)

    @property
    def empty(self) -> bool:
        """True when there is no zone (lets hot loops skip the geometry entirely)."""
        return len(self) == 0

    def contains(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """True where a point (..., 2) in mm lies in (or on the edge of) any zone."""
        pts = np.asarray(xy, dtype=np.float64)
        out = np.zeros(pts.shape[:-1], dtype=bool)
        if len(self.circles):
            d2 = np.sum((pts[..., None, :] - self.circles[:, :2]) ** 2, axis=-1)
            out |= np.any(d2 <= self.circles[:, 2] ** 2, axis=-1)
        if len(self.rects):
            x, y = pts[..., 0, None], pts[..., 1, None]
            r = self.rects
            out |= np.any(
                (x >= r[:, 0]) & (x <= r[:, 2]) & (y >= r[:, 1]) & (y <= r[:, 3]), axis=-1
            )
        return out

    def distance(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Distance (mm) from each point (..., 2) to the nearest zone: 0 inside, inf if none.

        Lets a checker demand clearance (e.g. a link radius) instead of mere non-membership.
        """
        pts = np.asarray(xy, dtype=np.float64)
        out = np.full(pts.shape[:-1], np.inf)
        if len(self.circles):
            c = self.circles
            d = np.linalg.norm(pts[..., None, :] - c[:, :2], axis=-1) - c[:, 2]
            out = np.minimum(out, np.maximum(d, 0.0).min(axis=-1))
        if len(self.rects):
            r = self.rects
            dx = np.maximum(np.maximum(r[:, 0] - pts[..., 0, None], pts[..., 0, None] - r[:, 2]), 0)
            dy = np.maximum(np.maximum(r[:, 1] - pts[..., 1, None], pts[..., 1, None] - r[:, 3]), 0)
            out = np.minimum(out, np.hypot(dx, dy).min(axis=-1))
        return out
