"""Planar geometry against hand-computed values and simple properties."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.geometry import (
    point_segment_distance,
    rot,
    segment_segment_distance,
    to_base,
    to_world,
    triangle_margin,
)


def test_rot_quarter_turn() -> None:
    r = rot(np.pi / 2)
    np.testing.assert_allclose(r @ np.array([1.0, 0.0]), [0.0, 1.0], atol=1e-12)
    assert rot(np.zeros(5)).shape == (5, 2, 2)


def test_to_base_hand_value() -> None:
    # Base at (10, 5) facing +y (yaw 90 deg): the plate point (10, 8) is 3 mm ahead of it.
    np.testing.assert_allclose(to_base([10.0, 8.0], [10.0, 5.0], np.pi / 2), [3.0, 0.0], atol=1e-12)
    # ... and the plate point (7, 5) is 3 mm to its left (+y of the base).
    np.testing.assert_allclose(to_base([7.0, 5.0], [10.0, 5.0], np.pi / 2), [0.0, 3.0], atol=1e-12)


def test_to_world_inverts_to_base() -> None:
    rng = np.random.default_rng(0)
    xy = rng.normal(size=(50, 4, 2)) * 100
    base = rng.normal(size=(50, 2)) * 100
    yaw = rng.uniform(-np.pi, np.pi, size=50)
    back = to_world(to_base(xy, base[:, None], yaw[:, None]), base[:, None], yaw[:, None])
    np.testing.assert_allclose(back, xy, atol=1e-9)


def test_point_segment_distance_cases() -> None:
    a, b = np.array([0.0, 0.0]), np.array([4.0, 0.0])
    assert point_segment_distance([2.0, 3.0], a, b) == pytest.approx(3.0)  # above the middle
    assert point_segment_distance([7.0, 4.0], a, b) == pytest.approx(5.0)  # beyond b: 3-4-5
    assert point_segment_distance([-1.0, 0.0], a, b) == pytest.approx(1.0)  # behind a
    assert point_segment_distance([1.0, 1.0], a, a) == pytest.approx(np.sqrt(2.0))  # degenerate


def test_segment_segment_distance_cases() -> None:
    z = np.zeros(2)
    # Crossing diagonals of a unit square.
    assert segment_segment_distance(z, [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]) == pytest.approx(0.0)
    # Parallel horizontal segments 2 mm apart, overlapping in x.
    assert segment_segment_distance(z, [4.0, 0.0], [1.0, 2.0], [3.0, 2.0]) == pytest.approx(2.0)
    # T-shape not touching: vertical segment ends 1 mm above the horizontal one.
    assert segment_segment_distance(z, [4.0, 0.0], [2.0, 1.0], [2.0, 5.0]) == pytest.approx(1.0)
    # Collinear, disjoint: gap of 3.
    assert segment_segment_distance(z, [1.0, 0.0], [4.0, 0.0], [6.0, 0.0]) == pytest.approx(3.0)
    # Endpoint to endpoint, 3-4-5.
    assert segment_segment_distance(z, [-1.0, 0.0], [3.0, 4.0], [3.0, 9.0]) == pytest.approx(5.0)


def test_segment_segment_distance_vectorised_matches_dense_sampling() -> None:
    rng = np.random.default_rng(1)
    a0, a1, b0, b1 = (rng.uniform(-10, 10, size=(100, 2)) for _ in range(4))
    d = segment_segment_distance(a0, a1, b0, b1)
    t = np.linspace(0.0, 1.0, 201)
    pa = a0[:, None] + t[None, :, None] * (a1 - a0)[:, None]
    pb = b0[:, None] + t[None, :, None] * (b1 - b0)[:, None]
    dense = np.linalg.norm(pa[:, :, None] - pb[:, None, :], axis=-1).min(axis=(1, 2))
    assert np.all(d <= dense + 1e-9)
    np.testing.assert_allclose(d, dense, atol=0.12)  # samples are <= 0.15 mm apart


def test_triangle_margin_hand_values() -> None:
    tri = np.array([[0.0, 0.0], [6.0, 0.0], [0.0, 6.0]])
    # Inside, 1 mm from the bottom edge and 2 mm from the left one: nearest edge is 1 mm away.
    assert triangle_margin([2.0, 1.0], tri) == pytest.approx(1.0)
    # Incentre of the 6-6-6*sqrt(2) right triangle: inradius r = (a + b - c) / 2.
    r = (6 + 6 - 6 * np.sqrt(2)) / 2
    assert triangle_margin([r, r], tri) == pytest.approx(r)
    # Outside below the bottom edge by 2, and beyond the vertex (6, 0) by a 3-4-5 offset.
    assert triangle_margin([3.0, -2.0], tri) == pytest.approx(-2.0)
    assert triangle_margin([9.0, -4.0], tri) == pytest.approx(-5.0)
    # Vertex order does not matter; on the boundary the margin is 0.
    assert triangle_margin([2.0, 1.0], tri[::-1]) == pytest.approx(1.0)
    assert triangle_margin([3.0, 0.0], tri) == pytest.approx(0.0)


def test_triangle_margin_batched_and_degenerate() -> None:
    tris = np.array([[[0.0, 0.0], [6.0, 0.0], [0.0, 6.0]], [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]])
    out = triangle_margin(np.array([[2.0, 1.0], [1.0, 0.0]]), tris)
    assert out.shape == (2,)
    assert out[0] == pytest.approx(1.0)
    assert out[1] == pytest.approx(-np.sqrt(0.5))  # flat triangle: no inside


def test_point_and_segment_rect_distance() -> None:
    from tubeclimb.geometry import point_rect_distance, segment_rect_distance

    lo, hi = np.array([0.0, 0.0]), np.array([4.0, 2.0])
    assert point_rect_distance([2.0, 1.0], lo, hi) == pytest.approx(0.0)
    assert point_rect_distance([7.0, 6.0], lo, hi) == pytest.approx(5.0)  # corner (4,2): 3-4-5
    assert point_rect_distance([2.0, -3.0], lo, hi) == pytest.approx(3.0)
    # Segment passing right through the rectangle, both ends outside.
    assert segment_rect_distance([-1.0, 1.0], [5.0, 1.0], lo, hi) == pytest.approx(0.0)
    # Segment entirely inside.
    assert segment_rect_distance([1.0, 1.0], [2.0, 1.5], lo, hi) == pytest.approx(0.0)
    # Vertical segment 1 mm right of the rectangle.
    assert segment_rect_distance([5.0, -3.0], [5.0, 5.0], lo, hi) == pytest.approx(1.0)
    # Diagonal segment passing the corner (4, 2): line x + y = 8 is 2/sqrt(2) from it.
    assert segment_rect_distance([8.0, 0.0], [0.0, 8.0], lo, hi) == pytest.approx(np.sqrt(2.0))
