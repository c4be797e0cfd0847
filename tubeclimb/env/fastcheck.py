"""A table-driven front for the analytic stance checker, exact where it answers itself.

The mask needs the stance checker on a few hundred base positions per step; the analytic
checker costs about a millisecond per call however few stances it gets, far too slow for an
environment that must run thousands of steps per second. Most of what it decides is per leg
and depends only on the foot position in the base frame (IK within the joint limits, links
clear of the body), so that part is tabulated once per robot on a raster of ``cell`` mm:

- certain: the check accepts all four corners of the cell, so the whole cell is feasible (up
  to slivers of ~cell^2 / (8 R) mm, R >= 8 mm the smallest curvature radius of a constraint
  boundary, i.e. ~0.01 mm, well below the checker's own safety margin);
- any other cell (some or all corners rejected) counts as infeasible. That is conservative:
  a shell of at most one cell of feasible foot positions next to a boundary is lost, and what
  the table accepts the analytic checker (and PyBullet) accepts too.

Leg-leg collisions depend on two feet at once and are not tabulated. Pairs of legs whose swept
regions (over all tabulated-feasible cells, grown by the link clearance) cannot meet are
skipped; for the others a stance whose two legs' x extents come within the clearance gets the
exact capsule test. Keep-out zones are not translation invariant: the environment calls the
analytic checker directly near them, and for the swing test (:meth:`TableFeasibility.swing`),
which only a zone can fail. Tables are cached under ``runs/cache/`` keyed by the robot
description, the checker margins, the cell size and :data:`TABLE_VERSION`.
"""

from __future__ import annotations

import hashlib
import json
from itertools import combinations
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.atomic import temp_sibling
from tubeclimb.config.base import runs_dir
from tubeclimb.env.swing import SWING_SAMPLES, swing_clear, swing_radius
from tubeclimb.geometry import segment_segment_distance, to_base
from tubeclimb.robot.kinematics import fk_arrays, ik_arrays, leg_ik_solution

FloatArray = NDArray[np.float64]
TABLE_VERSION = "2"


def _table_key(robot: Any, checker: Any, cell: float) -> str:
    text = json.dumps(
        {
            "robot": robot.config_hash,
            "margin_mm": float(checker.margin_mm),
            "margin_rad": float(checker.margin_rad),
            "cell": float(cell),
            "version": TABLE_VERSION,
        },
        sort_keys=True,
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def build_leg_tables(
    robot: Any, checker: Any, cell: float
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.int16]]:
    """Per-leg rasters over the hip's reach box (see the module docstring).

    Returns origins (4, 2) mm, ``certain`` (4, W, W) bool (all four cell corners accepted) and
    ``extent`` (4, W, W) int16: the leg's x extent in the base frame (0.1 mm units) at the cell
    centre, the smallest x of hip, knee and foot for a front leg, the largest for a hind leg.
    """
    reach = float(np.max(robot.link1 + robot.link2)) + 1.0
    n = int(np.ceil(2 * reach / cell))
    origins = np.asarray(robot.hips, dtype=np.float64) - reach
    certain = np.zeros((4, n, n), dtype=bool)
    extent = np.zeros((4, n, n), dtype=np.int16)
    ax = np.arange(n + 1) * cell
    gx, gy = np.meshgrid(ax, ax, indexing="ij")
    corners = np.stack([gx, gy], axis=-1).reshape(-1, 2)
    centres = (corners.reshape(n + 1, n + 1, 2)[:-1, :-1] + 0.5 * cell).reshape(-1, 2)
    feet = np.zeros((4, 2))
    rb = robot
    for leg in range(4):
        pts = origins[leg] + corners
        # The foot sits at the plate origin and the base moves: foot_base = -base at yaw 0.
        ok = checker.legs_ok(-pts, 0.0, feet, legs=(leg,)).reshape(n + 1, n + 1)
        certain[leg] = ok[:-1, :-1] & ok[1:, :-1] & ok[:-1, 1:] & ok[1:, 1:]
        foot = origins[leg] + centres
        sol = leg_ik_solution(rb, leg, foot)
        knee, _ = fk_arrays(rb.hips[leg], rb.link1[leg], rb.link2[leg], np.nan_to_num(sol.q))
        xs = np.stack([np.full(len(foot), rb.hips[leg][0]), knee[:, 0], foot[:, 0]], axis=-1)
        front = rb.hips[leg][0] > 0
        ext = np.floor(xs.min(axis=-1) * 10) if front else np.ceil(xs.max(axis=-1) * 10)
        extent[leg] = np.clip(ext, -32000, 32000).astype(np.int16).reshape(n, n)
    return origins, certain, extent


