"""The compiled route of the landing oracle: the same tables as the numpy reference
(:class:`tubeclimb.env.masks.LandingOracle`), stages 1-6 and the result arrays in compiled code.

A memo hit costs one compiled call, a miss one more where the stance tables decide alone (no
keep-out zone near), else the reference's numpy geometry between the compiled screening and
finishing (there stages 4-6 include the swing test, which the kernel has no twin of because
only a zone can fail it: :mod:`.landing`). :func:`tubeclimb.env.world.build_world` chooses
this class or the reference once per task (``compiled_masks``); tests compare the two on many
states.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.kernel_geometry import KernelGeometry
from tubeclimb.env.compiled.memo_key import memo_entry_nb, memo_key_nb
from tubeclimb.env.compiled.table import finish_table_nb, hit_table_nb, screen_nb, todo_nb
from tubeclimb.env.masks import FAR, KEY_SCALE, KEY_SHIFT, LandingOracle, LandingTable

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class CompiledLandingOracle(LandingOracle):
    """:class:`~tubeclimb.env.masks.LandingOracle` with its stages compiled.

    Takes the reference's arguments; ``feasibility`` must be table-driven
    (:class:`~tubeclimb.env.fastcheck.TableFeasibility`), and the planner must order ties by
    grid.
    """

    make_memo_entry = staticmethod(memo_entry_nb)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        #: The arrays of the compiled stages, gathered once.
        self.kernel = KernelGeometry(
            self.feasibility,
            self.planner,
            yaw=self.yaw,
            rect_margin=self.rect_margin,
            threshold=self.threshold,
            max_offset=self.max_offset,
            nominal_offset=self.nominal_offset,
            basis=self.basis,
            subdivisions=self.subdivisions,
        )
        reach = float(getattr(self.feasibility, "swing_radius", 0.0))
        if self.kernel.keepouts is not None and self.kernel.keepout_clear < reach:
            # The kernel has no swing test: it must only see states no zone's swing reaches.
            raise ValueError(
                f"the kernel's keep-out clearance {self.kernel.keepout_clear:g} mm is below the "
                f"swing test's reach {reach:g} mm"
            )

    def evaluate(
        self,
        plate: Any,
        base: FloatArray,
        feet_ij: IntArray,
        swing: int,
        goal: FloatArray,
        feet_xy: FloatArray | None = None,
    ) -> LandingTable:
        """:meth:`LandingOracle.evaluate` with stages 1-6 and the result arrays compiled."""
        n = self.n_actions
        codes = self.plate_codes(plate)
        dest, ref, use_memo, key, entry = self._lookup(base, feet_ij, swing, goal)
        plate_c = np.empty(n, dtype=np.int8)
        reasons = np.empty(n, dtype=np.int8)
        mask = np.empty(n, dtype=bool)
        target = np.empty((n, 2))
        desired = np.empty((n, 2))
        if entry is not None:
            self.hits += 1
            count = hit_table_nb(
                feet_ij,
                swing,
                self.offsets,
                codes.codes,
                codes.lo,
                *entry,
                ref,
                plate_c,
                reasons,
                mask,
                target,
                desired,
            )
        else:
            self.misses += 1
            rel = np.empty(n, dtype=np.int8)
            raw = np.empty((n, 2))
            if feet_xy is None:
                feet_xy = self.lattice.to_xy(feet_ij)
            valid = self.leg_valid[swing]
            if self.kernel.applies(base):
                count = self.kernel.table(
                    base,
                    feet_ij,
                    feet_xy,
                    swing,
                    dest,
                    self.offsets,
                    self.offsets_xy,
                    valid,
                    codes.codes,
                    codes.lo,
                    not use_memo,
                    (rel, plate_c, desired, raw, reasons, mask, target),
                )
            else:
                desired[:] = np.nan
                raw[:] = np.nan
                screen_nb(feet_ij, swing, self.offsets, valid, codes.codes, codes.lo, rel, plate_c)
                idx = todo_nb(rel, plate_c, not use_memo)
                if len(idx):
                    self.landing_geometry(base, feet_xy, swing, dest, idx, rel, desired, raw)
                count = finish_table_nb(rel, plate_c, raw, reasons, mask, target)
            if use_memo:
                assert key is not None  # a memo key whenever use_memo
                self._store(key, rel, raw, ref)
        return LandingTable(
            swing, mask, reasons, feet_ij[swing].copy(), self.offsets, desired, target, count
        )

    def _lookup(
        self, base: FloatArray, feet_ij: IntArray, swing: int, goal: FloatArray
    ) -> tuple[FloatArray, FloatArray, bool, tuple | None, tuple | None]:
        """:meth:`LandingOracle._lookup` in one compiled call (:func:`.memo_key.memo_key_nb`):
        the same numbers."""
        use_memo = self._memo_allowed(base)
        dest, ref = np.empty(2), np.empty(2)
        key = memo_key_nb(
            base,
            goal,
            feet_ij,
            swing,
            self.basis,
            self._inv_basis,
            self.near_goal,
            self.direction_bins,
            float(self.subdivisions),
            FAR,
            KEY_SCALE,
            KEY_SHIFT,
            dest,
            ref,
        )
        return dest, ref, use_memo, key, self.memo.get(key) if use_memo else None
