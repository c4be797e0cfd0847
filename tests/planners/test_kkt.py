"""Desired base position: textbook KKT cases by hand, and closed form against cvxpy + Clarabel."""

from __future__ import annotations

import numpy as np
import pytest

import tubeclimb.planners.kkt as kkt_module
from tubeclimb.planners.kkt import (
    ACTIVE_SETS,
    CvxpyDesiredBase,
    EmptySupportRectangleError,
    desired_base_position,
    desired_base_position_cvxpy,
    kkt_candidates,
    rotate_from_heading,
    rotate_to_heading,
    support_rectangle,
)

LO = np.array([0.0, 0.0])
HI = np.array([4.0, 2.0])


@pytest.fixture(scope="module")
def solver() -> CvxpyDesiredBase:
    return CvxpyDesiredBase()


def test_destination_inside_gives_itself_and_zero_multipliers(solver: CvxpyDesiredBase) -> None:
    d = np.array([1.0, 1.5])
    for sol in (desired_base_position(d, LO, HI), solver.solve(d, LO, HI)):
        np.testing.assert_allclose(sol.x, d, atol=1e-8)
        np.testing.assert_allclose(sol.multipliers, 0.0, atol=1e-8)
        assert sol.active_names == ()


def test_destination_beyond_one_edge_projects_with_one_multiplier(solver: CvxpyDesiredBase) -> None:
    # d = (6, 1) lies beyond x <= 4 only. Projection: x = (4, 1). Stationarity of
    # 1/2||x - d||^2 on the x axis: (x - d) + mu_xhi = 0  ->  mu_xhi = 6 - 4 = 2 mm.
    # For the unsquared ||x - d||: (x - d)/||x - d|| + mu' = 0 -> mu' = 2 / 2 = 1.
    d = np.array([6.0, 1.0])
    for sol in (desired_base_position(d, LO, HI), solver.solve(d, LO, HI)):
        np.testing.assert_allclose(sol.x, [4.0, 1.0], atol=1e-8)
        np.testing.assert_allclose(sol.multipliers, [0.0, 2.0, 0.0, 0.0], atol=1e-7)
        np.testing.assert_allclose(sol.norm_multipliers(), [0.0, 1.0, 0.0, 0.0], atol=1e-7)
        assert sol.active_names == ("x_hi",)


def test_destination_beyond_a_corner_gives_the_corner_two_active(solver: CvxpyDesiredBase) -> None:
    # d = (-1, 5): x < 0 and y > 2, so the corner (0, 2). Stationarity:
    # x axis: (0 - (-1)) - mu_xlo = 0 -> mu_xlo = 1;  y axis: (2 - 5) + mu_yhi = 0 -> mu_yhi = 3.
    # ||x - d|| = sqrt(1 + 9) = sqrt(10), so the unsquared multipliers are 1/sqrt10, 3/sqrt10.
    d = np.array([-1.0, 5.0])
    for sol in (desired_base_position(d, LO, HI), solver.solve(d, LO, HI)):
        np.testing.assert_allclose(sol.x, [0.0, 2.0], atol=1e-8)
        np.testing.assert_allclose(sol.multipliers, [1.0, 0.0, 0.0, 3.0], atol=1e-7)
        r10 = np.sqrt(10.0)
        np.testing.assert_allclose(sol.norm_multipliers(), [1 / r10, 0, 0, 3 / r10], atol=1e-7)
        assert set(sol.active_names) == {"x_lo", "y_hi"}


def test_edge_case_other_active_sets_fail_kkt() -> None:
    # For d = (6, 1) the interior candidate x = d is outside (primal infeasible) and the
    # x_lo candidate (0, 1) needs mu_xlo = 0 - 6 = -6 < 0 (dual infeasible): only x_hi is KKT.
    x, mult, valid = kkt_candidates(np.array([6.0, 1.0]), LO, HI)
    assert valid.sum() == 1
    assert list(ACTIVE_SETS[np.argmax(valid)]) == [False, True, False, False]
    xlo = int(np.flatnonzero((ACTIVE_SETS == [True, False, False, False]).all(axis=1))[0])
    np.testing.assert_allclose(x[xlo], [0.0, 1.0])
    assert mult[xlo, 0] == pytest.approx(-6.0)


def test_support_rectangle_by_hand_including_rotation() -> None:
    feet = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 80.0]])
    lo, hi = support_rectangle(feet, 0.0, 5.0)
    np.testing.assert_allclose(lo, [5.0, 5.0])
    np.testing.assert_allclose(hi, [95.0, 75.0])
    # yaw 90 deg: heading-frame coordinates are (y, -x): feet (0,0), (0,-100), (80,-50).
    lo, hi = support_rectangle(feet, np.pi / 2, 5.0)
    np.testing.assert_allclose(lo, [5.0, -95.0], atol=1e-9)
    np.testing.assert_allclose(hi, [75.0, -5.0], atol=1e-9)


