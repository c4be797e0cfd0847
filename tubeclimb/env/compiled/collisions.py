"""The exact leg-leg test: the compiled twin of ``TableFeasibility._collide``.

Two legs collide when some pair of their link centre lines comes closer than the clearance
(``2 * link_radius + margin``). The knees come in closed form (:func:`closed_form_knees_nb`),
and from IK + FK as the reference computes them (:func:`ik_knees_nb`) where the closed form is
ill-conditioned or a distance ties with the clearance, so the verdict is the reference's.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.jit import inline, no_refcount
from tubeclimb.env.compiled.layout import CLEAR, HX, HY, KS, L1, L2, QLO

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@inline
def _segment_distance2(px: float, py: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Squared distance of point p to segment a-b (``geometry.point_segment_distance``, squared)."""
    sx, sy = bx - ax, by - ay
    t = ((px - ax) * sx + (py - ay) * sy) / max(sx * sx + sy * sy, 1e-12)
    t = min(max(t, 0.0), 1.0)
    gx = px - ax - t * sx
    gy = py - ay - t * sy
    return gx * gx + gy * gy


#: Half-width (mm) of the band around the clearance in which a link distance from the
#: closed-form knees is not trusted to fall on the same side as the reference route's: such a
#: stance is decided again with the reference (trigonometric) knees. The two knees agree to
#: ~1e-12 mm where the closed form applies (:data:`_MIN_H2`), so the band is generous.
_TIE = 1e-6
#: Smallest (h / link 1)^2 of a closed-form knee: below it the leg is nearly stretched (or
#: folded), the knee's offset from the hip-foot line is ill-conditioned, and the
#: trigonometric route is taken, as the reference does.
_MIN_H2 = 1e-4


@no_refcount
def collide_nb(legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray) -> bool:
    """The exact leg-leg test of ``TableFeasibility._collide`` for the feet in ``work``.

    Knees in closed form (:func:`closed_form_knees_nb`), capsule centre-line distances; a stance
    with a distance within :data:`_TIE` of the clearance, or a leg the closed form does not
    serve, is decided with the reference knees (:func:`ik_knees_nb`), so the verdict is the
    reference's. A separate, not inlined function: with this code inlined, the table lookups
    before it ran six times slower.
    """
    if not closed_form_knees_nb(legs, work):
        ik_knees_nb(legs, work)
        return links_collide_nb(legs, consts, links, work)
    tie = links_tie_nb(legs, consts, links, work)
    if tie == 0:
        return False
    if tie == 1:
        return True
    ik_knees_nb(legs, work)
    return links_collide_nb(legs, consts, links, work)


@inline
def closed_form_knees_nb(legs: FloatArray, work: FloatArray) -> bool:
    """Knees into ``work[:, 4:6]`` by intersecting the two link circles, no trigonometry.

    With d the hip-foot distance and u its direction, the knee is hip + a u - k h perp(u),
    a = (L1^2 - L2^2 + d^2) / (2 d), h = sqrt(L1^2 - a^2), perp the +90 degree rotation and k
    the knee sign (the IK's branch: q2 = k |q2| puts the knee on the clockwise side of the
    hip-foot line for k > 0). False when some leg is unreachable or ill-conditioned
    (:data:`_MIN_H2`): the caller then takes the trigonometric route.
    """
    for leg in range(4):
        l1, l2 = legs[leg, L1], legs[leg, L2]
        dx, dy = work[leg, 0] - legs[leg, HX], work[leg, 1] - legs[leg, HY]
        r2 = dx * dx + dy * dy
        if r2 <= 0.0:
            return False
        d = math.sqrt(r2)
        a = (l1 * l1 - l2 * l2 + r2) / (2.0 * d)
        h2 = l1 * l1 - a * a
        if not h2 >= _MIN_H2 * l1 * l1:
            return False
        h = math.sqrt(h2) * legs[leg, KS]
        ux, uy = dx / d, dy / d
        work[leg, 4] = legs[leg, HX] + a * ux + h * uy
        work[leg, 5] = legs[leg, HY] + a * uy - h * ux
    return True


