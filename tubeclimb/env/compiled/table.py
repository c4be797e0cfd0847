"""A landing table in one compiled call: stages 1-3 (array lookups), stages 4-6
(:mod:`.landing`) and the result arrays of :class:`tubeclimb.env.masks.LandingTable`.

In numpy stages 1-3 and the final arrays cost a dozen small array calls per step, more than a
memo hit's whole useful work; here they are one pass each, and a whole table one dispatch.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.jit import inline, no_refcount
from tubeclimb.env.compiled.landing import landing_geometry_nb
from tubeclimb.env.compiled.layout import SCRATCH_ROWS
from tubeclimb.env.reasons import Reason

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

OUT_OF_WORKSPACE = int(Reason.OUT_OF_WORKSPACE)
NO_HOLE = int(Reason.NO_HOLE)
OCCUPIED = int(Reason.OCCUPIED)


@no_refcount
def plate_codes_nb(
    feet_ij: IntArray,
    swing: int,
    offsets: IntArray,
    codes: NDArray[np.int8],
    lo: IntArray,
    plate: NDArray[np.int8],
) -> None:
    """Stage 2: the plate's own code of every target hole into ``plate`` (N,), from the
    :class:`tubeclimb.env.masks.PlateCodes` grid ``codes`` with corner ``lo`` (NO_HOLE off it)."""
    n0, n1 = codes.shape
    u0, v0 = feet_ij[swing, 0] - lo[0], feet_ij[swing, 1] - lo[1]
    for a in range(offsets.shape[0]):
        u, v = u0 + offsets[a, 0], v0 + offsets[a, 1]
        plate[a] = codes[u, v] if 0 <= u < n0 and 0 <= v < n1 else NO_HOLE


@no_refcount
def screen_nb(
    feet_ij: IntArray,
    swing: int,
    offsets: IntArray,
    valid: NDArray[np.bool_],
    codes: NDArray[np.int8],
    lo: IntArray,
    rel: NDArray[np.int8],
    plate: NDArray[np.int8],
) -> None:
    """Stages 1-3 of every candidate: ``rel`` (N,) the workspace and occupancy codes (the
    memoised, plate-independent part), ``plate`` (N,) the plate's codes (:func:`plate_codes_nb`).

    The numpy route spends ~10 array calls of a few microseconds each on what is one pass here.
    """
    plate_codes_nb(feet_ij, swing, offsets, codes, lo, plate)
    fi, fj = feet_ij[swing, 0], feet_ij[swing, 1]
    for a in range(offsets.shape[0]):
        if not valid[a]:
            rel[a] = OUT_OF_WORKSPACE
            continue
        ci, cj = fi + offsets[a, 0], fj + offsets[a, 1]
        occupied = offsets[a, 0] == 0 and offsets[a, 1] == 0
        for leg in range(4):
            if leg != swing and feet_ij[leg, 0] == ci and feet_ij[leg, 1] == cj:
                occupied = True
        rel[a] = OCCUPIED if occupied else 0


@numba.njit(cache=True)
def todo_nb(rel: NDArray[np.int8], plate: NDArray[np.int8], skip_blocked: bool) -> IntArray:
    """Candidates that reach the geometric stages (plate-blocked ones skipped if asked)."""
    idx = np.empty(rel.shape[0], dtype=np.int64)
    k = 0
    for a in range(rel.shape[0]):
        if rel[a] == 0 and not (skip_blocked and plate[a] != 0):
            idx[k] = a
            k += 1
    return idx[:k]


@inline
def _final_reason(rel: int, plate: int) -> int:
    """The plate's code comes after the workspace in the reason order, before the rest."""
    return plate if plate != 0 and rel != OUT_OF_WORKSPACE else rel


