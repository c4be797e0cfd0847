"""Stages 4-6 of the mask for every surviving candidate: the compiled twin of
``LandingOracle.landing_geometry`` (:mod:`tubeclimb.env.masks`).

One candidate foot-point after another, each stopped at its first failing test: the landing
stance (:mod:`.stance`), the stable region and its nearest point to the destination snapped
to the refined lattice grid (:mod:`.support`), the base motion (:mod:`.base_path`).

The swing test of the reference (stage 4b, :func:`tubeclimb.env.swing.swing_clear`) has no
twin here on purpose: it can only fail through a keep-out zone within a leg's reach of the
base, and this kernel runs only for states with no zone within
:attr:`~.kernel_geometry.KernelGeometry.keepout_clear` of the base, a larger radius (checked
when :class:`~.oracle.CompiledLandingOracle` is built). Nearer a zone the compiled route runs
the reference's own stages 4-6, swing test included.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.base_path import plan_landing_motions_nb
from tubeclimb.env.compiled.jit import no_refcount
from tubeclimb.env.compiled.stance import feasible_nb
from tubeclimb.env.compiled.support import (
    project_onto_region_nb,
    snap_inside_nb,
    support_halfplanes_nb,
)
from tubeclimb.env.reasons import Reason

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

LANDING_INFEASIBLE = int(Reason.LANDING_INFEASIBLE)
NO_STABLE_REGION = int(Reason.NO_STABLE_REGION)
NO_BASE_MOTION = int(Reason.NO_BASE_MOTION)


@no_refcount
def landing_geometry_nb(
    base: FloatArray,
    feet_xy: FloatArray,
    swing: int,
    dest: FloatArray,
    idx: IntArray,
    offsets_xy: FloatArray,
    c: float,
    s: float,
    sup_params: Any,
    planner_params: Any,
    legs: FloatArray,
    consts: FloatArray,
    table: NDArray[np.int16],
    split: IntArray,
    links: IntArray,
    reasons: NDArray[np.int8],
    desired: FloatArray,
    target: FloatArray,
    feet: FloatArray,
    scratch: FloatArray,
) -> None:
    """Stages 4-6 for candidates ``idx``: fill ``reasons``, ``desired`` and ``target`` (N, ...).

    ``sup_params``: the fields of :class:`~.layout.SupportParams` as a plain tuple;
    ``planner_params``: those of :class:`~.layout.PlannerParams`; ``legs`` ... ``links``:
    :class:`~.layout.StanceTables` (:func:`~.stance.feasible_nb`). All mm, plate frame.
    ``feet`` (4, 2) and ``scratch`` (:data:`~.layout.SCRATCH_ROWS`, 2) are the caller's work
    space (this function allocates nothing, see :data:`~.jit.no_refcount`).
    """
    rect_margin, threshold, max_offset, use_centre, nominal, basis, inv, sub = sup_params
    margin, grid, step = planner_params
    bx, by = base[0], base[1]
    nxt = (swing + 1) % 4
    for leg in range(4):
        feet[leg, 0], feet[leg, 1] = feet_xy[leg, 0], feet_xy[leg, 1]
    sup = scratch[0:3]
    nrm = scratch[3:10]
    off = scratch[10:17, 0]
    work = scratch[17:29].reshape((4, 6))

    for q in range(idx.shape[0]):
        a = idx[q]
        feet[swing, 0] = feet_xy[swing, 0] + offsets_xy[a, 0]
        feet[swing, 1] = feet_xy[swing, 1] + offsets_xy[a, 1]
        if not feasible_nb(bx, by, c, s, feet, legs, consts, table, split, links, work, swing):
            reasons[a] = LANDING_INFEASIBLE
            continue
        v = 0
        for leg in range(4):
            if leg != nxt:
                sup[v, 0], sup[v, 1] = feet[leg, 0], feet[leg, 1]
                v += 1
        cx = (((feet[0, 0] + feet[1, 0]) + feet[2, 0]) + feet[3, 0]) / 4.0 - nominal[0]
        cy = (((feet[0, 1] + feet[1, 1]) + feet[2, 1]) + feet[3, 1]) / 4.0 - nominal[1]
        support_halfplanes_nb(
            sup, c, s, rect_margin, threshold, cx, cy, max_offset, use_centre, nrm, off
        )
        px, py, ok = project_onto_region_nb(dest[0], dest[1], nrm, off)
        if not ok:
            reasons[a] = NO_STABLE_REGION
            continue
        px, py = snap_inside_nb(px, py, nrm, off, basis, inv, sub)
        desired[a, 0], desired[a, 1] = px, py
        found, tx, ty = plan_landing_motions_nb(
            bx,
            by,
            px,
            py,
            sup,
            nrm,
            off,
            c,
            s,
            margin,
            grid,
            step,
            feet,
            legs,
            consts,
            table,
            split,
            links,
            work,
            swing,
        )
        if found:
            reasons[a] = 0
            target[a, 0], target[a, 1] = tx, ty
        else:
            reasons[a] = NO_BASE_MOTION
