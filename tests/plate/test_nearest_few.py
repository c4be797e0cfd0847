"""The few-point route of ``Lattice.nearest_ij`` against the array route and brute force."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.plate.lattice import _FEW, Lattice


@pytest.mark.parametrize("kind", ["square", "triangular"])
def test_few_points_match_array_route_and_brute_force(kind: str) -> None:
    lattice = Lattice(kind, 27.43)
    rng = np.random.default_rng(5)
    grid = np.stack(
        np.meshgrid(np.arange(-100, 101), np.arange(-60, 61), indexing="ij"), axis=-1
    ).reshape(-1, 2)
    grid_xy = lattice.to_xy(grid)
    for _ in range(300):
        k = int(rng.integers(1, _FEW + 1))
        pts = rng.uniform(-1200.0, 1200.0, (k, 2))
        few = lattice.nearest_ij(pts)
        assert few.shape == (k, 2) and few.dtype == np.int64
        # the array route: the same points among more than _FEW (padding rows far away)
        padded = np.vstack([pts, np.full((_FEW + 1 - k, 2), 5000.0)])
        np.testing.assert_array_equal(few, lattice.nearest_ij(padded)[:k])
        # brute force over the whole neighbourhood: no lattice point is nearer
        d_all = np.linalg.norm(grid_xy[None] - pts[:, None], axis=-1).min(axis=1)
        d_few = np.linalg.norm(lattice.to_xy(few) - pts, axis=-1)
        np.testing.assert_allclose(d_few, d_all, rtol=0, atol=1e-9)


def test_one_point_and_empty() -> None:
    lattice = Lattice("square", 10.0)
    np.testing.assert_array_equal(lattice.nearest_ij(np.array([[14.0, -6.0]])), [[1, -1]])
    assert lattice.nearest_ij(np.zeros((0, 2))).shape == (0, 2)
    np.testing.assert_array_equal(lattice.nearest_ij(np.array([26.0, 4.0])), [3, 0])
