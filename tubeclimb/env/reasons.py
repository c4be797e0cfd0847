"""Why a foot-point is not landable: the one definition of the reason codes.

The numpy route (:mod:`tubeclimb.env.masks`) writes these values with :class:`Reason`; the
compiled route (:mod:`tubeclimb.env.compiled`) writes the same values as plain integers taken
from here, since compiled code stores them in int8 arrays.
"""

from __future__ import annotations

from enum import IntEnum


class Reason(IntEnum):
    """Why a foot-point is not landable (first failing test); LANDABLE when it is.

    The values up to NO_BASE_MOTION follow the order of the tests (see
    :mod:`tubeclimb.env.masks`). A test added later gets the next free value wherever it runs,
    so that a code never changes its meaning in stored metrics: SWING_COLLIDES runs right
    after the landing stance (LANDING_INFEASIBLE), before the stable region.
    """

    LANDABLE = 0
    OUT_OF_WORKSPACE = 1
    NO_HOLE = 2
    PLUGGED = 3
    KEEP_OUT = 4
    OCCUPIED = 5
    LANDING_INFEASIBLE = 6
    NO_STABLE_REGION = 7
    NO_BASE_MOTION = 8
    #: the landing stance is fine, but a joint-space sample inside the swing is not
    #: (:mod:`tubeclimb.env.swing`)
    SWING_COLLIDES = 9
