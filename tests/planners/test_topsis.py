"""TOPSIS against a hand-computed example, and its defining properties."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.planners.topsis import topsis


def test_textbook_example_by_hand() -> None:
    # Alternatives A1..A3, criteria c1, c2 (benefit), c3 (cost); weights 0.5, 0.3, 0.2.
    #        c1  c2  c3
    #  A1     3   2   6
    #  A2     4   2   3
    #  A3     0   1   2
    # Column norms: sqrt(9+16+0) = 5, sqrt(4+4+1) = 3, sqrt(36+9+4) = 7.
    # Normalised:  c1 = .6, .8, 0   c2 = 2/3, 2/3, 1/3   c3 = 6/7, 3/7, 2/7
    # Weighted:    c1 = .3, .4, 0   c2 = .2, .2, .1      c3 = 6/35, 3/35, 2/35
    # Ideal  v+ = (.4, .2, 2/35) (c3 is a cost: its minimum); anti-ideal v- = (0, .1, 6/35).
    # A1: S+ = sqrt(.1^2 + 0 + (4/35)^2) = sqrt(.0230612) = .151859
    #     S- = sqrt(.3^2 + .1^2 + 0)     = sqrt(.1)       = .316228   C1 = .316228/.468087 = .675575
    # A2: S+ = sqrt(0 + 0 + (1/35)^2)    = 1/35           = .028571
    #     S- = sqrt(.4^2 + .1^2 + (3/35)^2) = sqrt(.1773469) = .421126
    #                                                                 C2 = .421126/.449697 = .936465
    # A3: S+ = sqrt(.4^2 + .1^2 + 0)     = sqrt(.17)      = .412311
    #     S- = sqrt(0 + 0 + (4/35)^2)    = 4/35           = .114286   C3 = .114286/.526597 = .217027
    x = np.array([[3.0, 2.0, 6.0], [4.0, 2.0, 3.0], [0.0, 1.0, 2.0]])
    res = topsis(x, np.array([0.5, 0.3, 0.2]), np.array([True, True, False]))
    np.testing.assert_allclose(res.ideal, [0.4, 0.2, 2 / 35])
    np.testing.assert_allclose(res.anti_ideal, [0.0, 0.1, 6 / 35])
    np.testing.assert_allclose(res.dist_ideal, [0.151859, 1 / 35, 0.412311], atol=1e-6)
    np.testing.assert_allclose(res.dist_anti_ideal, [0.316228, 0.421126, 4 / 35], atol=1e-6)
    np.testing.assert_allclose(res.closeness, [0.675575, 0.936465, 0.217027], atol=1e-6)
    assert list(res.ranking) == [1, 0, 2]


def test_weights_are_normalised() -> None:
    x = np.array([[3.0, 2.0, 6.0], [4.0, 2.0, 3.0], [0.0, 1.0, 2.0]])
    b = np.array([True, True, False])
    a = topsis(x, np.array([0.5, 0.3, 0.2]), b)
    c = topsis(x, np.array([5.0, 3.0, 2.0]), b)
    np.testing.assert_allclose(a.closeness, c.closeness)


def test_dominating_alternative_ranks_first_with_closeness_one() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        x = rng.uniform(1, 10, size=(8, 5))
        benefit = rng.random(5) < 0.5
        best = np.where(benefit, x.max(axis=0) + 1.0, x.min(axis=0) - 0.5)
        k = int(rng.integers(8))
        x[k] = best
        res = topsis(x, rng.uniform(0.1, 1.0, size=5), benefit)
        assert res.ranking[0] == k
        assert res.closeness[k] == pytest.approx(1.0)  # it *is* the ideal


def test_invariant_to_scaling_a_criterion_column() -> None:
    rng = np.random.default_rng(1)
    x = rng.uniform(0.5, 5, size=(6, 4))
    w = np.array([0.4, 0.3, 0.2, 0.1])
    b = np.array([True, False, True, True])
    ref = topsis(x, w, b)
    for j in range(4):
        scaled = x.copy()
        scaled[:, j] *= 25.4  # e.g. inches -> mm
        np.testing.assert_allclose(topsis(scaled, w, b).closeness, ref.closeness)


def test_cost_and_benefit_are_mirror_images_for_one_criterion() -> None:
    # With a single criterion, the largest value is best for a benefit and worst for a cost.
    x = np.array([[1.0], [3.0], [2.0]])
    assert topsis(x, np.ones(1), np.array([True])).ranking[0] == 1
    assert topsis(x, np.ones(1), np.array([False])).ranking[0] == 0


def test_degenerate_inputs() -> None:
    one = topsis(np.array([[1.0, 2.0]]), np.ones(2), np.array([True, False]))
    assert one.closeness[0] == 1.0
    zero_col = topsis(np.array([[0.0, 1.0], [0.0, 2.0]]), np.ones(2), np.array([True, True]))
    assert list(zero_col.ranking) == [1, 0]
    with pytest.raises(ValueError):
        topsis(np.ones((2, 2)), np.array([-1.0, 1.0]), np.array([True, True]))
    with pytest.raises(ValueError):
        topsis(np.array([[np.nan, 1.0]]), np.ones(2), np.array([True, True]))
