"""Lattice geometry against hand-computed hole positions and brute-force nearest points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.plate import Lattice

P_SQ = 27.43
P_TRI = 24.89
H = P_TRI * math.sqrt(3) / 2  # triangular row spacing


@pytest.mark.parametrize(
    ("ij", "xy"),
    [
        ((0, 0), (0.0, 0.0)),
        ((1, 0), (P_SQ, 0.0)),
        ((2, 3), (54.86, 82.29)),
        ((-1, 4), (-27.43, 109.72)),
    ],
)
def test_square_positions_by_hand(ij: tuple[int, int], xy: tuple[float, float]) -> None:
    assert Lattice("square", P_SQ).to_xy(ij) == pytest.approx(xy)


@pytest.mark.parametrize(
    ("rowcol", "xy"),
    [
        ((0, 0), (0.0, 0.0)),
        ((0, 3), (3 * P_TRI, 0.0)),
        ((1, 0), (P_TRI / 2, H)),  # odd rows shifted right by half a pitch
        ((2, 0), (0.0, 2 * H)),  # even rows are not
        ((3, 1), (1.5 * P_TRI, 3 * H)),
        ((-1, 0), (P_TRI / 2, -H)),  # the shift also holds below row 0
        ((-2, -1), (-P_TRI, -2 * H)),
    ],
)
def test_triangular_rowcol_positions_by_hand(
    rowcol: tuple[int, int], xy: tuple[float, float]
) -> None:
    lat = Lattice("triangular", P_TRI)
    assert lat.to_xy(lat.rowcol_to_ij(rowcol)) == pytest.approx(xy)


def test_triangular_basis_vectors() -> None:
    lat = Lattice("triangular", P_TRI)
    assert lat.to_xy((1, 0)) == pytest.approx((P_TRI, 0.0))
    assert lat.to_xy((0, 1)) == pytest.approx((P_TRI / 2, H))
    # every nearest neighbour is one pitch away, six of them
    assert len(lat.vectors_within(P_TRI)) == 7


def test_square_rowcol_is_j_i() -> None:
    lat = Lattice("square", P_SQ)
    assert lat.ij_to_rowcol((5, -2)).tolist() == [-2, 5]


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_rowcol_round_trip(kind: str) -> None:
    lat = Lattice(kind, 20.0)  # type: ignore[arg-type]
    rng = np.random.default_rng(0)
    ij = rng.integers(-60, 60, size=(500, 2))
    assert np.array_equal(lat.rowcol_to_ij(lat.ij_to_rowcol(ij)), ij)
    rc = rng.integers(-60, 60, size=(500, 2))
    assert np.array_equal(lat.ij_to_rowcol(lat.rowcol_to_ij(rc)), rc)


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_rows_are_horizontal_lines_with_pitch_spacing(kind: str) -> None:
    lat = Lattice(kind, 20.0)  # type: ignore[arg-type]
    for row in (-3, 0, 1, 4):
        rc = np.array([[row, c] for c in range(-3, 4)])
        xy = lat.to_xy(lat.rowcol_to_ij(rc))
        assert np.allclose(xy[:, 1], xy[0, 1])
        assert np.allclose(np.diff(xy[:, 0]), 20.0)


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_nearest_ij_matches_brute_force(kind: str) -> None:
    lat = Lattice(kind, 24.89)  # type: ignore[arg-type]
    rng = np.random.default_rng(1)
    pts = rng.uniform(-200, 200, size=(2000, 2))
    r = np.arange(-15, 16)
    grid = np.stack(np.meshgrid(r, r, indexing="ij"), -1).reshape(-1, 2)
    d_all = np.linalg.norm(pts[:, None, :] - lat.to_xy(grid)[None], axis=-1)
    best = d_all.min(axis=1)
    got = np.linalg.norm(lat.to_xy(lat.nearest_ij(pts)) - pts, axis=-1)
    assert np.allclose(got, best)
    assert np.all(got <= lat.covering_radius + 1e-9)


def test_nearest_ij_keeps_batch_shape() -> None:
    lat = Lattice("triangular", 10.0)
    assert lat.nearest_ij(np.zeros((3, 4, 2))).shape == (3, 4, 2)
    assert lat.nearest_ij((0.1, -0.2)).tolist() == [0, 0]


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_vectors_within_matches_brute_force(kind: str) -> None:
    lat = Lattice(kind, 24.89)  # type: ignore[arg-type]
    radius = 4 * 24.89 + 3.0
    vecs = lat.vectors_within(radius)
    r = np.arange(-12, 13)
    grid = np.stack(np.meshgrid(r, r, indexing="ij"), -1).reshape(-1, 2)
    expect = {tuple(v) for v in grid if np.linalg.norm(lat.to_xy(v)) <= radius}
    assert {tuple(v) for v in vecs.tolist()} == expect
    norms = np.linalg.norm(lat.to_xy(vecs), axis=-1)
    assert np.all(np.diff(norms) >= -1e-9)  # sorted by length
    assert vecs[0].tolist() == [0, 0]


def test_vectors_within_counts_by_hand() -> None:
    sq = Lattice("square", 1.0)
    # |v| <= 1: origin + 4 ; |v| <= sqrt(2): + 4 diagonals ; |v| <= 2: + 4 at distance 2
    assert [len(sq.vectors_within(r)) for r in (0.5, 1.0, math.sqrt(2), 2.0)] == [1, 5, 9, 13]
    tri = Lattice("triangular", 1.0)
    # hexagonal shells: 6 at 1, 6 at sqrt(3), 6 at 2
    assert [len(tri.vectors_within(r)) for r in (1.0, math.sqrt(3), 2.0)] == [7, 13, 19]


def test_cell_area_and_equality() -> None:
    assert Lattice("square", 3.0).cell_area == pytest.approx(9.0)
    assert Lattice("triangular", 2.0).cell_area == pytest.approx(2 * math.sqrt(3))
    assert Lattice("square", 3.0) == Lattice("square", 3.0)
    assert hash(Lattice("square", 3.0)) == hash(Lattice("square", 3.0))
    assert Lattice("square", 3.0) != Lattice("triangular", 3.0)


@pytest.mark.parametrize(("kind", "pitch"), [("hexagonal", 1.0), ("square", 0.0), ("square", -2.0)])
def test_bad_lattice_rejected(kind: str, pitch: float) -> None:
    with pytest.raises(ValueError):
        Lattice(kind, pitch)  # type: ignore[arg-type]
