"""Lookups and neighbourhood queries of TubePlate against brute force over all holes."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.plate import DiskOutline, KeepOuts, Lattice, PatchOutline, TubePlate


def make(kind: str, disk: bool, keepouts: KeepOuts | None = None) -> TubePlate:
    lat = Lattice(kind, 24.89)  # type: ignore[arg-type]
    outline = (
        DiskOutline(520.0, lane_width=60.0, half="hot")
        if disk
        else PatchOutline(rows=12, columns=10)
    )
    return TubePlate(f"{kind}-{disk}", lat, 15.45, outline, keepouts)


PLATES = [("square", False), ("triangular", False), ("square", True), ("triangular", True)]


def brute_within(plate: TubePlate, xy: np.ndarray, radius: float) -> set[tuple[int, int]]:
    holes = plate.all_holes()
    d = np.linalg.norm(plate.lattice.to_xy(holes) - xy, axis=-1)
    return {tuple(h) for h in holes[d <= radius].tolist()}


@pytest.mark.parametrize(("kind", "disk"), PLATES)
def test_nearest_hole_matches_brute_force(kind: str, disk: bool) -> None:
    plate = make(kind, disk)
    holes_xy = plate.all_holes_xy()
    lo, hi = np.array(plate.bounds[:2]), np.array(plate.bounds[2:])
    rng = np.random.default_rng(3)
    # points on the plate, in the lane, and well outside it
    pts = rng.uniform(lo - 150.0, hi + 150.0, size=(300, 2))
    for xy in pts:
        got = plate.nearest_hole(xy)
        assert got is not None and plate.has_hole(got)
        best = np.linalg.norm(holes_xy - xy, axis=-1).min()
        assert np.linalg.norm(plate.lattice.to_xy(got) - xy) == pytest.approx(best)


@pytest.mark.parametrize(("kind", "disk"), PLATES)
def test_holes_within_matches_brute_force(kind: str, disk: bool) -> None:
    plate = make(kind, disk)
    rng = np.random.default_rng(4)
    lo, hi = np.array(plate.bounds[:2]), np.array(plate.bounds[2:])
    for xy in rng.uniform(lo - 50.0, hi + 50.0, size=(120, 2)):
        radius = float(rng.uniform(0.0, 5 * 24.89))
        got = plate.holes_within(xy, radius)
        assert {tuple(h) for h in got.tolist()} == brute_within(plate, xy, radius)
        assert len({tuple(h) for h in got.tolist()}) == len(got)  # no duplicates
        d = np.linalg.norm(plate.lattice.to_xy(got) - xy, axis=-1)
        assert np.all(np.diff(d) >= -1e-9)  # nearest first


def test_holes_within_far_outside_is_empty_and_nearest_still_found() -> None:
    plate = make("square", False)
    assert len(plate.holes_within((5000.0, 5000.0), 100.0)) == 0
    got = plate.nearest_hole((5000.0, 5000.0))
    assert got is not None
    rc = plate.lattice.ij_to_rowcol(got)
    assert rc.tolist() == [11, 9]  # the top-right corner hole


def test_lookups_are_vectorised_and_false_outside() -> None:
    plate = make("square", False)
    ij = np.array([[[0, 0], [9, 11]], [[10, 0], [-1, 3]]])
    assert plate.has_hole(ij).tolist() == [[True, True], [False, False]]
    assert plate.is_free(ij).tolist() == [[True, True], [False, False]]
    assert plate.has_hole([10**6, -(10**6)]).shape == ()


def test_plugged_and_free() -> None:
    plate = make("triangular", False)
    plugged = plate.with_plugged([[2, 3], [4, 5]])
    assert plugged.is_plugged([[2, 3], [4, 5], [0, 0]]).tolist() == [True, True, False]
    assert plugged.is_free([[2, 3], [0, 0]]).tolist() == [False, True]
    assert plugged.n_plugged == 2 and plugged.n_free == plate.n_holes - 2
    # the original is untouched, the hole grid is shared, a new set replaces the old one
    assert plate.n_plugged == 0 and bool(plate.is_free([2, 3]))
    assert plugged._hole is plate._hole
    again = plugged.with_plugged([[0, 0]])
    assert again.plugged_holes().tolist() == [[0, 0]]
    with pytest.raises(ValueError, match="not a hole"):
        plate.with_plugged([[100, 100]])


def test_free_only_queries_skip_plugged_and_keepout_holes() -> None:
    lat_p = 24.89
    keep = KeepOuts.from_shapes(circles=[(lat_p, 0.0, 1.0)])  # covers hole (1, 0)
    plate = make("square", False, keep).with_plugged([[0, 0]])
    assert not plate.is_free([1, 0]) and plate.has_hole([1, 0])
    assert plate.in_keepout([1, 0])
    assert plate.nearest_hole((0.0, 0.0)).tolist() == [0, 0]
    assert plate.nearest_hole((0.0, 0.0), free_only=True).tolist() == [0, 1]
    near = {tuple(h) for h in plate.holes_within((0.0, 0.0), 1.5 * lat_p, free_only=True).tolist()}
    assert near == {(0, 1), (1, 1)}


def test_foothold_problem_names_the_reason() -> None:
    keep = KeepOuts.from_shapes(rects=[(40.0, -5.0, 60.0, 5.0)])  # covers hole (2, 0)
    plate = make("square", False, keep).with_plugged([[1, 0]])
    assert plate.foothold_problem([0, 0]) is None
    assert "plugged" in plate.foothold_problem([1, 0])  # type: ignore[operator]
    assert "keep-out" in plate.foothold_problem([2, 0])  # type: ignore[operator]
    msg = plate.foothold_problem([-1, 0])
    assert msg is not None and "row 0, column -1" in msg and "not a hole" in msg


def test_all_holes_row_major_and_counts() -> None:
    plate = make("square", False)
    holes = plate.all_holes()
    assert len(holes) == plate.n_holes == 120
    rc = plate.lattice.ij_to_rowcol(holes)
    assert np.array_equal(rc, rc[np.lexsort((rc[:, 1], rc[:, 0]))])
    assert plate.rowcol_ranges() == ((0, 11), (0, 9))


def test_nearest_hole_in_the_divider_lane_is_first_row() -> None:
    plate = make("square", True)
    got = plate.nearest_hole((0.0, 0.0))
    # lane 60 mm: rows y = 0 and 24.89 are tube-free; the nearest hole is (0, 2) at y = 49.78
    assert got.tolist() == [0, 2]  # type: ignore[union-attr]
