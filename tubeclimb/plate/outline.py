"""Plate outlines: which lattice points are drilled holes.

Two shapes cover the use cases. A rectangular *patch* is what the gait policy trains on
(small, fast, no special cases). The full *SG tube sheet* is what a deployed planner faces: the
tube field is a disk of radius R cut by a tube-free divider lane through the centre, which
separates the hot-leg half (y > 0 here) from the cold-leg half (y < 0); the robot works on one
half at a time, so the half is selectable. A tube-free rim between the tube field and the sheet
edge only changes the plate's extent (it has no holes to step on).

An outline answers three questions for a lattice: the ij bounding box of its holes (so the
plate can allocate dense lookup grids), whether each lattice point is a hole, and the plate
extent in mm. All lengths are mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from tubeclimb.plate.lattice import Lattice

Half = Literal["hot", "cold", "both"]


class Outline(Protocol):
    """What a plate needs from its outline."""

    def ij_box(self, lattice: Lattice) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """Inclusive (lo, hi) lattice-coordinate box that contains every hole (may be loose)."""
        ...

    def hole_mask(self, lattice: Lattice, ij: NDArray[np.int64]) -> NDArray[np.bool_]:
        """True where the lattice point ``ij`` (..., 2) is a hole of this outline."""
        ...

    def extent(self, lattice: Lattice, hole_xy: NDArray[np.float64]) -> tuple[float, ...]:
        """Plate surface (xmin, ymin, xmax, ymax) in mm, given the hole centres."""
        ...

    def edge_distance(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance (mm) from each point to the nearest tube-field boundary (edge or lane)."""
        ...