def test_support_rectangle_emptied_by_margin_says_so() -> None:
    feet = np.array([[0.0, 0.0], [100.0, 0.0], [50.0, 8.0]])
    with pytest.raises(EmptySupportRectangleError, match="empty after 5.0 mm margin"):
        support_rectangle(feet, 0.0, 5.0)
    with pytest.raises(EmptySupportRectangleError):
        desired_base_position(np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 1.0]))


def test_rotation_helpers_are_inverse() -> None:
    rng = np.random.default_rng(0)
    p = rng.normal(size=(10, 2)) * 100
    np.testing.assert_allclose(rotate_from_heading(rotate_to_heading(p, 0.7), 0.7), p)


def test_degenerate_cases_destination_on_edge_and_zero_width() -> None:
    # on the edge: interior and edge sets are both KKT (mu = 0); the smaller working set wins
    on_edge = desired_base_position(np.array([4.0, 1.0]), LO, HI)
    np.testing.assert_array_equal(on_edge.x, [4.0, 1.0])
    assert on_edge.active_names == ()
    # zero-width rectangle (a segment x = 2): beyond it on the right only x_hi is dual feasible
    seg = desired_base_position(np.array([5.0, 1.0]), np.array([2.0, 0.0]), np.array([2.0, 2.0]))
    np.testing.assert_array_equal(seg.x, [2.0, 1.0])
    np.testing.assert_allclose(seg.multipliers, [0.0, 3.0, 0.0, 0.0])


def test_batch_closed_form_matches_single_and_beats_sampled_points() -> None:
    rng = np.random.default_rng(1)
    lo = rng.uniform(-50, 0, size=(200, 2))
    hi = lo + rng.uniform(0, 60, size=(200, 2))
    d = rng.uniform(-120, 120, size=(200, 2))
    d[:20, 0] = hi[:20, 0]  # some destinations exactly on an edge line (ties between sets)
    hi[20:30, 1] = lo[20:30, 1]  # some zero-width rectangles
    batch = desired_base_position(d, lo, hi)
    for i in range(200):  # the single-instance path is a separate (scalar) implementation
        single = desired_base_position(d[i], lo[i], hi[i])
        np.testing.assert_array_equal(single.x, batch.x[i])
        np.testing.assert_array_equal(single.active, batch.active[i])
        np.testing.assert_array_equal(single.multipliers, batch.multipliers[i])
    # optimality, independently: no point sampled in the rectangle is nearer the destination
    u = rng.uniform(size=(200, 500, 2))
    pts = lo[:, None] + u * (hi - lo)[:, None]
    best = np.linalg.norm(batch.x - d, axis=1)
    assert np.all(np.linalg.norm(pts - d[:, None], axis=2).min(axis=1) >= best - 1e-9)


def test_closed_form_agrees_with_cvxpy_on_500_random_cases(solver: CvxpyDesiredBase) -> None:
    rng = np.random.default_rng(2024)
    seen_sizes = set()
    for _ in range(500):
        yaw = rng.uniform(-np.pi, np.pi)
        centre = rng.uniform(-2000, 2000, size=2)  # plate coordinates of a real tube sheet
        feet = centre + rng.uniform(-90, 90, size=(3, 2))
        margin = rng.uniform(0, 10)
        try:
            lo, hi = support_rectangle(feet, yaw, margin)
        except EmptySupportRectangleError:
            continue
        dest = centre + rng.uniform(-250, 250, size=2)
        d_rot = rotate_to_heading(dest, yaw)
        ours = desired_base_position(d_rot, lo, hi)
        ref = solver.solve(d_rot, lo, hi)
        np.testing.assert_allclose(ours.x, ref.x, atol=1e-5)
        np.testing.assert_array_equal(ours.active, ref.active)
        np.testing.assert_allclose(ours.multipliers, ref.multipliers, atol=1e-5)
        # the world-frame point is the same whichever frame the solution was computed in
        x_world = rotate_from_heading(ours.x, yaw)
        assert np.linalg.norm(x_world - dest) == pytest.approx(np.linalg.norm(ours.x - d_rot))
        seen_sizes.add(int(ours.active.sum()))
    assert seen_sizes == {0, 1, 2}  # interior, edge and corner cases all exercised


def test_module_level_cvxpy_helper_reuses_one_problem() -> None:
    a = desired_base_position_cvxpy(np.array([6.0, 1.0]), LO, HI)
    first = kkt_module._DEFAULT_CVXPY
    b = desired_base_position_cvxpy(np.array([-1.0, 5.0]), LO, HI)
    assert first is not None and kkt_module._DEFAULT_CVXPY is first
    np.testing.assert_allclose(a.x, [4.0, 1.0], atol=1e-8)
    np.testing.assert_allclose(b.x, [0.0, 2.0], atol=1e-8)
