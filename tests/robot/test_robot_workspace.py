"""Workspace (action set) from PyBullet: cache keys, symmetry properties, analytic cross-check."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from robot_testing import lattice, variant

from tubeclimb.robot import LEG_INDEX, leg_ik
from tubeclimb.robot.workspace import (
    compute_or_load_workspace,
    plot_workspace,
    workspace_cache_path,
    workspace_key,
)

SQUARE = lattice("square", 27.43)  # CPR1000
TRIANGULAR = lattice("triangular", 24.89)  # AP1000


@pytest.fixture(scope="module")
def square_ws(robot):
    """The default workspace on the CPR1000 lattice, cached under runs/cache like in use."""
    t0 = time.perf_counter()
    ws = compute_or_load_workspace(robot, SQUARE)
    print(f"\nworkspace square 27.43: N = {ws.n}, {time.perf_counter() - t0:.1f} s (maybe cached)")
    return ws


def test_changed_robot_gives_new_key_and_file(robot, tmp_path: Path) -> None:
    coarse = 12.0  # mm: a coarse raster keeps this cache test cheap
    ws = compute_or_load_workspace(robot, SQUARE, spacing=coarse, cache_dir=tmp_path)
    path = workspace_cache_path(ws.key, tmp_path)
    assert path.is_file()
    t0 = time.perf_counter()
    again = compute_or_load_workspace(robot, SQUARE, spacing=coarse, cache_dir=tmp_path)
    assert time.perf_counter() - t0 < 1.0  # a load, not a recomputation
    np.testing.assert_array_equal(again.offsets, ws.offsets)
    np.testing.assert_array_equal(again.leg_valid, ws.leg_valid)
    longer = variant(**{"legs.lf.link1": 150.0})
    key2 = workspace_key(longer, SQUARE, spacing=coarse)
    assert key2 != ws.key
    assert workspace_key(robot, SQUARE, yaws=(0.0, 0.5), spacing=coarse) != ws.key
    assert workspace_key(robot, TRIANGULAR, spacing=coarse) != ws.key
    ws2 = compute_or_load_workspace(longer, SQUARE, spacing=coarse, cache_dir=tmp_path)
    assert ws2.key == key2 and workspace_cache_path(key2, tmp_path).is_file() and path.is_file()
    # A longer upper link reaches further: lf gets offsets it did not have.
    lf = LEG_INDEX["lf"]
    before = {tuple(v) for v in ws.leg_offsets(lf)}
    after = {tuple(v) for v in ws2.leg_offsets(lf)}
    assert after != before


def test_offsets_witnesses_and_mirror_symmetry(robot, square_ws) -> None:
    ws = square_ws
    assert ws.n > 0 and ws.offsets.dtype == np.int64
    assert not np.any(np.all(ws.offsets == 0, axis=1))  # a swing moves the foot
    assert np.all(ws.leg_valid.any(axis=0))  # union over legs: no unused action
    # Every valid (leg, offset) has a witness foot f: the analytic IK, a method independent of
    # the PyBullet one that produced it, must accept both f and f + v (boundary aside).
    n_ok = n_all = 0
    for leg in range(4):
        f = ws.witness[leg, ws.leg_valid[leg]]
        v = ws.offsets_xy[ws.leg_valid[leg]]
        assert np.all(np.isfinite(f)) and np.all(ws.witness_yaw[leg, ws.leg_valid[leg]] == 0.0)
        ok = leg_ik(robot, leg, f)[1] & leg_ik(robot, leg, f + v)[1]
        n_ok += int(ok.sum())
        n_all += len(ok)
    assert n_ok / n_all >= 0.99
    # lb is lf mirrored in x, rb is rf mirrored: offset (i, j) of one is (-i, j) of the other.
    index = {tuple(v): i for i, v in enumerate(ws.offsets)}
    agree = total = 0
    for leg, mirror_leg in ((0, 3), (3, 0), (1, 2), (2, 1)):
        for v in ws.leg_offsets(leg):
            total += 1
            mir = index.get((-v[0], v[1]))
            agree += mir is not None and ws.leg_valid[mirror_leg, mir]
    assert agree / total >= 0.98


def test_reach_raster_matches_analytic_ik(robot, square_ws) -> None:
    reach = square_ws.reach
    h, w = reach.mask.shape[1:]
    cols, rows = np.meshgrid(np.arange(w), np.arange(h))
    centres = reach.origin + reach.spacing * np.stack([cols, rows], axis=-1)
    for leg in range(4):
        _, ok = leg_ik(robot, leg, centres)
        near = np.linalg.norm(centres - robot.hips[leg], axis=-1) <= robot.max_reach[leg] + 10
        # The reference robot's legs cannot reach its body, so IK alone decides; cells on the
        # boundary may go either way.
        disagree = np.mean(ok[near] != reach.mask[leg][near])
        assert disagree < 0.01, f"leg {leg}: {disagree:.2%} of cells differ"
        assert reach.mask[leg].sum() > 100


def test_triangular_lattice_and_plot(robot, square_ws, tmp_path: Path) -> None:
    tri = compute_or_load_workspace(robot, TRIANGULAR)
    print(f"\nN: square 27.43 mm = {square_ws.n}, triangular 24.89 mm = {tri.n}")
    # A denser lattice (smaller cell area) gives more offsets over the same region.
    assert tri.n > square_ws.n
    out = plot_workspace(square_ws, robot, SQUARE, tmp_path / "ws.png")
    assert out.is_file() and out.stat().st_size > 10_000
