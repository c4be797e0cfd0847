"""Base motion planner: local search, trajectories, failure reasons, and plan_batch == plan.

Feasibility oracles are hand-made (disks, walls, support-triangle margins), so these tests need
neither the robot nor the plate model. Expected targets are recomputed here from the rule
(grid around the desired point, rings then distance to the destination, whole straight
trajectory feasible) with an independent implementation.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from tubeclimb.planners.base_motion import (
    BaseMotionPlanner,
    BasePlanStatus,
    straight_trajectory,
)
from tubeclimb.planners.kkt import rotate_from_heading, rotate_to_heading

# Support feet spanning x in [-45, 15], y in [-40, 40] (yaw 0): with a 5 mm margin the
# rectangle is [-40, 10] x [-35, 35], so a destination far along +x gives desired (10, 0).
FEET = np.array([[-45.0, -40.0], [15.0, 0.0], [-45.0, 40.0]])
DEST = np.array([200.0, 0.0])


class Counting:
    """Wraps an oracle and counts its calls and the points it was asked about."""

    def __init__(self, fn: Callable[[np.ndarray], np.ndarray]) -> None:
        self.fn = fn
        self.calls = 0
        self.points = 0

    def __call__(self, pts: np.ndarray) -> np.ndarray:
        self.calls += 1
        self.points += len(pts)
        return self.fn(pts)


def disk(centre: np.ndarray, radius: float) -> Callable[[np.ndarray], np.ndarray]:
    return lambda p: np.linalg.norm(p - centre, axis=-1) <= radius


def my_trajectory(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    n = max(1, int(np.ceil(np.linalg.norm(b - a) / step - 1e-12)))
    return np.linspace(a, b, n + 1)


def my_candidates(
    desired: np.ndarray,
    dest: np.ndarray,
    yaw: float,
    lo: np.ndarray,
    hi: np.ndarray,
    radius: float,
    step: float,
) -> np.ndarray:
    """World-frame search candidates in the documented order (independent re-implementation)."""
    out = []
    d_rot = rotate_to_heading(desired, yaw)
    n = int(radius // step)
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            if (i * i + j * j) * step * step > radius * radius + 1e-9:
                continue
            q = d_rot + step * np.array([i, j])
            if np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9):
                w = rotate_from_heading(q, yaw)
                out.append((i * i + j * j, float(np.linalg.norm(w - dest)), w))
    out.sort(key=lambda t: (t[0], t[1]))
    return np.array([w for _, _, w in out])


def test_straight_trajectory_spacing_and_endpoints() -> None:
    start = np.array([1.0, 2.0])
    ends = np.array([[11.0, 2.0], [1.0, 2.0], [4.0, 6.0]])
    samples, counts = straight_trajectory(start, ends, 2.5)
    assert list(counts) == [5, 2, 3]  # 10 mm -> 4 steps; 0 mm -> 1 step; 5 mm -> 2 steps
    for row, k, end in zip(samples, counts, ends, strict=True):
        np.testing.assert_array_equal(row[0], start)
        np.testing.assert_array_equal(row[k - 1], end)
        np.testing.assert_array_equal(row[k:], np.broadcast_to(end, row[k:].shape))
        assert np.all(np.linalg.norm(np.diff(row[:k], axis=0), axis=1) <= 2.5 + 1e-12)


def test_desired_feasible_costs_one_oracle_call() -> None:
    planner = BaseMotionPlanner(margin=5.0, trajectory_step=2.5)
    oracle = Counting(lambda p: np.ones(len(p), dtype=bool))
    plan = planner.plan(np.zeros(2), 0.0, FEET, DEST, oracle)
    assert plan.ok and plan.status == BasePlanStatus.OK
    np.testing.assert_allclose(plan.desired, [10.0, 0.0])
    np.testing.assert_array_equal(plan.target, plan.desired)
    assert oracle.calls == 1
    np.testing.assert_array_equal(plan.trajectory[0], [0.0, 0.0])
    np.testing.assert_array_equal(plan.trajectory[-1], plan.target)
    assert len(plan.trajectory) == 5  # 10 mm in steps of at most 2.5 mm
    assert plan.reason == "desired base position feasible"


def test_search_finds_the_first_candidate_with_a_feasible_path_rotated() -> None:
    # Heading frame: rectangle [-40, 10] x [-35, 35], current base (0, 30), destination
    # beyond the x_hi edge at y = 30 -> desired (10, 30). A forbidden disk of 6 mm around
    # (12, 33) covers the desired point, so the search must move away from it.
    yaw = 0.6
    rot = rotate_from_heading
    planner = BaseMotionPlanner(
        margin=5.0, search_radius=15.0, search_step=2.5, trajectory_step=2.5
    )
    current, dest = rot(np.array([0.0, 30.0]), yaw), rot(np.array([200.0, 30.0]), yaw)
    hole = rot(np.array([12.0, 33.0]), yaw)
    oracle = lambda p: np.linalg.norm(p - hole, axis=-1) > 6.0  # noqa: E731
    plan = planner.plan(current, yaw, rot(FEET, yaw), dest, oracle)
    desired = rot(np.array([10.0, 30.0]), yaw)
    np.testing.assert_allclose(plan.desired, desired, atol=1e-9)
    cands = my_candidates(
        desired, dest, yaw, np.array([-40.0, -35.0]), np.array([10.0, 35.0]), 15.0, 2.5
    )
    expected = next(c for c in cands if oracle(my_trajectory(current, c, 2.5)).all())
    assert plan.ok, plan.reason
    np.testing.assert_allclose(plan.target, expected, atol=1e-9)
    offset = np.linalg.norm(expected - desired)
    assert plan.reason == f"desired base position infeasible; target {offset:.1f} mm from it"


def test_ring_ties_go_to_the_candidate_nearest_the_destination() -> None:
    # destination beyond the corner (10, 35): desired = corner. Ring-1 candidates inside the
    # rectangle: (7.5, 35) at sqrt(12.5^2 + 3^2) = 12.85 mm from d = (20, 38), and (10, 32.5)
    # at sqrt(10^2 + 5.5^2) = 11.41 mm: the second wins.
    yaw = -1.1
    rot = rotate_from_heading
    corner = rot(np.array([10.0, 35.0]), yaw)
    planner = BaseMotionPlanner(margin=5.0, search_radius=5.0, search_step=2.5)
    oracle = lambda p: np.linalg.norm(p - corner, axis=-1) > 0.1  # noqa: E731
    plan = planner.plan(
        rot(np.array([0.0, 30.0]), yaw),
        yaw,
        rot(FEET, yaw),
        rot(np.array([20.0, 38.0]), yaw),
        oracle,
    )
    assert plan.ok
    np.testing.assert_allclose(plan.target, rot(np.array([10.0, 32.5]), yaw), atol=1e-9)


def test_no_feasible_position_reason_counts_candidates() -> None:
    planner = BaseMotionPlanner(margin=5.0, search_radius=15.0, search_step=2.5)
    start = np.array([-20.0, 0.0])  # farther than the 15 mm search from the desired (10, 0)
    oracle = Counting(disk(start, 1.0))  # feasible only around the current base
    plan = planner.plan(start, 0.0, FEET, DEST, oracle)
    assert not plan.ok and plan.status == BasePlanStatus.NO_FEASIBLE_POSITION
    # grid points (10 + 2.5 i, 2.5 j) with i^2 + j^2 <= 36 and i <= 0 (x <= hi_x = 10), by
    # column i = 0, -1, ..., -6: |j| <= 6, 5, 5, 5, 4, 3, 0 -> 13 + 11 + 11 + 11 + 9 + 7 + 1.
    n_expected = len(
        my_candidates(
            np.array([10.0, 0.0]),
            DEST,
            0.0,
            np.array([-40.0, -35.0]),
            np.array([10.0, 35.0]),
            15.0,
            2.5,
        )
    )
    assert n_expected == 13 + 11 + 11 + 11 + 9 + 7 + 1
    assert plan.reason == (
        f"no feasible base position within 15.0 mm of the desired point "
        f"({n_expected} candidates checked)"
    )
    assert oracle.calls == 2
    assert np.isnan(plan.target).all() and plan.trajectory.shape == (0, 2)


def test_start_infeasible_is_reported() -> None:
    planner = BaseMotionPlanner()
    plan = planner.plan(np.zeros(2), 0.0, FEET, DEST, disk(np.array([10.0, 0.0]), 3.0))
    assert plan.status == BasePlanStatus.START_INFEASIBLE
    assert plan.reason == "current base position is not feasible for this stance"


def test_empty_rectangle_is_reported() -> None:
    feet = np.array([[0.0, 0.0], [100.0, 2.0], [50.0, 8.0]])
    plan = BaseMotionPlanner(margin=5.0).plan(np.zeros(2), 0.0, feet, DEST, disk(np.zeros(2), 1))
    assert plan.status == BasePlanStatus.EMPTY_RECTANGLE
    assert plan.reason.startswith("support rectangle empty after 5.0 mm margin")
    assert "100.0 x 8.0 mm" in plan.reason
    assert np.isnan(plan.desired).all()


def test_wall_blocks_every_trajectory() -> None:
    # samples at x = 0, 1, ..., 10 (step 1 mm); the wall 3.5 < x < 4.5 catches sample 4.
    planner = BaseMotionPlanner(margin=5.0, search_radius=3.0, search_step=1.0, trajectory_step=1.0)
    wall = lambda p: ~((p[..., 0] > 3.5) & (p[..., 0] < 4.5))  # noqa: E731
    plan = planner.plan(np.zeros(2), 0.0, FEET, DEST, wall)
    assert plan.status == BasePlanStatus.TRAJECTORY_BLOCKED
    # candidates: (10 + i, j) with i <= 0, i^2 + j^2 <= 9: columns i = 0..-3 hold 7, 5, 5, 1
    assert plan.reason == (
        "trajectory blocked for all 18 feasible base positions within 3.0 mm "
        "(nearest: at sample 4 of 10, 4.0 mm from the current base)"
    )


def test_blocked_straight_path_falls_back_to_next_candidate() -> None:
    planner = BaseMotionPlanner(
        margin=5.0, search_radius=15.0, search_step=2.5, trajectory_step=1.0
    )
    rock = np.array([5.0, 0.5])
    oracle = lambda p: np.linalg.norm(p - rock, axis=-1) > 2.0  # noqa: E731
    plan = planner.plan(np.zeros(2), 0.0, FEET, DEST, oracle)
    cands = my_candidates(
        np.array([10.0, 0.0]),
        DEST,
        0.0,
        np.array([-40.0, -35.0]),
        np.array([10.0, 35.0]),
        15.0,
        2.5,
    )
    expected = next(c for c in cands if oracle(my_trajectory(np.zeros(2), c, 1.0)).all())
    assert plan.ok
    np.testing.assert_allclose(plan.target, expected, atol=1e-9)
    assert not np.allclose(expected, plan.desired)
    assert oracle(plan.trajectory).all()


def test_invalid_parameters_are_rejected() -> None:
    with pytest.raises(ValueError, match="search_step"):
        BaseMotionPlanner(search_step=0.0)
    with pytest.raises(ValueError, match="margin"):
        BaseMotionPlanner(margin=-1.0)


# ----------------------------------------------------------------------------- batch


def triangle_margin(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Signed distance (>0 inside) of points p (M, 2) to the edges of triangle tri (3, 2)."""
    area2 = (tri[1, 0] - tri[0, 0]) * (tri[2, 1] - tri[0, 1]) - (tri[1, 1] - tri[0, 1]) * (
        tri[2, 0] - tri[0, 0]
    )
    sign = 1.0 if area2 > 0 else -1.0
    out = np.full(len(p), np.inf)
    for k in range(3):
        a, b = tri[k], tri[(k + 1) % 3]
        e = b - a
        cross = e[0] * (p[:, 1] - a[1]) - e[1] * (p[:, 0] - a[0])
        out = np.minimum(out, sign * cross / np.linalg.norm(e))
    return out


