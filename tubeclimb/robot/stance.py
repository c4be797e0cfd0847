"""Analytic stance feasibility: the hot path of the gait environment and the base planner.

A stance is a base pose (position in the plate frame, yaw) plus four footholds in the plate
frame. It is feasible when every leg has its (unique) IK solution inside the joint limits and
no link capsule touches another leg, the base body or a keep-out zone. The environment asks
this for ~10^3 candidate base positions per step, so everything is numpy over the candidate
axis: closed-form IK (:mod:`tubeclimb.robot.kinematics`) and 2D capsule distances
(:mod:`tubeclimb.geometry`). The model is planar on purpose: all links lie in one plane at the
same height, so two capsules collide exactly when their centre lines come closer than the sum
of their radii, and a vertical keep-out body collides when its footprint does.

``margin_mm`` and ``margin_rad`` shrink every acceptance region a little (reach, joint ranges,
clearances), so that whatever this checker accepts the iterative PyBullet check
(:mod:`tubeclimb.robot.pybullet_check`) accepts as well.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from itertools import combinations
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tubeclimb.geometry import (
    point_rect_distance,
    point_segment_distance,
    segment_rect_distance,
    segment_segment_distance,
    to_base,
    to_world,
)
from tubeclimb.robot.kinematics import fk_arrays, ik_arrays
from tubeclimb.robot.model import Robot


class Failure(IntEnum):
    """Why a leg is not feasible; per leg the first applicable in this order is reported.

    IK failures (UNREACHABLE, JOINT_LIMIT) come first because without joint angles there are
    no links to collide; among collisions KEEP_OUT, then BODY_COLLISION, then LEG_COLLISION.
    """

    OK = 0
    UNREACHABLE = 1
    JOINT_LIMIT = 2
    LEG_COLLISION = 3
    BODY_COLLISION = 4
    KEEP_OUT = 5


@dataclass(frozen=True)
class StanceReport:
    """Result of :meth:`StanceChecker.check` for M stances."""

    ok: np.ndarray  #: (M,) bool, all four legs OK
    codes: np.ndarray  #: (M, 4) int8 :class:`Failure` per leg
    q: np.ndarray  #: (M, 4, 2) joint angles, rad; NaN where unreachable

    def first_failure(self) -> tuple[np.ndarray, np.ndarray]:
        """Per stance, the leg index (-1 if feasible) and code that a sequential check reports.

        An IK failure of any leg wins over collisions (the PyBullet checker solves IK for all
        legs before testing collisions); otherwise the first leg with a collision code.
        """
        codes = self.codes
        ik_fail = (codes == Failure.UNREACHABLE) | (codes == Failure.JOINT_LIMIT)
        any_ik = ik_fail.any(axis=1)
        first_ik = np.argmax(ik_fail, axis=1)
        first_any = np.argmax(codes != Failure.OK, axis=1)
        leg = np.where(any_ik, first_ik, first_any)
        leg = np.where(self.ok, -1, leg)
        code = np.where(self.ok, Failure.OK, codes[np.arange(len(codes)), leg])
        return leg, code.astype(np.int8)


def keepout_arrays(keepouts: Any) -> tuple[np.ndarray, np.ndarray]:
    """(C,3) circles and (R,4) rects from a duck-typed keep-out object (or None)."""
    if keepouts is None:
        return np.zeros((0, 3)), np.zeros((0, 4))
    circles = np.asarray(getattr(keepouts, "circles", np.zeros((0, 3))), dtype=np.float64)
    rects = np.asarray(getattr(keepouts, "rects", np.zeros((0, 4))), dtype=np.float64)
    return circles.reshape(-1, 3), rects.reshape(-1, 4)


#: Leg index pairs (first, second) for 1..4 legs, for the one-pass pair test.
_PAIRS = {
    n: (
        np.array([a for a, _ in combinations(range(n), 2)], dtype=np.int64),
        np.array([b for _, b in combinations(range(n), 2)], dtype=np.int64),
    )
    for n in range(1, 5)
}
#: The four (link of leg a, link of leg b) segment pairs: segment s runs from point s to s + 1.
_SEG_A0 = np.array([0, 0, 1, 1])
_SEG_B0 = np.array([0, 1, 0, 1])


def _near_rect(a: np.ndarray, b: np.ndarray, half: np.ndarray, clear: float) -> np.ndarray:
    """Segments a-b (..., 2) closer than ``clear`` to the centred rectangle [-half, half].

    Exact distances are computed only where the segment's bounding box overlaps the inflated
    rectangle, which in practice is a small share of the candidates.
    """
    lo = np.minimum(a, b) <= half + clear
    hi = np.maximum(a, b) >= -half - clear
    near = lo[..., 0] & lo[..., 1] & hi[..., 0] & hi[..., 1]
    out = np.zeros(near.shape, dtype=bool)
    if near.any():
        d = segment_rect_distance(a[near], b[near], -half, half)
        out[near] = d < clear
    return out


class StanceChecker:
    """Vectorised analytic stance checker (mm, rad).

    The default margins (0.1 mm, 0.2 mrad = 0.03 mm at a 140 mm link) cover PyBullet's
    numerical slack (IK residual < 1e-3 mm, forward-check tolerance 0.05 mm, box/cylinder
    distance errors ~0.01 mm) while rejecting only a thin shell of truly feasible stances.
    ``keepouts`` is any object with ``.circles`` (C,3) ``[cx, cy, r]`` and ``.rects`` (R,4)
    ``[xmin, ymin, xmax, ymax]`` in the plate frame, mm (e.g. ``tubeclimb.plate.KeepOuts``).
    """

    def __init__(
        self,
        robot: Robot,
        keepouts: Any = None,
        margin_mm: float = 0.1,
        margin_rad: float = 0.0002,
    ) -> None:
        self.robot = robot
        self.margin_mm = float(margin_mm)
        self.margin_rad = float(margin_rad)
        self.circles, self.rects = keepout_arrays(keepouts)
        # A hip mounted on the body: its first link touches the body there by construction,
        # so that one pair is not a collision (the same rule as in the PyBullet check).
        self.hip_on_body = robot.hip_on_body
        # Radius around the base centre that contains every link, for keep-out culling.
        self._leg_extent = float(
            np.max(np.linalg.norm(robot.hips, axis=1) + robot.max_reach) + robot.link_radius
        )

    # ----------------------------------------------------------------- public API
    def check(self, base_xy: ArrayLike, yaw: ArrayLike, feet_world: ArrayLike) -> StanceReport:
        """Check M stances: base (M,2) or (2,), yaw (M,) or scalar, feet (M,4,2) or (4,2)."""
        base = np.atleast_2d(np.asarray(base_xy, dtype=np.float64))
        m = base.shape[0]
        feet = np.asarray(feet_world, dtype=np.float64)
        feet = np.broadcast_to(feet, (m, 4, 2)) if feet.ndim == 2 else feet
        codes, q = self._evaluate(base, self._yaw(yaw, m), feet, (0, 1, 2, 3))
        return StanceReport(ok=np.all(codes == Failure.OK, axis=1), codes=codes, q=q)

    def legs_ok(
        self,
        base_xy: ArrayLike,
        yaw: ArrayLike,
        feet_world: ArrayLike,
        legs: Sequence[int] = (0, 1, 2, 3),
    ) -> np.ndarray:
        """(M,) bool: the listed legs are all OK at base positions (M,2) with fixed feet (4,2).

        Only the listed legs are tested (IK, body, keep-outs, and collisions among them); the
        base planner uses this to test the support legs alone, or all four.
        """
        base = np.atleast_2d(np.asarray(base_xy, dtype=np.float64))
        m = base.shape[0]
        legs = tuple(int(k) for k in legs)
        feet = np.asarray(feet_world, dtype=np.float64)
        feet = feet[:, legs] if feet.ndim == 3 else feet[list(legs)]
        feet = np.broadcast_to(feet, (m, len(legs), 2)) if feet.ndim == 2 else feet
        codes, _ = self._evaluate(base, self._yaw(yaw, m), feet, legs)
        return np.all(codes == Failure.OK, axis=1)

    # ----------------------------------------------------------------- internals
    @staticmethod
    def _yaw(yaw: ArrayLike, m: int) -> np.ndarray:
        y = np.asarray(yaw, dtype=np.float64)
        return np.broadcast_to(y, (m,)) if y.ndim == 0 or y.shape == (1,) else y.reshape(m)

    def _evaluate(
        self, base: np.ndarray, yaw: np.ndarray, feet: np.ndarray, legs: tuple[int, ...]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Codes (M,L) and joint angles (M,L,2) for legs ``legs`` with feet (M,L,2) (world)."""
        rb = self.robot
        idx = np.asarray(legs)
        mm, rad = self.margin_mm, self.margin_rad
        rr = rb.link_radius
        feet_b = to_base(feet, base[:, None, :], yaw[:, None])
        hips = rb.hips[idx]
        sol = ik_arrays(
            hips,
            rb.link1[idx],
            rb.link2[idx],
            rb.knee_sign[idx],
            rb.hip_limits[idx],
            rb.knee_limits[idx],
            feet_b,
            mm,
            rad,
        )
        q = sol.q
        within = sol.within
        knee_b, _ = fk_arrays(hips, rb.link1[idx], rb.link2[idx], np.nan_to_num(q))
        m, n_legs = within.shape

        # Body: both links against the base rectangle (base frame), except a link 1 whose hip
        # is mounted on the body.
        hips_b = np.broadcast_to(hips, knee_b.shape)
        body = _near_rect(knee_b, feet_b, rb.base_half_size, rr + mm)
        body |= _near_rect(hips_b, knee_b, rb.base_half_size, rr + mm) & ~self.hip_on_body[idx]

        # Keep-outs (plate frame), culled to those near any candidate base.
        keep = self._keepout_hits(base, yaw, hips, knee_b, feet_b, feet)

        # Leg-leg: capsules of different legs, only where both legs have valid IK. Pairs whose
        # bounding boxes (inflated by the clearance) are apart are skipped, all in one pass.
        leg_hit = np.zeros((m, n_legs), dtype=bool)
        pts = np.stack([hips_b, knee_b, feet_b], axis=2)  # (M, L, 3, 2)
        box_lo, box_hi = pts.min(axis=2), pts.max(axis=2)
        reach = 2.0 * rr + mm
        pa, pb = _PAIRS[n_legs]
        gap_ab = box_lo[:, pa] - reach <= box_hi[:, pb]
        gap_ba = box_lo[:, pb] - reach <= box_hi[:, pa]
        near = (
            within[:, pa]
            & within[:, pb]
            & gap_ab[..., 0]
            & gap_ab[..., 1]
            & gap_ba[..., 0]
            & gap_ba[..., 1]
        )
        rows, pair = np.nonzero(near)
        if rows.size:
            sa = pts[rows, pa[pair]]  # (K, 3, 2): hip, knee, foot of the first leg
            sb = pts[rows, pb[pair]]
            d = segment_segment_distance(
                sa[:, _SEG_A0], sa[:, _SEG_A0 + 1], sb[:, _SEG_B0], sb[:, _SEG_B0 + 1]
            ).min(axis=1)
            hit = d < reach
            leg_hit[rows[hit], pa[pair[hit]]] = True
            leg_hit[rows[hit], pb[pair[hit]]] = True

        codes = np.zeros((m, n_legs), dtype=np.int8)
        codes[leg_hit] = Failure.LEG_COLLISION
        codes[body] = Failure.BODY_COLLISION
        codes[keep] = Failure.KEEP_OUT
        codes[~within] = Failure.JOINT_LIMIT
        codes[~sol.reachable] = Failure.UNREACHABLE
        return codes, q

    def _keepout_hits(
        self,
        base: np.ndarray,
        yaw: np.ndarray,
        hips: np.ndarray,
        knee_b: np.ndarray,
        feet_b: np.ndarray,
        feet_w: np.ndarray,
    ) -> np.ndarray:
        """(M,L) bool: a link capsule of the leg intersects a keep-out zone."""
        m, n_legs = knee_b.shape[:2]
        hit = np.zeros((m, n_legs), dtype=bool)
        if len(self.circles) == 0 and len(self.rects) == 0:
            return hit
        clear = self.robot.link_radius + self.margin_mm
        centre = base.mean(axis=0)
        radius = float(np.max(np.linalg.norm(base - centre, axis=1))) + self._leg_extent + clear
        circles = self.circles[
            np.linalg.norm(self.circles[:, :2] - centre, axis=1) - self.circles[:, 2] < radius
        ]
        rect_gap = point_rect_distance(centre, self.rects[:, :2], self.rects[:, 2:])
        rects = self.rects[rect_gap < radius]
        if len(circles) == 0 and len(rects) == 0:
            return hit
        hip_w = to_world(hips, base[:, None, :], yaw[:, None])
        knee_w = to_world(knee_b, base[:, None, :], yaw[:, None])
        for a, b in ((hip_w, knee_w), (knee_w, feet_w)):
            a4, b4 = a[:, :, None, :], b[:, :, None, :]
            if len(circles):
                d = point_segment_distance(circles[:, :2], a4, b4) - circles[:, 2]
                hit |= np.any(d < clear, axis=-1)
            if len(rects):
                d = segment_rect_distance(a4, b4, rects[:, :2], rects[:, 2:])
                hit |= np.any(d < clear, axis=-1)
        return hit
