"""Base turning planner: decision matrix, admissibility, and the choices TOPSIS should make."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.planners.turning import (
    CRITERIA,
    BaseTurningPlanner,
    TurningCriteria,
    TurningWeights,
    heading_of,
    lattice_directions,
    wrap_angle,
    yaw_grid,
)


def flat(yaws: np.ndarray) -> TurningCriteria:
    """Every orientation equally stable, mobile and far from joint limits."""
    n = len(yaws)
    return TurningCriteria(np.full(n, 20.0), np.full(n, 30.0), np.full(n, 0.4))


def test_decision_matrix_columns_by_hand() -> None:
    yaws = np.deg2rad([0.0, 90.0, 350.0, 180.0])
    crit = TurningCriteria(
        np.array([1.0, 2, 3, 4]), np.array([5.0, 6, 7, 8]), np.array([0.1, 0.2, 0.3, 0.4])
    )
    m = BaseTurningPlanner.decision_matrix(yaws, np.deg2rad(10.0), 0.0, crit)
    assert m.shape == (4, len(CRITERIA))
    # alignment 1 - |yaw - 0| / 180 deg: 1, 1/2, 1 - 10/180, 0
    np.testing.assert_allclose(m[:, 0], [1.0, 0.5, 1 - 10 / 180, 0.0], atol=1e-12)
    # rotation from 10 deg, wrapped: 10, 80, 20 (not 340), 170 deg
    np.testing.assert_allclose(np.rad2deg(m[:, 1]), [10.0, 80.0, 20.0, 170.0], atol=1e-9)
    np.testing.assert_array_equal(
        m[:, 2:],
        np.stack([crit.stability_margin, crit.feasible_footholds, crit.joint_limit_margin], axis=1),
    )


@pytest.mark.parametrize("turn_deg", [15.0, 30.0, 60.0, 90.0, 135.0, -120.0, 180.0])
def test_with_equal_robot_criteria_the_aligned_yaw_wins(turn_deg: float) -> None:
    # the default weights must not stop a free turn half-way (rotation is only a tie-breaker)
    planner = BaseTurningPlanner()
    heading = np.deg2rad(turn_deg)
    plan = planner.plan(current_yaw=0.0, heading=heading, evaluate=flat)
    assert plan.ok
    assert abs(wrap_angle(plan.yaw - heading)) < 1e-9
    if abs(turn_deg) < 180:
        assert f"turn {turn_deg:+.1f} deg" in plan.reason


def test_rotation_only_weights_keep_the_current_yaw_even_off_grid() -> None:
    w = TurningWeights(alignment=0.0, rotation=1.0, stability=0.0, footholds=0.0, joint_margin=0.0)
    plan = BaseTurningPlanner(weights=w).plan(0.1234, np.deg2rad(90.0), flat)
    assert plan.yaws[0] == pytest.approx(0.1234)  # the current yaw was added as a candidate
    assert plan.yaw == pytest.approx(0.1234)


def test_infeasible_orientations_are_excluded_not_scored() -> None:
    heading = np.deg2rad(90.0)

    def evaluate(yaws: np.ndarray) -> TurningCriteria:
        crit = flat(yaws)
        feasible = np.abs(wrap_angle(yaws - heading)) > np.deg2rad(20)  # near-aligned: no
        return TurningCriteria(
            crit.stability_margin, crit.feasible_footholds, crit.joint_limit_margin, feasible
        )

    plan = BaseTurningPlanner().plan(0.0, heading, evaluate)
    assert plan.ok
    assert np.rad2deg(abs(wrap_angle(plan.yaw - heading))) > 20
    assert np.isnan(plan.closeness[~plan.admissible]).all()
    assert set(plan.ranking) == set(np.flatnonzero(plan.admissible))

    # no feasible foothold at all also makes an orientation inadmissible
    def no_steps(yaws: np.ndarray) -> TurningCriteria:
        c = flat(yaws)
        return TurningCriteria(c.stability_margin, np.zeros(len(yaws)), c.joint_limit_margin)

    stuck = BaseTurningPlanner().plan(0.0, heading, no_steps)
    assert not stuck.ok and stuck.yaw == 0.0
    assert stuck.reason == "no feasible orientation among 24 candidate yaws"


def test_stability_can_outweigh_alignment() -> None:
    # Two candidates: aligned but barely stable vs 15 deg off and far more stable, mobile.
    yaws = np.deg2rad([0.0, 15.0])

    def evaluate(y: np.ndarray) -> TurningCriteria:
        return TurningCriteria(np.array([1.0, 25.0]), np.array([5.0, 40.0]), np.array([0.05, 0.5]))

    plan = BaseTurningPlanner(candidate_yaws=yaws).plan(0.0, 0.0, evaluate)
    assert plan.yaw == pytest.approx(yaws[1])
    # ... but not when alignment is all that counts
    only_align = TurningWeights(1.0, 0.0, 0.0, 0.0, 0.0)
    plan = BaseTurningPlanner(candidate_yaws=yaws, weights=only_align).plan(0.0, 0.0, evaluate)
    assert plan.yaw == pytest.approx(0.0)


def test_lattice_directions_and_grid() -> None:
    p = 27.43
    sq = lattice_directions(np.array([p, 0.0]), np.array([0.0, p]))
    np.testing.assert_allclose(np.rad2deg(sq), [0, 90, 180, 270], atol=1e-9)
    q = 24.89
    tri = lattice_directions(np.array([q, 0.0]), np.array([q / 2, q * np.sqrt(3) / 2]))
    np.testing.assert_allclose(np.rad2deg(tri), [0, 60, 120, 180, 240, 300], atol=1e-9)
    assert len(yaw_grid()) == 24
    with pytest.raises(ValueError):
        yaw_grid(0.7)
    assert heading_of(np.zeros(2), np.array([0.0, 5.0])) == pytest.approx(np.pi / 2)


def test_bad_weights_rejected() -> None:
    with pytest.raises(ValueError):
        BaseTurningPlanner(weights=TurningWeights(alignment=-1.0))
    with pytest.raises(ValueError, match="stability"):
        BaseTurningPlanner().plan(
            0.0, 0.0, lambda y: TurningCriteria(np.ones(3), np.ones(len(y)), np.ones(len(y)))
        )
