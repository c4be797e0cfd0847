"""Stance feasibility from the per-leg tables: the compiled twin of
:meth:`tubeclimb.env.fastcheck.TableFeasibility.feasible`, one stance per call.

A stance is looked up leg by leg in one cropped int16 table (:func:`stance_table`); legs whose
x extents come close get the exact leg-leg test of :mod:`.collisions`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.collisions import collide_nb
from tubeclimb.env.compiled.jit import inline
from tubeclimb.env.compiled.layout import (
    CELL,
    CI,
    CJ,
    GAP,
    INFEASIBLE,
    INV_CELL,
    OTHER,
    OX,
    OY,
    SIZE,
)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def exact_reciprocal(x: float) -> float:
    """``1 / x`` when multiplying by it equals dividing by ``x`` exactly (x a power of two,
    away from overflow), else 0.0 (the kernel then divides)."""
    mantissa, _ = math.frexp(x)
    return 1.0 / x if x > 0.0 and mantissa == 0.5 and math.isfinite(1.0 / x) else 0.0


@inline
def feasible_nb(
    bx: float,
    by: float,
    c: float,
    s: float,
    feet: FloatArray,
    legs: FloatArray,
    consts: FloatArray,
    table: NDArray[np.int16],
    split: IntArray,
    links: IntArray,
    work: FloatArray,
    first: int = 0,
) -> bool:
    """``TableFeasibility.feasible`` of one stance: base (bx, by), feet (4, 2), plate frame.

    ``table`` (4, W0, W1) is :func:`stance_table`: the leg's x extent where its cell is
    certainly feasible, :data:`INFEASIBLE` elsewhere, cropped to the feasible cells' box.
    ``split`` (S, 2) are the leg pairs culled by their x extents, ``links`` (K, 4) the link
    pairs (leg a, link of a, leg b, link of b) of the exact test; ``work`` (4, 6) is scratch
    (foot in the base frame, extent, knee), passed in because an allocation per call would
    cost more than the test. Arguments are plain arrays, not tuples: unpacking a tuple of
    arrays costs reference counting on every call. The legs are looked up from ``first`` on
    (the verdict does not depend on the order): the mask starts with the swing leg, the only
    one that moved, so a rejected landing is seen after one lookup instead of up to four.
    """
    cell = consts[CELL]
    inv_cell = consts[INV_CELL]
    size = np.int64(consts[SIZE])
    n0, n1 = table.shape[1], table.shape[2]
    for k in range(4):
        leg = (first + k) & 3
        x = feet[leg, 0] - bx
        y = feet[leg, 1] - by
        fx = c * x + s * y
        fy = -s * x + c * y
        if inv_cell > 0.0:
            u, w = (fx - legs[leg, OX]) * inv_cell, (fy - legs[leg, OY]) * inv_cell
        else:
            u, w = (fx - legs[leg, OX]) / cell, (fy - legs[leg, OY]) / cell
        i = min(max(np.int64(math.floor(u)), 0), size - 1)
        j = min(max(np.int64(math.floor(w)), 0), size - 1)
        i -= np.int64(legs[leg, CI])
        j -= np.int64(legs[leg, CJ])
        if i < 0 or j < 0 or i >= n0 or j >= n1:
            return False
        e = table[leg, i, j]
        if e == INFEASIBLE:
            return False
        work[leg, 0], work[leg, 1], work[leg, 2] = fx, fy, e
    if links.shape[0] == 0:
        return True
    close = consts[OTHER] != 0.0
    for p in range(split.shape[0]):
        a, b = split[p, 0], split[p, 1]
        if np.int32(work[a, 2]) - np.int32(work[b, 2]) < consts[GAP]:
            close = True
    if not close:
        return True
    return not collide_nb(legs, consts, links, work)


def stance_table(
    certain: NDArray[np.bool_], extent: NDArray[np.int16]
) -> tuple[NDArray[np.int16], IntArray]:
    """``TableFeasibility``'s two per-leg rasters as one, cropped: (table, corners (4, 2)).

    The rasters span each hip's whole reach box (4 x 1124^2 cells, 15 MB for the default
    robot), of which a ninth is feasible. One int16 per cell (the extent, :data:`INFEASIBLE`
    where the cell is not certainly feasible) over the box of feasible cells is a sixth of
    that (2.4 MB, mostly cache-resident) and one lookup per leg instead of two: ~10% off the
    kernel. Cells outside the box are infeasible, as before. (The exact leg-leg test runs on a
    few percent of the stances in practice; its knees are closed-form, see
    :func:`~.collisions.closed_form_knees_nb`.)
    """
    boxes = []
    for leg in range(certain.shape[0]):
        ix, iy = np.nonzero(certain[leg])
        if len(ix) == 0:
            boxes.append((0, 0, 0, 0))
        else:
            boxes.append((int(ix.min()), int(iy.min()), int(ix.max()) + 1, int(iy.max()) + 1))
    n0 = max(max(b[2] - b[0] for b in boxes), 1)
    n1 = max(max(b[3] - b[1] for b in boxes), 1)
    table = np.full((certain.shape[0], n0, n1), INFEASIBLE, dtype=np.int16)
    for leg, (i0, j0, i1, j1) in enumerate(boxes):
        sub = np.where(certain[leg, i0:i1, j0:j1], extent[leg, i0:i1, j0:j1], INFEASIBLE)
        table[leg, : i1 - i0, : j1 - j0] = sub
    return table, np.array([b[:2] for b in boxes], dtype=np.int64)