def random_case(rng: np.random.Generator, n_c: int) -> dict:
    yaw = rng.uniform(-np.pi, np.pi)
    base = rng.uniform(-500, 500, size=2)
    nominal = np.array([[60.0, 50.0], [60.0, -50.0], [-60.0, -50.0], [-60.0, 50.0]])
    feet4 = base + rotate_from_heading(nominal + rng.normal(0, 8, size=(4, 2)), yaw)
    swing = int(rng.integers(4))
    support = np.stack([feet4[(swing + k) % 4] for k in (1, 2, 3)])  # (3, 2) old support
    stances = np.repeat(support[None], n_c, axis=0)
    # each candidate moves the first support foot to a random hole nearby
    stances[:, 0] += rng.uniform(-40, 40, size=(n_c, 2))
    collapse = rng.random(n_c) < 0.08  # a few near-collinear triples -> empty rectangle
    stances[collapse, 1:] = stances[collapse, :1] + rng.uniform(-4, 4, size=(collapse.sum(), 2, 2))
    direction = rng.uniform(-np.pi, np.pi)
    dest = base + rng.uniform(50, 200) * np.array([np.cos(direction), np.sin(direction)])
    thresholds = rng.uniform(-5, 15, size=n_c)
    rock = base + rng.uniform(-40, 40, size=2)
    rock_r = rng.uniform(0, 12)
    return dict(
        yaw=yaw,
        base=base,
        stances=stances,
        dest=dest,
        thresholds=thresholds,
        rock=rock,
        rock_r=rock_r,
    )


