"""Square and triangular hole lattices: integer lattice coordinates, plate mm, (row, column).

A tube sheet is drilled on a regular lattice, so every hole is named exactly by two integers
``ij`` with centre ``i * a1 + j * a2`` (mm). Planners and workspaces work in ``ij`` because lattice
vectors are translation invariant: a foot offset that is reachable from one hole is reachable
from every hole. Utilities, however, name holes by (row, column); the conversion lives here so
that there is exactly one definition of it (see the shared contract):

- square:     a1 = (p, 0), a2 = (0, p);            row = j, column = i
- triangular: a1 = (p, 0), a2 = (p/2, p*sqrt(3)/2); row = j, column = i + floor(j/2)
  (each row is a straight line of holes, odd rows shifted right by p/2).

All positions are float64 arrays of shape (..., 2) in mm; lattice indices are int64 (..., 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

LatticeKind = Literal["square", "triangular"]

#: The four corners of the lattice cell holding a point, as offsets from its floor corner.
_CELL_CORNERS = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=np.int64)
#: Up to this many points, :meth:`Lattice.nearest_ij` runs in plain floats.
_FEW = 8


@dataclass(frozen=True)
class Lattice:
    """A 2-D Bravais lattice of tube holes with pitch ``pitch`` (mm).

    Equality and hashing use ``(kind, pitch)`` only, so a lattice can key a cache (the robot's
    workspace tables are computed once per lattice).
    """

    kind: LatticeKind
    pitch: float
    a1: NDArray[np.float64] = field(init=False, compare=False, repr=False)
    a2: NDArray[np.float64] = field(init=False, compare=False, repr=False)
    _basis: NDArray[np.float64] = field(init=False, compare=False, repr=False)
    _inverse: NDArray[np.float64] = field(init=False, compare=False, repr=False)
    _vector_cache: dict[float, NDArray[np.int64]] = field(
        init=False, compare=False, repr=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        if self.kind not in ("square", "triangular"):
            raise ValueError(f"lattice kind must be 'square' or 'triangular', got {self.kind!r}")
        if not (math.isfinite(self.pitch) and self.pitch > 0):
            raise ValueError(f"lattice pitch must be a positive length in mm, got {self.pitch!r}")
        p = float(self.pitch)
        a1 = np.array([p, 0.0])
        if self.kind == "square":
            a2 = np.array([0.0, p])
        else:
            a2 = np.array([p / 2, p * math.sqrt(3) / 2])
        basis = np.column_stack([a1, a2])  # xy = basis @ ij
        for name, value in (
            ("pitch", p),
            ("a1", a1),
            ("a2", a2),
            ("_basis", basis),
            ("_inverse", np.linalg.inv(basis)),
        ):
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)

    # ------------------------------------------------------------------ geometry constants
    @property
    def cell_area(self) -> float:
        """Plate area per hole, mm^2 (p^2 square, p^2*sqrt(3)/2 triangular): hole density^-1."""
        return float(abs(np.linalg.det(self._basis)))

    @property
    def covering_radius(self) -> float:
        """Largest distance of any plate point from its nearest lattice point, mm.

        A disk of this radius around any point contains a lattice point, which bounds how far
        a neighbourhood query must look beyond its own radius.
        """
        return self.pitch / math.sqrt(2) if self.kind == "square" else self.pitch / math.sqrt(3)

    @property
    def rounding_slack(self) -> float:
        """Largest distance from a point to the lattice point at its rounded fractional
        coordinates, mm: half the long diagonal |a1 + a2| / 2 of the cell."""
        return float(np.linalg.norm(self.a1 + self.a2)) / 2

    # ------------------------------------------------------------------ conversions
    def to_xy(self, ij: ArrayLike) -> NDArray[np.float64]:
        """Hole centres (mm, shape (..., 2)) of lattice coordinates ``ij`` (..., 2).

        Written elementwise, ``i a1 + j a2``, not as a matrix product: BLAS rounds a product
        of one point and of many differently on the triangular basis, which gave the same hole
        centres a last bit apart. Compiled code (``tubeclimb.env``) uses this same formula.
        """
        ij = np.asarray(ij, dtype=np.float64)
        return ij[..., :1] * self.a1 + ij[..., 1:] * self.a2

    def to_frac(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Real-valued lattice coordinates of plate points ``xy`` (mm): the inverse of to_xy
        (elementwise, like :meth:`to_xy`)."""
        xy = np.asarray(xy, dtype=np.float64)
        inv = self._inverse
        return xy[..., :1] * inv[:, 0] + xy[..., 1:] * inv[:, 1]

    def nearest_ij(self, xy: ArrayLike) -> NDArray[np.int64]:
        """Exact nearest lattice point of each plate point ``xy`` (mm, (..., 2)).

        Rounding fractional coordinates is not exact on the skewed triangular basis, so the four
        corners of the cell holding the point are compared. That is exact for both lattices: the
        cell splits into two equilateral (or right isosceles) triangles whose circumcentres lie
        inside them, so the nearest lattice point is a vertex of the triangle holding the point.
        """
        pts = np.asarray(xy, dtype=np.float64)
        if pts.ndim == 2 and pts.shape[0] <= _FEW and pts.shape[1] == 2:
            return self._nearest_few(pts)
        base = np.floor(self.to_frac(pts)).astype(np.int64)
        cand = base[..., None, :] + _CELL_CORNERS  # (..., 4, 2)
        d2 = np.sum((self.to_xy(cand) - pts[..., None, :]) ** 2, axis=-1)
        best = np.argmin(d2, axis=-1)
        return np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]

    def _nearest_few(self, pts: NDArray[np.float64]) -> NDArray[np.int64]:
        """:meth:`nearest_ij` of a few points (K, 2): the same two matrix products on the same
        arrays (so the same rounding, whatever the BLAS does), the floor, squared distances and
        first smallest in plain floats, instead of ~20 array calls that cost ~100 us on a
        handful of points (the environment asks for four at every start and goal draw)."""
        cand = []
        for f0, f1 in self.to_frac(pts).tolist():
            i, j = math.floor(f0), math.floor(f1)
            cand.append(((i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)))
        corners_xy = self.to_xy(np.array(cand, dtype=np.int64).reshape(-1, 4, 2)).tolist()
        best = []
        for corners, xy, (x, y) in zip(cand, corners_xy, pts.tolist(), strict=True):
            d2 = [(cx - x) ** 2 + (cy - y) ** 2 for cx, cy in xy]
            best.append(corners[d2.index(min(d2))])
        return np.array(best, dtype=np.int64).reshape(-1, 2)

    def ij_to_rowcol(self, ij: ArrayLike) -> NDArray[np.int64]:
        """User-facing (row, column) addresses of lattice coordinates (..., 2)."""
        ij = np.asarray(ij, dtype=np.int64)
        i, j = ij[..., 0], ij[..., 1]
        column = i if self.kind == "square" else i + np.floor_divide(j, 2)
        return np.stack([j, column], axis=-1)

    def rowcol_to_ij(self, rc: ArrayLike) -> NDArray[np.int64]:
        """Lattice coordinates of (row, column) addresses (..., 2): the inverse of ij_to_rowcol."""
        rc = np.asarray(rc, dtype=np.int64)
        row, column = rc[..., 0], rc[..., 1]
        i = column if self.kind == "square" else column - np.floor_divide(row, 2)
        return np.stack([i, row], axis=-1)

    # ------------------------------------------------------------------ neighbourhoods
    def vectors_within(self, radius: float) -> NDArray[np.int64]:
        """All lattice vectors ``v`` (K, 2) with ``|v| <= radius`` (mm), the zero vector included.

        Sorted by length, then by angle in (-pi, pi], so the order is the same on every machine
        (action indices of the gait MDP are positions in such lists). The result is cached per
        radius and read-only: neighbourhood queries reuse it instead of scanning the plate.
        """
        key = float(radius)
        cached = self._vector_cache.get(key)
        if cached is not None:
            return cached
        if key < 0:
            vecs = np.zeros((0, 2), dtype=np.int64)
        else:
            # |i a1 + j a2| >= (sqrt(3)/2) p max(|i|, |j|) for both bases, so this box suffices.
            n = int(math.ceil(key / (self.pitch * math.sqrt(3) / 2))) + 1
            r = np.arange(-n, n + 1, dtype=np.int64)
            grid = np.stack(np.meshgrid(r, r, indexing="ij"), axis=-1).reshape(-1, 2)
            xy = self.to_xy(grid)
            norm = np.hypot(xy[:, 0], xy[:, 1])
            keep = norm <= key * (1 + 1e-12) + 1e-9
            grid, xy, norm = grid[keep], xy[keep], norm[keep]
            angle = np.arctan2(xy[:, 1], xy[:, 0])
            angle = np.where(angle <= -math.pi + 1e-12, math.pi, angle)
            order = np.lexsort((np.round(angle, 12), np.round(norm, 9)))
            vecs = np.ascontiguousarray(grid[order])
        vecs.setflags(write=False)
        self._vector_cache[key] = vecs
        return vecs
