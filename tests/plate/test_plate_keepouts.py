"""Keep-out membership and distance on hand-placed points."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.plate import KeepOuts


def zones() -> KeepOuts:
    return KeepOuts.from_shapes(circles=[(0.0, 0.0, 10.0)], rects=[(20.0, -5.0, 30.0, 5.0)])


def test_contains_points_by_hand() -> None:
    pts = np.array(
        [[0.0, 0.0], [10.0, 0.0], [7.0, 7.2], [25.0, 0.0], [30.0, 5.0], [31.0, 0.0], [15.0, 0.0]]
    )
    # centre, circle edge (closed), just outside the circle (r = 10.04), rect inside,
    # rect corner (closed), right of the rect, the gap between
    assert zones().contains(pts).tolist() == [True, True, False, True, True, False, False]


def test_contains_keeps_shape() -> None:
    assert zones().contains(np.zeros((3, 4, 2))).shape == (3, 4)
    assert KeepOuts().contains(np.zeros((5, 2))).tolist() == [False] * 5


def test_distance_by_hand() -> None:
    d = zones().distance(np.array([[0.0, 0.0], [15.0, 0.0], [0.0, 13.0], [33.0, 9.0]]))
    # inside; 5 to circle and to rect; 3 to circle; (3, 4) off the rect corner -> 5
    assert d.tolist() == pytest.approx([0.0, 5.0, 3.0, 5.0])
    assert np.isinf(KeepOuts().distance(np.zeros(2)))


def test_arrays_follow_the_contract() -> None:
    k = zones()
    assert k.circles.shape == (1, 3) and k.rects.shape == (1, 4)
    assert KeepOuts().circles.shape == (0, 3) and KeepOuts().empty
    assert len(k) == 2


@pytest.mark.parametrize(
    "bad", [{"circles": [(0.0, 0.0, -1.0)]}, {"rects": [(5.0, 0.0, 1.0, 3.0)]}]
)
def test_degenerate_zones_rejected(bad: dict) -> None:
    with pytest.raises(ValueError):
        KeepOuts.from_shapes(**bad)
