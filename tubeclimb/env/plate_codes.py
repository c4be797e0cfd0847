"""The plate's own landability tests (stage 2 of :mod:`tubeclimb.env.masks`) as one lookup.

:class:`PlateCodes` folds "the hole exists", "it is not plugged" and "its centre is not in a
keep-out zone" into one padded grid of :class:`~tubeclimb.env.reasons.Reason` codes, built
once per plate. The numpy route (:class:`~tubeclimb.env.masks.LandingOracle`) looks the
candidates up in it; the compiled route reads the same grid (``codes``, corner ``lo``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.reasons import Reason
from tubeclimb.protocols import PlateLike

IntArray = NDArray[np.int64]


class PlateCodes:
    """One int8 lookup per candidate for the plate's own tests (exists, plugged, keep-out).

    The plate answers each question with its own vectorised lookup; the mask asks all three for
    ~N candidates every step, so this folds them into one padded grid of reason codes (0 for a
    free hole), built once per plate from its public queries. The padding covers every
    candidate of a foot on the plate, so no bounds check is needed.
    """

    def __init__(self, plate: PlateLike, pad: int) -> None:
        holes = plate.all_holes()
        lo = holes.min(axis=0) - pad
        hi = holes.max(axis=0) + pad
        self.lo = lo
        self.shape = hi - lo + 1
        codes = np.full(tuple(self.shape), Reason.NO_HOLE, dtype=np.int8)
        rel = holes - lo
        code = np.where(
            plate.is_plugged(holes),
            Reason.PLUGGED,
            np.where(plate.in_keepout(holes), Reason.KEEP_OUT, Reason.LANDABLE),
        )
        codes[rel[:, 0], rel[:, 1]] = code
        self.codes = codes

    def lookup(self, ij: IntArray) -> NDArray[np.int8]:
        """Reason codes (...) of lattice points ``ij`` (..., 2) (NO_HOLE far off the plate)."""
        rel = ij - self.lo
        inside = np.all((rel >= 0) & (rel < self.shape), axis=-1)
        if inside.all():
            return self.codes[rel[..., 0], rel[..., 1]]
        out = np.full(ij.shape[:-1], Reason.NO_HOLE, dtype=np.int8)
        out[inside] = self.codes[rel[inside, 0], rel[inside, 1]]
        return out