def _box_from_xy(
    lattice: Lattice, xmin: float, ymin: float, xmax: float, ymax: float
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Lattice-coordinate box covering the plate rectangle [xmin, xmax] x [ymin, ymax] (mm)."""
    corners = np.array([[xmin, ymin], [xmax, ymin], [xmin, ymax], [xmax, ymax]])
    frac = lattice.to_frac(corners)
    lo = np.floor(frac.min(axis=0)).astype(np.int64) - 1
    hi = np.ceil(frac.max(axis=0)).astype(np.int64) + 1
    return lo, hi


@dataclass(frozen=True)
class PatchOutline:
    """A rectangular training patch whose hole (row 0, column 0) sits at the plate origin.

    Given by ``rows`` x ``columns`` of holes (addresses 0..rows-1, 0..columns-1), or by its size
    ``width`` x ``height`` in mm (every lattice point with 0 <= x <= width, 0 <= y <= height).
    """

    rows: int | None = None
    columns: int | None = None
    width: float | None = None
    height: float | None = None

    def __post_init__(self) -> None:
        by_count = self.rows is not None and self.columns is not None
        by_size = self.width is not None and self.height is not None
        if by_count == by_size:
            raise ValueError("a patch needs either rows and columns, or width and height (mm)")
        if by_count and min(self._counts()) < 1:
            raise ValueError("a patch needs at least one row and one column")
        if by_size and min(self._size()) < 0:
            raise ValueError("patch width and height must be non-negative mm")

    @property
    def by_count(self) -> bool:
        """True when the patch is given by rows x columns of holes."""
        return self.rows is not None

    def _counts(self) -> tuple[int, int]:
        return int(self.rows or 0), int(self.columns or 0)

    def _size(self) -> tuple[float, float]:
        return float(self.width or 0.0), float(self.height or 0.0)

    def ij_box(self, lattice: Lattice) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        if self.by_count:
            rows, cols = self._counts()
            corners = np.array([[0, 0], [0, cols - 1], [rows - 1, 0], [rows - 1, cols - 1]])
            ij = lattice.rowcol_to_ij(corners)
            return ij.min(axis=0), ij.max(axis=0)
        return _box_from_xy(lattice, 0.0, 0.0, *self._size())

    def hole_mask(self, lattice: Lattice, ij: NDArray[np.int64]) -> NDArray[np.bool_]:
        if self.by_count:
            rows, cols = self._counts()
            rc = lattice.ij_to_rowcol(ij)
            return (rc[..., 0] >= 0) & (rc[..., 0] < rows) & (rc[..., 1] >= 0) & (rc[..., 1] < cols)
        width, height = self._size()
        xy = lattice.to_xy(ij)
        tol = 1e-9 * lattice.pitch
        return (
            (xy[..., 0] >= -tol)
            & (xy[..., 0] <= width + tol)
            & (xy[..., 1] >= -tol)
            & (xy[..., 1] <= height + tol)
        )

    def extent(self, lattice: Lattice, hole_xy: NDArray[np.float64]) -> tuple[float, ...]:
        """Hole-centre box grown by half a pitch: the plate ends midway to the next hole."""
        if len(hole_xy) == 0:
            return (0.0, 0.0, 0.0, 0.0)
        m = lattice.pitch / 2
        lo, hi = hole_xy.min(axis=0), hole_xy.max(axis=0)
        return (float(lo[0] - m), float(lo[1] - m), float(hi[0] + m), float(hi[1] + m))

    def edge_distance(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance to the nearest side of the hole-centre box (computed from the points given)."""
        lo, hi = xy.min(axis=0), xy.max(axis=0)
        return np.minimum(
            np.minimum(xy[..., 0] - lo[0], hi[0] - xy[..., 0]),
            np.minimum(xy[..., 1] - lo[1], hi[1] - xy[..., 1]),
        )


@dataclass(frozen=True)
class DiskOutline:
    """An SG tube sheet centred on the plate origin.

    Holes are the lattice points with ``|xy| <= radius`` (the tube-field radius) and
    ``|y| > lane_width / 2`` (the divider lane runs along the x axis). ``half`` keeps the hot
    half (y > 0), the cold half (y < 0) or both. ``rim_width`` is the tube-free ring between the
    tube field and the sheet edge, so the sheet radius is ``radius + rim_width``.
    """

    radius: float
    lane_width: float = 0.0
    half: Half = "hot"
    rim_width: float = 0.0

    def __post_init__(self) -> None:
        if not self.radius > 0:
            raise ValueError(f"tube-field radius must be positive mm, got {self.radius!r}")
        if self.lane_width < 0 or self.rim_width < 0:
            raise ValueError("lane and rim widths must be non-negative mm")
        if self.lane_width / 2 >= self.radius:
            raise ValueError("the divider lane is wider than the tube field")
        if self.half not in ("hot", "cold", "both"):
            raise ValueError(f"half must be 'hot', 'cold' or 'both', got {self.half!r}")

    @property
    def sheet_radius(self) -> float:
        """Radius of the tube sheet itself, mm (tube field plus rim)."""
        return self.radius + self.rim_width

    def ij_box(self, lattice: Lattice) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        r = self.radius
        ymin = 0.0 if self.half == "hot" else -r
        ymax = 0.0 if self.half == "cold" else r
        return _box_from_xy(lattice, -r, ymin, r, ymax)

    def hole_mask(self, lattice: Lattice, ij: NDArray[np.int64]) -> NDArray[np.bool_]:
        xy = lattice.to_xy(ij)
        y = xy[..., 1]
        tol = 1e-9 * lattice.pitch
        inside = np.hypot(xy[..., 0], y) <= self.radius + tol
        half_lane = self.lane_width / 2
        if self.half == "hot":
            side = y > half_lane
        elif self.half == "cold":
            side = y < -half_lane
        else:
            side = np.abs(y) > half_lane
        # With no lane, a lattice row on y = 0 would belong to neither half; give it to "both".
        if half_lane == 0 and self.half == "both":
            side = np.ones_like(side)
        return inside & side

    def extent(self, lattice: Lattice, hole_xy: NDArray[np.float64]) -> tuple[float, ...]:
        """The sheet's bounding box: the full disk, or the half above/below the lane centre."""
        s = self.sheet_radius
        ymin = 0.0 if self.half == "hot" else -s
        ymax = 0.0 if self.half == "cold" else s
        return (-s, ymin, s, ymax)

    def edge_distance(self, xy: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance to the tube-field circle or to the lane edge, whichever is nearer."""
        to_rim = self.radius - np.hypot(xy[..., 0], xy[..., 1])
        to_lane = np.abs(xy[..., 1]) - self.lane_width / 2
        return np.minimum(to_rim, to_lane)

    def area(self) -> float:
        """Tube-field area of the selected half(s) minus the lane, mm^2 (for hole-count checks)."""
        r, h = self.radius, self.lane_width / 2
        # Area of the disk strip |y| <= h: 2 * (h sqrt(r^2-h^2) + r^2 asin(h/r)).
        strip = 2 * (h * math.sqrt(r * r - h * h) + r * r * math.asin(h / r))
        both = math.pi * r * r - strip
        return both if self.half == "both" else both / 2
