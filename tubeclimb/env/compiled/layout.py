"""The array layouts the compiled functions share, and the named structures that carry them.

Compiled functions take plain arrays and floats (a tuple of arrays costs reference counting on
every call, a Python object cannot be passed at all), so the Python side keeps them in the
named tuples below and spreads them into the calls (``*tables``); the field order is the
argument order of the compiled signatures.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Columns of the per-leg parameter rows (``legs`` (4, 10)): hip x, y; link 1, 2; knee sign;
#: lower hip limit; table origin x, y (all mm, rad); corner cell of the cropped table.
HX, HY, L1, L2, KS, QLO, OX, OY, CI, CJ = range(10)
#: Entries of ``consts``: table cell (mm), table size, link clearance (mm), split gap (0.1 mm),
#: whether some leg pair is not split by the base y axis (1.0 / 0.0), 1 / cell when that is
#: exact (the cell a power of two: then ``x * (1 / cell) == x / cell`` bit for bit), else 0.
CELL, SIZE, CLEAR, GAP, OTHER, INV_CELL = range(6)
#: Table value of a cell that is not certainly feasible (extents are clipped to +-32000).
INFEASIBLE = -32768
#: Rows (of 2) of ``landing_geometry_nb``'s scratch: support triangle (3), half-plane normals
#: (7), their offsets (7, first column), the stance test's work rows (4 x 6 = 12 rows of 2).
SCRATCH_ROWS = 29


class StanceTables(NamedTuple):
    """The robot and its stance table as ``feasible_nb`` reads them (mm, rad)."""

    #: (4, 10) per-leg parameters, columns :data:`HX` ... :data:`CJ`
    legs: FloatArray
    #: (6,) scalars, entries :data:`CELL` ... :data:`INV_CELL`
    consts: FloatArray
    #: (4, W0, W1) int16, ``stance.stance_table``
    table: NDArray[np.int16]
    #: (S, 2) leg pairs split by the base y axis (front leg first), culled by x extents
    split: IntArray
    #: (K, 4) link pairs (leg a, link of a, leg b, link of b) of the exact leg-leg test
    links: IntArray


class SupportParams(NamedTuple):
    """The stable region's parameters (``support_halfplanes``, ``snap_inside``; mm)."""

    rect_margin: float
    threshold: float
    #: half-size of the square around the feet's centre (inf: none)
    max_offset: float
    use_centre: bool
    #: (2,) mean nominal foot in the plate frame
    nominal_offset: FloatArray
    #: (2, 2) lattice basis (columns a1, a2) and its inverse
    basis: FloatArray
    inv_basis: FloatArray
    subdivisions: float


class PlannerParams(NamedTuple):
    """The base motion planner's rule (``BaseMotionPlanner``; mm)."""

    margin: float
    #: (P, 2) search offsets in the heading frame, in ring order
    grid: FloatArray
    trajectory_step: float
