"""Hole sets of patches (counted by hand) and SG disk halves (by property and by area)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.plate import DiskOutline, Lattice, PatchOutline, TubePlate

P = 27.43


def plate(kind: str, outline, pitch: float = P) -> TubePlate:  # type: ignore[no-untyped-def]
    return TubePlate("t", Lattice(kind, pitch), 0.6 * pitch, outline)  # type: ignore[arg-type]


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_patch_by_rows_columns_has_rows_times_columns_holes(kind: str) -> None:
    p = plate(kind, PatchOutline(rows=5, columns=7))
    assert p.n_holes == 35
    rc = p.lattice.ij_to_rowcol(p.all_holes())
    assert rc[:, 0].min() == 0 and rc[:, 0].max() == 4
    assert rc[:, 1].min() == 0 and rc[:, 1].max() == 6
    assert p.all_holes_xy()[0] == pytest.approx((0.0, 0.0))


def test_square_patch_by_size_counted_by_hand() -> None:
    # x in [0, 5.5p] -> columns 0..5 (6); y in [0, 3p] -> rows 0..3 (4): 24 holes
    p = plate("square", PatchOutline(width=5.5 * P, height=3 * P))
    assert p.n_holes == 24


def test_triangular_patch_by_size_counted_by_hand() -> None:
    # width 4p, height 2 row spacings: row 0 has x = 0..4p (5 holes), row 1 is shifted by p/2
    # (x = p/2..3.5p, 4 holes), row 2 like row 0 (5): 14 holes.
    h = P * math.sqrt(3) / 2
    p = plate("triangular", PatchOutline(width=4 * P, height=2 * h))
    assert p.n_holes == 14
    rows = p.lattice.ij_to_rowcol(p.all_holes())[:, 0]
    assert np.bincount(rows).tolist() == [5, 4, 5]


def test_patch_bounds_half_a_pitch_beyond_the_holes() -> None:
    p = plate("square", PatchOutline(rows=3, columns=4))
    assert p.bounds == pytest.approx((-P / 2, -P / 2, 3 * P + P / 2, 2 * P + P / 2))


def test_patch_needs_one_form() -> None:
    with pytest.raises(ValueError):
        PatchOutline(rows=3, columns=3, width=10.0, height=10.0)
    with pytest.raises(ValueError):
        PatchOutline(rows=3)


@pytest.mark.parametrize("kind", ["square", "triangular"])
@pytest.mark.parametrize("half", ["hot", "cold", "both"])
def test_disk_holes_satisfy_the_outline_and_nothing_is_missed(kind: str, half: str) -> None:
    radius, lane = 420.0, 60.0
    p = plate(kind, DiskOutline(radius, lane_width=lane, half=half))  # type: ignore[arg-type]
    xy = p.all_holes_xy()
    assert np.all(np.hypot(xy[:, 0], xy[:, 1]) <= radius + 1e-9)
    if half == "hot":
        assert np.all(xy[:, 1] > lane / 2)
    elif half == "cold":
        assert np.all(xy[:, 1] < -lane / 2)
    else:
        assert np.all(np.abs(xy[:, 1]) > lane / 2)
    # independent enumeration over a generous index window
    r = np.arange(-40, 41)
    grid = np.stack(np.meshgrid(r, r, indexing="ij"), -1).reshape(-1, 2)
    g = p.lattice.to_xy(grid)
    sel = np.hypot(g[:, 0], g[:, 1]) <= radius
    sel &= {
        "hot": g[:, 1] > lane / 2,
        "cold": g[:, 1] < -lane / 2,
        "both": np.abs(g[:, 1]) > lane / 2,
    }[half]
    assert p.n_holes == int(sel.sum())
    assert np.all(p.has_hole(grid) == sel)


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_disk_half_count_close_to_area_over_cell(kind: str) -> None:
    radius = 1500.0
    p = plate(kind, DiskOutline(radius, lane_width=0.0, half="hot"))
    expect = math.pi * radius**2 / 2 / p.lattice.cell_area
    assert abs(p.n_holes - expect) / expect < 0.02


def test_hot_and_cold_halves_mirror_and_add_up() -> None:
    kw = {"radius": 600.0, "lane_width": 60.0}
    hot = plate("square", DiskOutline(half="hot", **kw))
    cold = plate("square", DiskOutline(half="cold", **kw))
    both = plate("square", DiskOutline(half="both", **kw))
    assert hot.n_holes == cold.n_holes
    assert hot.n_holes + cold.n_holes == both.n_holes
    mirrored = hot.all_holes() * np.array([1, -1])
    assert np.all(cold.has_hole(mirrored))


def test_disk_bounds_include_rim() -> None:
    p = plate("square", DiskOutline(500.0, lane_width=40.0, half="hot", rim_width=30.0))
    assert p.bounds == pytest.approx((-530.0, 0.0, 530.0, 530.0))


def test_disk_area_formula_matches_count() -> None:
    out = DiskOutline(1500.0, lane_width=200.0, half="both")
    p = plate("triangular", out, pitch=24.89)
    assert abs(p.n_holes - out.area() / p.lattice.cell_area) / p.n_holes < 0.02
