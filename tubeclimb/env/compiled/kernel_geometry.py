"""The arrays the compiled route needs, gathered once per task from the numpy route's parts.

:class:`KernelGeometry` reads the stance tables of a
:class:`~tubeclimb.env.fastcheck.TableFeasibility`, the robot and the base motion planner
through their public attributes and keeps the result in the named structures of
:mod:`.layout`; its methods are the Python entry points of the compiled landing table and
start placement.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.layout import PlannerParams, StanceTables, SupportParams
from tubeclimb.env.compiled.stance import exact_reciprocal, stance_table
from tubeclimb.env.compiled.start import free_holes_nb, start_base_nb
from tubeclimb.env.compiled.table import landing_table_nb

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class KernelGeometry:
    """The arrays the compiled functions need, gathered once per oracle (mm, rad).

    ``feasibility`` is a :class:`~tubeclimb.env.fastcheck.TableFeasibility`, ``planner`` the
    :class:`~tubeclimb.planners.base_motion.BaseMotionPlanner` (with ``tie_break="grid"``).
    """

    def __init__(
        self,
        feasibility: Any,
        planner: Any,
        *,
        yaw: float,
        rect_margin: float,
        threshold: float,
        max_offset: float | None,
        nominal_offset: FloatArray,
        basis: FloatArray,
        subdivisions: int,
    ) -> None:
        if planner.tie_break != "grid" or not planner.stay_in_rectangle:
            raise ValueError(
                "the kernel implements the planner with tie_break='grid' and stay_in_rectangle=True"
            )
        self.c, self.s = float(np.cos(yaw)), float(np.sin(yaw))
        f, rb = feasibility, feasibility.robot
        table, corners = stance_table(f.certain, f.extent)
        legs = np.column_stack(
            [
                rb.hips,
                rb.link1,
                rb.link2,
                rb.knee_sign,
                np.asarray(rb.hip_limits)[:, 0],
                f.origins,
                corners,
            ]
        ).astype(np.float64)
        consts = np.array(
            [
                f.cell,
                f.size,
                f.clearance,
                f.split_gap,
                bool(f.other_pairs),
                exact_reciprocal(float(f.cell)),
            ],
            dtype=np.float64,
        )
        #: The stance tables and robot, spread into every compiled call (``*self.stance``).
        self.stance = StanceTables(
            legs=np.ascontiguousarray(legs),
            consts=consts,
            table=table,
            split=np.array(f.split_pairs, dtype=np.int64).reshape(-1, 2),
            links=np.column_stack(f.link_pairs).astype(np.int64).reshape(-1, 4),
        )
        basis = np.ascontiguousarray(basis, dtype=np.float64)
        self.support = SupportParams(
            rect_margin=float(rect_margin),
            threshold=float(threshold),
            max_offset=np.inf if max_offset is None else float(max_offset),
            use_centre=max_offset is not None and bool(np.isfinite(max_offset)),
            nominal_offset=np.ascontiguousarray(nominal_offset, dtype=np.float64),
            basis=basis,
            inv_basis=np.asarray(np.linalg.inv(basis), dtype=np.float64),
            subdivisions=float(subdivisions),
        )
        self.planner = PlannerParams(
            margin=float(planner.margin),
            grid=np.ascontiguousarray(planner.offsets),
            trajectory_step=float(planner.trajectory_step),
        )
        # The same values as plain tuples: numba types a plain tuple argument faster than a
        # named one, and these go into every table call.
        self._support_args = tuple(self.support)
        self._planner_args = tuple(self.planner)
        self.keepouts = feasibility.keepouts
        # Every base the kernel asks about lies in the bounding box of feet within leg reach
        # of the current base, or on a segment to it: within twice the reach.
        reach = float(np.max(np.linalg.norm(rb.hips, axis=1) + rb.link1 + rb.link2))
        self.keepout_clear = float(feasibility.keepout_radius) + 2.0 * reach

    def start_base(
        self, feet_xy: FloatArray, centre: FloatArray, threshold: float, feasible: Any
    ) -> FloatArray | None:
        """The start base of a stance (``EpisodeSampler.start_base``'s rule), or None.

        ``feasible(base (1, 2), feet (1, 4, 2))`` decides the stance where the tables do not
        (near keep-out zones)."""
        out = np.empty(2)
        feet = np.ascontiguousarray(feet_xy, dtype=np.float64)
        centre = np.ascontiguousarray(centre, dtype=np.float64)
        sup = self.support
        near = not self.applies(centre)  # the start base lies within reach of the centre
        if not start_base_nb(
            feet,
            centre,
            self.c,
            self.s,
            float(threshold),
            sup.basis,
            sup.inv_basis,
            sup.subdivisions,
            not near,
            *self.stance,
            out,
        ):
            return None
        if near and not bool(feasible(out[None], feet[None])[0]):
            return None
        return out

    def free_holes(self, feet_xy: FloatArray, codes: Any) -> IntArray | None:
        """The holes nearest the points ``feet_xy`` (4, 2) (mm) when they are four distinct free
        holes of the plate whose :class:`~tubeclimb.env.masks.PlateCodes` are ``codes``, else
        None (``EpisodeSampler.free_holes``'s rule)."""
        out = np.empty((4, 2), dtype=np.int64)
        sup = self.support
        ok = free_holes_nb(
            np.ascontiguousarray(feet_xy, dtype=np.float64),
            sup.basis,
            sup.inv_basis,
            codes.codes,
            codes.lo,
            out,
        )
        return out if ok else None

    def applies(self, base: FloatArray) -> bool:
        """Whether the tables decide every stance of this state (no keep-out zone near)."""
        ko = self.keepouts
        return ko is None or bool(np.min(ko.distance(base)) > self.keepout_clear)

    def table(
        self,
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
        out: tuple,
    ) -> int:
        """Stages 1-6 and the plate on top, into ``out`` = (rel, plate, desired, raw_target,
        reasons, mask, target) (see :func:`~.table.landing_table_nb`); the number of landable
        actions."""
        return landing_table_nb(
            base,
            feet_ij,
            feet_xy,
            swing,
            dest,
            offsets,
            offsets_xy,
            valid,
            codes,
            lo,
            skip_blocked,
            self.c,
            self.s,
            self._support_args,
            self._planner_args,
            *self.stance,
            *out,
        )
