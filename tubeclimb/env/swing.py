"""The swing of a foot between its two holes, as the plan validator samples it.

A swing moves one leg with the base still and the three other feet held. The plan validator
(:meth:`tubeclimb.mission.validate.PlanReplay.swing`) checks :data:`SWING_SAMPLES` stances
strictly inside it: the swing leg's joints interpolated linearly, in joint space, from the
analytic IK of its old hole to that of its new hole (both at the base pose of the swing).
The environment's landability rule checks the same samples (:mod:`tubeclimb.env.masks`), so
what the environment lets a leg do, a plan made from it survives; and
:func:`tubeclimb.mission.play.env_settings` writes this same count into the plans it makes, so
the two cannot drift apart.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.geometry import point_rect_distance, to_base, to_world
from tubeclimb.robot.kinematics import fk_arrays, leg_ik_solution

FloatArray = NDArray[np.float64]

#: Joint-space samples checked strictly inside every swing (the plans' ``swing_samples``).
SWING_SAMPLES = 3


def swing_links(
    robot: Any,
    leg: int,
    base: FloatArray,
    yaw: float,
    start: FloatArray,
    ends: FloatArray,
    samples: int = SWING_SAMPLES,
) -> tuple[FloatArray, FloatArray]:
    """Knee and foot (C, ``samples``, 2 each) mm, plate frame, of the swing leg ``leg`` at the
    interior samples of C swings from ``start`` (2,) to each of ``ends`` (C, 2), base at
    ``base`` (2,) yaw ``yaw``.

    Sample s (1 .. ``samples``) has joints ``q0 + (q1 - q0) * s / (samples + 1)``, the
    validator's formula in its operation order; knee and foot are their forward kinematics.
    Both ends must be in reach (the landing stance check comes first); a NaN end gives NaN
    samples.
    """
    rb = robot
    feet_b = to_base(np.vstack([start[None], ends]), base, yaw)
    sol = leg_ik_solution(rb, leg, feet_b)
    q0, q1 = sol.q[0], sol.q[1:]
    steps = np.arange(1, samples + 1, dtype=np.float64)[None, :, None]
    q = q0 + (q1 - q0)[:, None, :] * steps / (samples + 1)
    knee_b, foot_b = fk_arrays(rb.hips[leg], rb.link1[leg], rb.link2[leg], q)
    return to_world(knee_b, base, yaw), to_world(foot_b, base, yaw)


def swing_stances(feet_xy: FloatArray, leg: int, samples_xy: FloatArray) -> FloatArray:
    """Whole stances (C, S, 4, 2) of the swing samples ``samples_xy`` (C, S, 2): the held
    feet ``feet_xy`` (4, 2) with leg ``leg`` at each sample."""
    c, s = samples_xy.shape[:2]
    out = np.broadcast_to(feet_xy, (c, s, 4, 2)).copy()
    out[:, :, leg] = samples_xy
    return out


def swing_reach(robot: Any, leg: int, margin_mm: float = 0.0) -> float:
    """Distance (mm) from the hip of ``leg`` beyond which nothing can touch the leg's links,
    whatever its joints: its full reach plus the link radius and the checker's margin."""
    return float(robot.link1[leg] + robot.link2[leg] + robot.link_radius + margin_mm)


def swing_radius(robot: Any, margin_mm: float = 0.0) -> float:
    """Distance (mm) from the base centre beyond which no keep-out zone can touch any swing
    (every leg's hip distance plus :func:`swing_reach`): the swing rule decides nothing for a
    state farther than this from every zone, which is what keeps the memo and the compiled
    route valid there."""
    hips = np.linalg.norm(np.asarray(robot.hips, dtype=np.float64), axis=1)
    return float(max(hips[k] + swing_reach(robot, k, margin_mm) for k in range(len(hips))))


def keepout_within(checker: Any, point: FloatArray, radius: float) -> bool:
    """Whether a keep-out zone of ``checker`` (its ``circles`` and ``rects``, as
    :class:`~tubeclimb.robot.stance.StanceChecker` keeps them) comes within ``radius`` mm of
    ``point`` (2,). A checker that does not show its zones counts as having one near."""
    circles = getattr(checker, "circles", None)
    rects = getattr(checker, "rects", None)
    if circles is None or rects is None:
        return True
    px, py = float(point[0]), float(point[1])
    for cx, cy, r in np.asarray(circles, dtype=np.float64).reshape(-1, 3).tolist():
        if math.hypot(px - cx, py - cy) - r < radius:
            return True
    for x0, y0, x1, y1 in np.asarray(rects, dtype=np.float64).reshape(-1, 4).tolist():
        if math.hypot(max(x0 - px, px - x1, 0.0), max(y0 - py, py - y1, 0.0)) < radius:
            return True
    return False