def stance_oracle(case: dict, c: int) -> Callable[[np.ndarray], np.ndarray]:
    tri, th = case["stances"][c], case["thresholds"][c]
    return lambda p: (
        (triangle_margin(p, tri) >= th)
        & (np.linalg.norm(p - case["rock"], axis=-1) >= case["rock_r"])
    )


def test_plan_batch_equals_plan_on_random_cases() -> None:
    rng = np.random.default_rng(7)
    planner = BaseMotionPlanner(
        margin=5.0, search_radius=15.0, search_step=2.5, trajectory_step=2.5
    )
    statuses = []
    for _ in range(30):
        case = random_case(rng, 16)
        oracles = [stance_oracle(case, c) for c in range(16)]
        asked = []

        def feasible_batch(pts: np.ndarray, idx: np.ndarray, oracles=oracles, asked=asked):
            asked.append(idx.copy())
            return np.stack([oracles[c](row) for c, row in zip(idx, pts, strict=True)])

        batch = planner.plan_batch(
            case["base"], case["yaw"], case["stances"], case["dest"], feasible_batch
        )
        assert batch.oracle_calls == len(asked)
        for c in range(16):
            single = planner.plan(
                case["base"], case["yaw"], case["stances"][c], case["dest"], oracles[c]
            )
            got = batch.plan(c)
            assert got.status == single.status
            assert got.reason == single.reason
            assert got.ok == single.ok
            np.testing.assert_array_equal(got.desired, single.desired)
            np.testing.assert_array_equal(got.target, single.target)
            np.testing.assert_array_equal(got.trajectory, single.trajectory)
            if got.ok:
                assert oracles[c](got.trajectory).all()
                assert np.all(np.linalg.norm(np.diff(got.trajectory, axis=0), axis=1) <= 2.5 + 1e-9)
            statuses.append(single.status)
    assert set(statuses) == set(BasePlanStatus)  # every outcome exercised


