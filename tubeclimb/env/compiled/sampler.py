"""The compiled route of the episode sampler: start placement and nominal holes by the
compiled twins of :meth:`EpisodeSampler.start_base` and :meth:`EpisodeSampler.free_holes`.

Resets draw dozens of candidate stances; in numpy each costs a few dozen small array calls.
:func:`tubeclimb.env.world.build_world` chooses this class or the reference once per task.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.oracle import CompiledLandingOracle
from tubeclimb.env.episodes import EpisodeSampler

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class CompiledEpisodeSampler(EpisodeSampler):
    """:class:`~tubeclimb.env.episodes.EpisodeSampler` whose placement runs compiled, with the
    arrays and plate codes of the compiled landing ``oracle``."""

    def __init__(self, *args: Any, oracle: CompiledLandingOracle, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._kernel = oracle.kernel
        self._plate_codes = oracle.plate_codes

    def start_base(self, feet_xy: FloatArray, centred: FloatArray, plate: Any) -> FloatArray | None:
        """:meth:`EpisodeSampler.start_base`, compiled (the stance checker near keep-outs)."""
        return self._kernel.start_base(feet_xy, centred, self.threshold, self.feasible)

    def free_holes(self, feet_xy: FloatArray, plate: Any) -> IntArray | None:
        """:meth:`EpisodeSampler.free_holes`, compiled (one lookup in the plate's codes)."""
        return self._kernel.free_holes(feet_xy, self._plate_codes(plate))
