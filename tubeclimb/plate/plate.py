"""TubePlate: the holes of one tube sheet, with O(1) lookups and local neighbourhood queries.

The gait environment asks, thousands of times per episode, "is there a free hole at ij?" and
"which holes are near this foot?". Both must cost the same on a 256-hole training patch and on
a 9,000-hole SG sheet, or training cost would scale with the plate. So the plate keeps dense
boolean grids over the ij bounding box of its holes (one byte per lattice point: ~12 kB for a
full CPR1000 sheet) and answers:

- ``has_hole`` / ``is_plugged`` / ``is_free``: one vectorised array lookup per query;
- ``holes_within`` / ``nearest_hole``: enumerate only the lattice vectors near the query
  point (cached per radius by the lattice), never the plate's hole list.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tubeclimb.plate.keepouts import KeepOuts
from tubeclimb.plate.lattice import Lattice
from tubeclimb.plate.outline import Outline


class TubePlate:
    """Holes of a tube sheet on a lattice, with plugged holes and keep-out zones.

    Lengths in mm. Holes are named by lattice coordinates ``ij`` (int64, (..., 2)); use
    ``lattice.ij_to_rowcol`` for the (row, column) addresses of plugging maps.
    """

    def __init__(
        self,
        name: str,
        lattice: Lattice,
        hole_diameter: float,
        outline: Outline,
        keepouts: KeepOuts | None = None,
        plugged: ArrayLike | None = None,
    ) -> None:
        if not 0 < hole_diameter < lattice.pitch:
            raise ValueError(
                f"hole diameter must lie in (0, pitch={lattice.pitch}) mm, got {hole_diameter}"
            )
        self.name = name
        self.lattice = lattice
        self.hole_diameter = float(hole_diameter)
        self.outline = outline
        self.keepouts = keepouts if keepouts is not None else KeepOuts()

        lo, hi = outline.ij_box(lattice)
        ii, jj = np.meshgrid(
            np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij"
        )
        ij = np.stack([ii, jj], axis=-1).astype(np.int64)
        hole = outline.hole_mask(lattice, ij)
        # Trim the (possibly loose) outline box to the holes: smaller grids, tighter bounds.
        if hole.any():
            rows = np.flatnonzero(hole.any(axis=1))
            cols = np.flatnonzero(hole.any(axis=0))
            sl = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
            hole, ij = hole[sl], ij[sl]
            lo = ij[0, 0]
        else:
            hole = np.zeros((0, 0), dtype=bool)
        self._lo = np.asarray(lo, dtype=np.int64)
        self._shape = np.array(hole.shape, dtype=np.int64)
        self._hole = np.ascontiguousarray(hole)
        self._hole.setflags(write=False)
        centres = lattice.to_xy(ij) if hole.size else np.zeros((0, 0, 2))
        blocked = self._hole & self.keepouts.contains(centres) if hole.size else hole.copy()
        self._blocked = np.ascontiguousarray(blocked)
        self._blocked.setflags(write=False)
        self._all_holes: NDArray[np.int64] | None = None
        self._set_plugged(np.zeros((0, 2), dtype=np.int64) if plugged is None else plugged)
        self._extent = outline.extent(lattice, self.all_holes_xy())

    # ------------------------------------------------------------------ construction helpers
    def _set_plugged(self, plugged: ArrayLike) -> None:
        """Install the plugged set (replacing any previous one) and derive the free grid."""
        ij = np.asarray(plugged, dtype=np.int64).reshape(-1, 2)
        ok = self.has_hole(ij)
        if not np.all(ok):
            bad = ij[np.flatnonzero(~ok)[0]]
            row, col = self.lattice.ij_to_rowcol(bad)
            raise ValueError(
                f"cannot plug (row {row}, column {col}): not a hole of plate {self.name!r}"
            )
        grid = np.zeros(self._hole.shape, dtype=bool)
        if len(ij):
            rel = ij - self._lo
            grid[rel[:, 0], rel[:, 1]] = True
        grid.setflags(write=False)
        self._plugged = grid
        free = self._hole & ~grid & ~self._blocked
        free.setflags(write=False)
        self._free = free
        self._n_plugged = int(grid.sum())

    def with_plugged(self, ij: ArrayLike) -> TubePlate:
        """The same plate with exactly this set of plugged holes (K, 2).

        Cheap: the hole and keep-out grids are shared, only the plugged/free grids are new, so
        an environment can re-draw random obstacles every episode.
        """
        new = object.__new__(TubePlate)
        new.__dict__.update(self.__dict__)
        new._set_plugged(ij)
        return new

    # ------------------------------------------------------------------ lookups
    def _lookup(self, grid: NDArray[np.bool_], ij: ArrayLike) -> NDArray[np.bool_]:
        """Vectorised ``grid[ij - lo]`` that is False outside the grid.

        Written as flat indexing into the contiguous grid: this is the innermost call of the
        gait environment's landability masks, and numpy's per-call overhead dominates there.
        """
        ij = np.asarray(ij, dtype=np.int64)
        n0, n1 = int(self._shape[0]), int(self._shape[1])
        r0 = ij[..., 0] - self._lo[0]
        r1 = ij[..., 1] - self._lo[1]
        inside = (r0 >= 0) & (r0 < n0) & (r1 >= 0) & (r1 < n1)
        if grid.size == 0:
            return inside
        flat = np.where(inside, r0 * n1 + r1, 0)
        return grid.reshape(-1)[flat] & inside

    def has_hole(self, ij: ArrayLike) -> NDArray[np.bool_]:
        """True where ``ij`` (..., 2) is a drilled hole of this plate (plugged or not)."""
        return self._lookup(self._hole, ij)

    def is_plugged(self, ij: ArrayLike) -> NDArray[np.bool_]:
        """True where ``ij`` (..., 2) is a plugged hole."""
        return self._lookup(self._plugged, ij)

    def in_keepout(self, ij: ArrayLike) -> NDArray[np.bool_]:
        """True where ``ij`` is a hole whose centre lies in a keep-out zone."""
        return self._lookup(self._blocked, ij)

    def is_free(self, ij: ArrayLike) -> NDArray[np.bool_]:
        """True where a toe may go: a hole, not plugged, centre not in a keep-out zone."""
        return self._lookup(self._free, ij)

    def foothold_problem(self, ij: ArrayLike) -> str | None:
        """Why a single hole ``ij`` (2,) cannot take a toe, as one line; None when it can."""
        ij = np.asarray(ij, dtype=np.int64)
        row, col = (int(v) for v in self.lattice.ij_to_rowcol(ij))
        where = f"hole (row {row}, column {col}) of plate {self.name!r}"
        if not self.has_hole(ij):
            return f"(row {row}, column {col}) is not a hole of plate {self.name!r}"
        if self.is_plugged(ij):
            return f"{where} is plugged"
        if self.in_keepout(ij):
            return f"{where} lies in a keep-out zone"
        return None

    # ------------------------------------------------------------------ enumeration
    @property
    def n_holes(self) -> int:
        """Number of drilled holes (plugged ones included)."""
        return len(self.all_holes())

    @property
    def n_plugged(self) -> int:
        """Number of plugged holes."""
        return self._n_plugged

    @property
    def n_free(self) -> int:
        """Number of holes a toe may use."""
        return int(self._free.sum())

    def all_holes(self) -> NDArray[np.int64]:
        """Every hole (H, 2), row by row (ascending j, then i): a stable order for tables."""
        if self._all_holes is None:
            rel = np.argwhere(self._hole)
            rel = rel[np.lexsort((rel[:, 0], rel[:, 1]))]
            holes = (rel + self._lo).astype(np.int64)
            holes.setflags(write=False)
            self._all_holes = holes
        return self._all_holes

    def all_holes_xy(self) -> NDArray[np.float64]:
        """Centres (H, 2) in mm of ``all_holes()``."""
        return self.lattice.to_xy(self.all_holes())

    def plugged_holes(self) -> NDArray[np.int64]:
        """Plugged holes (K, 2), in the order of ``all_holes()``."""
        holes = self.all_holes()
        return holes[self.is_plugged(holes)]

    def free_holes(self) -> NDArray[np.int64]:
        """Free holes (F, 2), in the order of ``all_holes()``."""
        holes = self.all_holes()
        return holes[self.is_free(holes)]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Plate surface (xmin, ymin, xmax, ymax), mm."""
        xmin, ymin, xmax, ymax = self._extent
        return (xmin, ymin, xmax, ymax)

    def rowcol_ranges(self) -> tuple[tuple[int, int], tuple[int, int]]:
        """((row min, row max), (column min, column max)) over the holes, for messages."""
        holes = self.all_holes()
        if len(holes) == 0:
            return (0, -1), (0, -1)
        rc = self.lattice.ij_to_rowcol(holes)
        lo, hi = rc.min(axis=0), rc.max(axis=0)
        return (int(lo[0]), int(hi[0])), (int(lo[1]), int(hi[1]))

    # ------------------------------------------------------------------ neighbourhoods
    def holes_within(
        self, xy: ArrayLike, radius: float, free_only: bool = False
    ) -> NDArray[np.int64]:
        """Holes (K, 2) whose centres lie within ``radius`` mm of ``xy`` (2,), nearest first.

        Cost is O(radius^2 / pitch^2): the lattice vectors near the query point are tested,
        not the plate's holes.
        """
        point = np.asarray(xy, dtype=np.float64).reshape(2)
        if radius < 0:
            return np.zeros((0, 2), dtype=np.int64)
        lat = self.lattice
        # Any lattice point near the query will do as the centre of the candidate disk, as long
        # as the disk grows by that point's distance; rounding the fractional coordinates is
        # cheaper than the exact nearest point and is off by at most half the long diagonal.
        centre = np.rint(lat.to_frac(point)).astype(np.int64)
        cand = centre + lat.vectors_within(radius + lat.rounding_slack)
        delta = lat.to_xy(cand) - point
        d2 = np.einsum("ij,ij->i", delta, delta)
        keep = (d2 <= radius * radius) & self._lookup(self._free if free_only else self._hole, cand)
        cand, d2 = cand[keep], d2[keep]
        return cand[np.argsort(d2, kind="stable")]

    def nearest_hole(self, xy: ArrayLike, free_only: bool = False) -> NDArray[np.int64] | None:
        """The hole (2,) nearest to ``xy`` (2,) in mm; None when the plate has no such hole.

        Grows a search disk from the lattice's covering radius, doubling it until a hole is
        inside: every hole within the disk is tested, so the first hit is the exact nearest.
        Near the plate this touches a few dozen lattice points; far outside it (where the disk
        would hold more lattice points than the plate has holes) it falls back to the hole list.
        """
        point = np.asarray(xy, dtype=np.float64).reshape(2)
        n_candidates = self.n_free if free_only else self.n_holes
        if n_candidates == 0:
            return None
        radius = self.lattice.covering_radius
        while True:
            n_vectors = math.pi * (radius + self.lattice.covering_radius) ** 2
            if n_vectors / self.lattice.cell_area > 4 * n_candidates:
                holes = self.free_holes() if free_only else self.all_holes()
                d = np.linalg.norm(self.lattice.to_xy(holes) - point, axis=-1)
                return holes[int(np.argmin(d))].copy()
            found = self.holes_within(point, radius, free_only=free_only)
            if len(found):
                return found[0].copy()
            radius *= 2

    def __repr__(self) -> str:
        return (
            f"TubePlate({self.name!r}, {self.lattice.kind}, pitch={self.lattice.pitch} mm, "
            f"holes={self.n_holes}, plugged={self.n_plugged}, keepouts={len(self.keepouts)})"
        )