def test_plan_batch_common_case_is_one_call_with_every_stance() -> None:
    rng = np.random.default_rng(3)
    stances = FEET[None] + rng.uniform(-3, 3, size=(60, 3, 2))
    seen = []

    def everywhere(pts: np.ndarray, idx: np.ndarray) -> np.ndarray:
        seen.append(idx)
        return np.ones(pts.shape[:2], dtype=bool)

    batch = BaseMotionPlanner().plan_batch(np.zeros(2), 0.0, stances, DEST, everywhere)
    assert batch.oracle_calls == 1 and batch.ok.all()
    np.testing.assert_array_equal(seen[0], np.arange(60))
    np.testing.assert_array_equal(batch.target, batch.desired)


def test_planners_do_not_depend_on_robot_or_plate() -> None:
    # feasibility and criteria come in as callbacks; importing the planners loads neither
    import subprocess
    import sys

    code = (
        "import sys, tubeclimb.planners; "
        "print(any(m.startswith(('tubeclimb.robot', 'tubeclimb.plate', 'cvxpy')) "
        "for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _brute_force_target(current, yaw, desired, lo, hi, radius, step, traj_ok, end_ok):
    """The documented rule with grid tie-break and an end-point test, by plain loops."""
    d_rot = rotate_to_heading(desired, yaw)
    n = int(radius // step)
    grid = [
        (i * i + j * j, k, np.array([i, j]) * step)
        for k, (i, j) in enumerate((i, j) for i in range(-n, n + 1) for j in range(-n, n + 1))
        if (i * i + j * j) * step * step <= radius * radius + 1e-9
    ]
    grid.sort(key=lambda t: (t[0], t[1]))  # ring, then grid order
    if end_ok(desired) and traj_ok(my_trajectory(current, desired, step)).all():
        return desired
    for _, _, off in grid:
        q = d_rot + off
        if not (np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)):
            continue
        w = rotate_from_heading(q, yaw)
        if end_ok(w) and traj_ok(my_trajectory(current, w, step)).all():
            return w
    return None


def test_plan_batch_per_stance_desired_endpoint_test_and_grid_ties() -> None:
    # Each stance has its own desired point and its own end-point region (a disk that the
    # trajectory samples need not stay in); a wall blocks some paths. Expected targets come
    # from the brute-force rule above.
    rng = np.random.default_rng(11)
    yaw = 0.3
    planner = BaseMotionPlanner(
        margin=5.0, search_radius=10.0, search_step=2.5, trajectory_step=2.5, tie_break="grid"
    )
    current = rotate_from_heading(np.array([-5.0, 0.0]), yaw)
    lo, hi = np.array([-40.0, -35.0]), np.array([10.0, 35.0])
    n_c = 24
    stances = np.repeat(rotate_from_heading(FEET, yaw)[None], n_c, axis=0)
    desired = rotate_from_heading(
        np.column_stack([rng.uniform(-20, 10, n_c), rng.uniform(-20, 20, n_c)]), yaw
    )
    centres = desired + rng.uniform(-6, 6, (n_c, 2))
    radii = rng.uniform(2.0, 8.0, n_c)
    centres[:3] += 30.0  # end-point regions beyond the search radius: no motion
    wall = rotate_to_heading  # samples must keep heading-frame x below 8 mm (a wall)

    def traj_ok(p: np.ndarray) -> np.ndarray:
        return wall(p, yaw)[..., 0] < 8.0

    def feasible_batch(p: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return traj_ok(p)

    def endpoint_batch(p: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return np.linalg.norm(p - centres[idx, None], axis=-1) <= radii[idx, None]

    batch = planner.plan_batch(
        current,
        yaw,
        stances,
        desired,
        feasible_batch,
        desired=desired,
        endpoint_batch=endpoint_batch,
    )
    outcomes = set()
    for c in range(n_c):
        expected = _brute_force_target(
            current,
            yaw,
            desired[c],
            lo,
            hi,
            10.0,
            2.5,
            traj_ok,
            lambda w, c=c: np.linalg.norm(w - centres[c]) <= radii[c],
        )
        np.testing.assert_array_equal(batch.desired[c], desired[c])
        assert batch.ok[c] == (expected is not None), c
        if expected is not None:
            np.testing.assert_allclose(batch.target[c], expected, atol=1e-9)
            outcomes.add("at desired" if np.allclose(expected, desired[c]) else "searched")
        else:
            outcomes.add("failed")
    assert outcomes == {"at desired", "searched", "failed"}


def test_plan_batch_per_stance_destinations_match_single_plans() -> None:
    rng = np.random.default_rng(5)
    planner = BaseMotionPlanner(
        margin=5.0, search_radius=15.0, search_step=2.5, trajectory_step=2.5
    )
    stances = FEET[None] + rng.uniform(-3, 3, size=(12, 3, 2))
    dests = rng.uniform(-200, 200, size=(12, 2))
    rock = disk(np.array([6.0, 0.0]), 5.0)

    def feasible_batch(p: np.ndarray, idx: np.ndarray) -> np.ndarray:
        return ~rock(p)

    batch = planner.plan_batch(np.zeros(2), 0.0, stances, dests, feasible_batch)
    for c in range(12):
        single = planner.plan(np.zeros(2), 0.0, stances[c], dests[c], lambda p: ~rock(p))
        assert batch.plan(c).reason == single.reason
        np.testing.assert_array_equal(batch.target[c], single.target)
        np.testing.assert_array_equal(batch.desired[c], single.desired)