@no_refcount
def finish_table_nb(
    rel: NDArray[np.int8],
    plate: NDArray[np.int8],
    raw_target: FloatArray,
    reasons: NDArray[np.int8],
    mask: NDArray[np.bool_],
    target: FloatArray,
) -> int:
    """Final ``reasons``, ``mask`` and ``target`` (``raw_target`` where landable, else NaN)
    from the relative reasons and the plate's codes; returns the number of landable actions."""
    count = 0
    for a in range(rel.shape[0]):
        r = _final_reason(rel[a], plate[a])
        reasons[a] = r
        mask[a] = r == 0
        if r == 0:
            target[a, 0], target[a, 1] = raw_target[a, 0], raw_target[a, 1]
            count += 1
        else:
            target[a, 0] = target[a, 1] = np.nan
    return count


@no_refcount
def hit_table_nb(
    feet_ij: IntArray,
    swing: int,
    offsets: IntArray,
    codes: NDArray[np.int8],
    lo: IntArray,
    rel: NDArray[np.int8],
    landable: IntArray,
    rel_target: FloatArray,
    ref: FloatArray,
    plate: NDArray[np.int8],
    reasons: NDArray[np.int8],
    mask: NDArray[np.bool_],
    target: FloatArray,
    desired: FloatArray,
) -> int:
    """The table of a memo hit: entry (``rel``, ``landable``, their targets relative to the
    swing foot ``ref``) plus this plate's codes. Desired points are not memoised (NaN).
    Returns the number of landable actions."""
    plate_codes_nb(feet_ij, swing, offsets, codes, lo, plate)
    for a in range(rel.shape[0]):
        r = _final_reason(rel[a], plate[a])
        reasons[a] = r
        mask[a] = r == 0
        target[a, 0] = target[a, 1] = desired[a, 0] = desired[a, 1] = np.nan
    count = 0
    for k in range(landable.shape[0]):
        a = landable[k]
        if mask[a]:
            target[a, 0] = rel_target[k, 0] + ref[0]
            target[a, 1] = rel_target[k, 1] + ref[1]
            count += 1
    return count


@numba.njit(cache=True)
def landing_table_nb(
    base: FloatArray,
    feet_ij: IntArray,
    feet_xy: FloatArray,
    swing: int,
    dest: FloatArray,
    offsets: IntArray,
    offsets_xy: FloatArray,
    valid: NDArray[np.bool_],
    codes: NDArray[np.int8],
    lo: IntArray,
    skip_blocked: bool,
    c: float,
    s: float,
    sup_params: Any,
    planner_params: Any,
    legs: FloatArray,
    consts: FloatArray,
    table: NDArray[np.int16],
    split: IntArray,
    links: IntArray,
    rel: NDArray[np.int8],
    plate: NDArray[np.int8],
    desired: FloatArray,
    raw_target: FloatArray,
    reasons: NDArray[np.int8],
    mask: NDArray[np.bool_],
    target: FloatArray,
) -> int:
    """The whole table of one state in one call: stages 1-3 (:func:`screen_nb`), 4-6
    (:func:`landing_geometry_nb`) and the plate on top (:func:`finish_table_nb`).

    ``rel``, ``desired`` and ``raw_target`` get the plate-independent results (what the memo
    keeps; NaN where not computed). One dispatch instead of four: a numba call costs
    microseconds of argument checking.
    """
    for a in range(desired.shape[0]):
        desired[a, 0] = desired[a, 1] = raw_target[a, 0] = raw_target[a, 1] = np.nan
    screen_nb(feet_ij, swing, offsets, valid, codes, lo, rel, plate)
    idx = todo_nb(rel, plate, skip_blocked)
    if idx.shape[0]:
        landing_geometry_nb(
            base,
            feet_xy,
            swing,
            dest,
            idx,
            offsets_xy,
            c,
            s,
            sup_params,
            planner_params,
            legs,
            consts,
            table,
            split,
            links,
            rel,
            desired,
            raw_target,
            np.empty((4, 2)),
            np.empty((SCRATCH_ROWS, 2)),
        )
    return finish_table_nb(rel, plate, raw_target, reasons, mask, target)