class TableFeasibility:
    """Drop-in for :class:`tubeclimb.env.masks.StanceFeasibility`, table-driven.

    ``checker`` is a keep-out-free :class:`~tubeclimb.robot.stance.StanceChecker` (it fills the
    tables); ``exact`` the plate's checker with its keep-outs, used for every call whose bases
    come within ``keepout_radius`` mm of a zone of ``keepouts``.
    """

    def __init__(
        self,
        robot: Any,
        checker: Any,
        yaw: float,
        cell: float = 0.5,
        cache_dir: Path | None = None,
        exact: Any = None,
        keepouts: Any = None,
        keepout_radius: float = np.inf,
    ) -> None:
        self.robot = robot
        self.checker = checker
        self.exact = exact if exact is not None else checker
        self.keepouts = keepouts if keepouts is not None and len(keepouts) else None
        self.keepout_radius = float(keepout_radius)
        self.yaw = float(yaw)
        self.cell = float(cell)
        key = _table_key(robot, checker, cell)
        path = (cache_dir or runs_dir() / "cache") / f"stance-table-{key}.npz"
        if path.is_file():
            with np.load(path) as data:
                self.origins = data["origins"]
                self.certain, self.extent = data["certain"], data["extent"]
        else:
            self.origins, self.certain, self.extent = build_leg_tables(robot, checker, cell)
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = temp_sibling(path)
            np.savez_compressed(tmp, origins=self.origins, certain=self.certain, extent=self.extent)
            tmp.replace(path)
        self.size = self.certain.shape[1]
        self.clearance = 2.0 * robot.link_radius + checker.margin_mm
        self.pairs = self._pairs_that_can_meet()
        front = np.asarray(robot.hips)[:, 0] > 0
        #: Pairs split by the base y axis (front leg first): culled by their x extents.
        self.split_pairs = [
            (a, b) if front[a] else (b, a) for a, b in self.pairs if front[a] != front[b]
        ]
        self.other_pairs = [(a, b) for a, b in self.pairs if front[a] == front[b]]
        #: Leg and link (0: hip-knee, 1: knee-foot) indices of every link pair to test.
        combos = [(a, la, b, lb) for a, b in self.pairs for la in (0, 1) for lb in (0, 1)]
        self._link_pairs = tuple(np.array(col, dtype=np.int64) for col in zip(*combos, strict=True))
        # Extent error within a cell (the knee moves < 1.5x the foot), both legs, in 0.1 mm.
        self._split_gap = (self.clearance + 2 * 1.5 * cell) * 10.0
        self.exact_calls = 0

    @property
    def split_gap(self) -> float:
        """Extent difference (0.1 mm) below which a split leg pair gets the exact test: the
        clearance plus the extent error within a cell, both legs."""
        return self._split_gap

    @property
    def link_pairs(self) -> tuple[NDArray[np.int64], ...]:
        """The link pairs of the exact test as four index columns (K,): leg a, link of a
        (0: hip-knee, 1: knee-foot), leg b, link of b."""
        return self._link_pairs

    def _pairs_that_can_meet(self) -> list[tuple[int, int]]:
        """Leg pairs whose swept hip-knee-foot boxes (feasible cells) come within clearance."""
        rb = self.robot
        boxes = []
        for leg in range(4):
            ix, iy = np.nonzero(self.certain[leg])
            foot = self.origins[leg] + (np.stack([ix, iy], axis=-1) + 0.5) * self.cell
            sol = leg_ik_solution(rb, leg, foot)
            knee, _ = fk_arrays(rb.hips[leg], rb.link1[leg], rb.link2[leg], np.nan_to_num(sol.q))
            pts = np.vstack([foot, knee, rb.hips[leg][None]])
            boxes.append((pts.min(axis=0) - self.cell, pts.max(axis=0) + self.cell))
        out = []
        for a, b in combinations(range(4), 2):
            (lo_a, hi_a), (lo_b, hi_b) = boxes[a], boxes[b]
            if np.all(lo_a - self.clearance <= hi_b) and np.all(lo_b - self.clearance <= hi_a):
                out.append((a, b))
        return out

    def feasible(self, base: FloatArray, feet: FloatArray) -> NDArray[np.bool_]:
        """Stance feasibility (M,) for bases (M, 2) and feet (M, 4, 2), plate frame."""
        ko = self.keepouts
        if ko is not None and np.min(ko.distance(base)) <= self.keepout_radius:
            self.exact_calls += 1
            return self.exact.check(base, self.yaw, feet).ok
        foot_b = to_base(feet, base[:, None, :], self.yaw)  # (M, 4, 2)
        idx = np.floor((foot_b - self.origins) / self.cell).astype(np.int64)
        np.clip(idx, 0, self.size - 1, out=idx)
        legs = np.arange(4)
        ok = np.all(self.certain[legs, idx[..., 0], idx[..., 1]], axis=1)
        if not self.pairs:
            return ok
        close = np.zeros_like(ok)
        if self.split_pairs:
            ext = self.extent[legs, idx[..., 0], idx[..., 1]].astype(np.int32)
            for a, b in self.split_pairs:
                close |= ext[:, a] - ext[:, b] < self._split_gap
        if self.other_pairs:
            close[:] = True
        rows = np.flatnonzero(ok & close)
        if len(rows):
            ok[rows] = ~self._collide(foot_b[rows])
        return ok

    def _collide(self, foot_b: FloatArray) -> NDArray[np.bool_]:
        """Exact leg-leg test (R,) for stances whose legs are all within limits.

        The stance checker's capsule rule: two legs collide when some pair of their link centre
        lines comes closer than ``2 * link_radius + margin``
        (:func:`tubeclimb.geometry.segment_segment_distance`); all link pairs of all leg pairs
        are evaluated in one stacked array call.
        """
        rb = self.robot
        sol = ik_arrays(
            rb.hips, rb.link1, rb.link2, rb.knee_sign, rb.hip_limits, rb.knee_limits, foot_b
        )
        knee, _ = fk_arrays(rb.hips, rb.link1, rb.link2, np.nan_to_num(sol.q))
        pts = np.stack([np.broadcast_to(rb.hips, knee.shape), knee, foot_b], axis=2)  # R,4,3,2
        ia, sa, ib, sb = self._link_pairs
        dist = segment_segment_distance(
            pts[:, ia, sa], pts[:, ia, sa + 1], pts[:, ib, sb], pts[:, ib, sb + 1]
        )  # (R, K)
        return np.any(dist < self.clearance, axis=1)

    # The interface of StanceFeasibility ------------------------------------------------
    def landing(self, base: FloatArray, feet: FloatArray) -> NDArray[np.bool_]:
        """Feasibility of S landing stances (feet (S, 4, 2)) at one base position (2,)."""
        return self.feasible(np.broadcast_to(base, (feet.shape[0], 2)), feet)

    def legs_ok(self, points: FloatArray, feet: FloatArray) -> NDArray[np.bool_]:
        """Feasibility (U, M) of U stances (feet (U, 4, 2)) at M base positions each."""
        u, m = points.shape[:2]
        ok = self.feasible(points.reshape(u * m, 2), np.repeat(feet, m, axis=0))
        return ok.reshape(u, m)

    @property
    def swing_radius(self) -> float:
        """Base distance (mm) to every keep-out zone beyond which :meth:`swing` passes all."""
        return swing_radius(self.robot, float(getattr(self.exact, "margin_mm", 0.0)))

    def swing(
        self, base: FloatArray, feet: FloatArray, leg: int, ends: FloatArray
    ) -> NDArray[np.bool_]:
        """(C,) bool: every sample inside the swings of ``leg`` from ``feet[leg]`` (feet (4, 2))
        to ``ends`` (C, 2) passes the plate's checker with its keep-outs
        (:func:`tubeclimb.env.swing.swing_clear`: nothing to do unless a zone is in reach).

        Not table-driven: only a keep-out zone can make a swing fail, and near one the tables
        do not decide anyway."""
        return swing_clear(self.exact, self.robot, base, self.yaw, feet, leg, ends, SWING_SAMPLES)