@no_refcount
def ik_knees_nb(legs: FloatArray, work: FloatArray) -> None:
    """Knees into ``work[:, 4:6]`` as the reference computes them: IK (no margins), then FK."""
    for leg in range(4):
        l1, l2 = legs[leg, L1], legs[leg, L2]
        dx, dy = work[leg, 0] - legs[leg, HX], work[leg, 1] - legs[leg, HY]
        r2 = dx * dx + dy * dy
        cq = (r2 - l1**2 - l2**2) / (2.0 * l1 * l2)
        q2 = legs[leg, KS] * math.acos(min(max(cq, -1.0), 1.0))
        q1 = math.atan2(dy, dx) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        q1 = legs[leg, QLO] + (q1 - legs[leg, QLO]) % (2.0 * np.pi)  # ``wrap_into``
        r = math.sqrt(r2)
        if not (r <= l1 + l2 and r >= abs(l1 - l2)):
            q1 = 0.0  # unreachable: numpy's nan_to_num of the NaN angle
        work[leg, 4] = legs[leg, HX] + l1 * math.cos(q1)
        work[leg, 5] = legs[leg, HY] + l1 * math.sin(q1)


@inline
def link_distance_nb(legs: FloatArray, work: FloatArray, links: IntArray, k: int) -> float:
    """Centre-line distance of link pair ``k`` (0 when the segments cross)."""
    a, la, b, lb = links[k, 0], links[k, 1], links[k, 2], links[k, 3]
    # link 0 runs hip -> knee, link 1 knee -> foot
    p0x, p0y = _joint(legs, work, a, la)
    p1x, p1y = _joint(legs, work, a, la + 1)
    q0x, q0y = _joint(legs, work, b, lb)
    q1x, q1y = _joint(legs, work, b, lb + 1)
    d2 = min(
        min(
            _segment_distance2(p0x, p0y, q0x, q0y, q1x, q1y),
            _segment_distance2(p1x, p1y, q0x, q0y, q1x, q1y),
        ),
        min(
            _segment_distance2(q0x, q0y, p0x, p0y, p1x, p1y),
            _segment_distance2(q1x, q1y, p0x, p0y, p1x, p1y),
        ),
    )
    dist = math.sqrt(d2)
    dpx, dpy, dqx, dqy = p1x - p0x, p1y - p0y, q1x - q0x, q1y - q0y
    c1 = dpx * (q0y - p0y) - dpy * (q0x - p0x)
    c2 = dpx * (q1y - p0y) - dpy * (q1x - p0x)
    c3 = dqx * (p0y - q0y) - dqy * (p0x - q0x)
    c4 = dqx * (p1y - q0y) - dqy * (p1x - q0x)
    if c1 * c2 < 0.0 and c3 * c4 < 0.0:
        dist = 0.0
    return dist


@no_refcount
def links_collide_nb(
    legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray
) -> bool:
    """Some link pair closer than the clearance, with the knees in ``work``."""
    for k in range(links.shape[0]):  # noqa: SIM110 (a loop compiles; a generator would not)
        if link_distance_nb(legs, work, links, k) < consts[CLEAR]:
            return True
    return False


@no_refcount
def links_tie_nb(legs: FloatArray, consts: FloatArray, links: IntArray, work: FloatArray) -> int:
    """1 if some link pair is clearly closer than the clearance, 0 if none comes within
    :data:`_TIE` of it, -1 otherwise (undecided: a tie)."""
    clear = consts[CLEAR]
    tie = False
    for k in range(links.shape[0]):
        dist = link_distance_nb(legs, work, links, k)
        if dist < clear - _TIE:
            return 1
        if dist < clear + _TIE:
            tie = True
    return -1 if tie else 0


@inline
def _joint(legs: FloatArray, work: FloatArray, leg: int, point: int) -> tuple[float, float]:
    """Hip (0), knee (1) or foot (2) of a leg in the base frame, from ``work``."""
    if point == 0:
        return legs[leg, HX], legs[leg, HY]
    if point == 1:
        return work[leg, 4], work[leg, 5]
    return work[leg, 0], work[leg, 1]