def zone_distance(circles: FloatArray, rects: FloatArray, points: FloatArray) -> FloatArray:
    """Distance (...) mm from points (..., 2) to the nearest of the zones (circles (K, 3)
    ``[cx, cy, r]``, rects (R, 4) ``[xmin, ymin, xmax, ymax]``): 0 inside, inf without zones."""
    out = np.full(points.shape[:-1], np.inf)
    if len(circles):
        d = np.linalg.norm(points[..., None, :] - circles[:, :2], axis=-1) - circles[:, 2]
        out = np.minimum(out, np.maximum(d, 0.0).min(axis=-1))
    if len(rects):
        d = point_rect_distance(points[..., None, :], rects[:, :2], rects[:, 2:])
        out = np.minimum(out, d.min(axis=-1))
    return out


def swing_clear(
    checker: Any,
    robot: Any,
    base: FloatArray,
    yaw: float,
    feet_xy: FloatArray,
    leg: int,
    ends: FloatArray,
    samples: int = SWING_SAMPLES,
) -> NDArray[np.bool_]:
    """(C,) bool: every interior sample of the swing of ``leg`` from ``feet_xy[leg]`` to each
    of ``ends`` (C, 2) passes ``checker`` as a whole stance (the held feet ``feet_xy`` (4, 2),
    base ``base`` (2,) at ``yaw``), as the plan validator checks it in PyBullet.

    The landing stance (same base, same held feet) has passed already, so a sample can only
    fail by what the swing leg alone changes: its links against the keep-out zones, the body
    and the other legs. With no zone within the swing leg's reach of its hip
    (:func:`swing_reach`) every swing passes at once, so plates without keep-outs pay one
    distance test per state. Near a zone, only the swings with a link whose midpoint comes
    within half its length plus the clearance of a zone (no point of a link is farther from
    its midpoint) are checked, as whole stances, self-collision included, in one vectorised
    checker call. Far from zones mid-swing self-collision (body, other legs) is not checked:
    geometry does not rule it out, but no swing between two of the environment's landings
    has been seen to have one (``tests/env/test_swing.py`` checks this on random states of
    keep-out-free tasks; a robot for which it fails needs that part checked everywhere).
    """
    c = ends.shape[0]
    ok = np.ones(c, dtype=bool)
    if c == 0 or samples <= 0:
        return ok
    hip = to_world(np.asarray(robot.hips[leg], dtype=np.float64), base, yaw)
    margin = float(getattr(checker, "margin_mm", 0.0))
    if not keepout_within(checker, hip, swing_reach(robot, leg, margin)):
        return ok
    knee, foot = swing_links(robot, leg, base, yaw, feet_xy[leg], ends, samples)
    near = np.ones(c, dtype=bool)
    circles, rects = getattr(checker, "circles", None), getattr(checker, "rects", None)
    if circles is not None and rects is not None:
        # A link comes within ``clear`` of a convex zone only if its midpoint comes within
        # ``clear`` plus half its length: the swings no zone can touch are done.
        clear = float(robot.link_radius) + margin
        l1, l2 = float(robot.link1[leg]), float(robot.link2[leg])
        d1 = zone_distance(circles, rects, 0.5 * (hip + knee))
        d2 = zone_distance(circles, rects, 0.5 * (knee + foot))
        near = np.any((d1 < 0.5 * l1 + clear) | (d2 < 0.5 * l2 + clear), axis=1)
    rows = np.flatnonzero(near)
    if len(rows) == 0:
        return ok
    m = len(rows) * samples
    stances = swing_stances(feet_xy, leg, foot[rows]).reshape(m, 4, 2)
    rep = checker.check(np.broadcast_to(base, (m, 2)), yaw, stances)
    ok[rows] = np.asarray(rep.ok, dtype=bool).reshape(len(rows), samples).all(axis=1)
    return ok
