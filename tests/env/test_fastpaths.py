"""The environment's compiled per-step paths against the plain functions that define them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.compiled.sampler import CompiledEpisodeSampler
from tubeclimb.env.compiled.step import (
    D_MAX,
    DISTANCE,
    L_CB,
    L_CL,
    MARGIN,
    N_NUMBERS,
    PROGRESS,
    STRIDE,
    build_observation_nb,
    split_trajectory,
    step_geometry_nb,
)
from tubeclimb.env.episodes import EpisodeSampler
from tubeclimb.env.metrics import EpisodeMetrics
from tubeclimb.env.observation import FEET_SLICE, GOAL_SLICE
from tubeclimb.env.reference import (
    build_observation,
    centroid_distances,
    max_progress,
    motion_direction,
)
from tubeclimb.geometry import point_segment_distance, to_base, triangle_margin
from tubeclimb.planners.base_motion import straight_trajectory
from tubeclimb.plate.lattice import Lattice


def _random_move(rng: np.random.Generator) -> dict:
    """A move with random geometry, including the degenerate cases the formulas guard."""
    base = rng.normal(0, 50, 2)
    goal = base + rng.normal(0, 200, 2)
    start = base + rng.normal(0, 30, 2)
    case = rng.integers(5)
    if case == 0:
        goal = base.copy()  # on the goal: the fallback direction
    elif case == 1:
        start = goal.copy()  # zero-length start-goal line
    lattice = Lattice("triangular" if rng.random() < 0.5 else "square", 25.0)
    feet = base + rng.normal(0, 120, (4, 2))
    swing = int(rng.integers(4))
    old = feet[swing].copy()
    new_ij = lattice.nearest_ij(old + rng.normal(0, 40, 2))
    feet[swing] = lattice.to_xy(new_ij)
    target = base.copy() if case == 2 else base + rng.normal(0, 25, 2)  # no motion at all
    offsets = rng.normal(0, 60, (int(rng.integers(1, 40)), 2))
    if case == 3:
        offsets = -np.abs(offsets) * np.sign(goal - base + 1e-3)  # nothing moves forward
    fallback = np.array([math.cos(0.3), math.sin(0.3)])
    return dict(
        base=base,
        goal=goal,
        start=start,
        feet=feet,
        swing=swing,
        old=old,
        new_ij=new_ij,
        basis=np.column_stack([lattice.a1, lattice.a2]),
        target=target,
        offsets=offsets,
        fallback=fallback,
        step=float(rng.uniform(0.5, 12.0)),
    )


def test_step_geometry_equals_reference_functions() -> None:
    rng = np.random.default_rng(0)
    out = np.empty(N_NUMBERS)
    for _ in range(400):
        m = _random_move(rng)
        nxt = (m["swing"] + 1) % 4
        before = m["feet"].copy()
        before[m["swing"]] = m["old"]
        feet = before.copy()
        traj, dev = split_trajectory(
            step_geometry_nb(
                m["base"],
                m["goal"],
                m["fallback"],
                m["start"],
                feet,
                m["swing"],
                m["new_ij"],
                m["basis"],
                m["target"],
                m["offsets"],
                m["step"],
                out,
            )
        )
        np.testing.assert_array_equal(feet, m["feet"])
        u = motion_direction(m["base"], m["goal"], m["fallback"])
        move = m["feet"][m["swing"]] - m["old"]
        assert out[PROGRESS] == pytest.approx(float(move @ u), abs=1e-9)
        every = np.ones(len(m["offsets"]), dtype=bool)
        assert out[D_MAX] == pytest.approx(max_progress(m["offsets"], every, u), rel=1e-12)
        support = m["feet"][[leg for leg in range(4) if leg != nxt]]
        assert out[MARGIN] == pytest.approx(float(triangle_margin(m["target"], support)), abs=1e-9)
        l_cb, l_cl = centroid_distances(support, m["target"], m["start"], m["goal"])
        assert out[L_CB] == pytest.approx(l_cb, abs=1e-9)
        assert out[L_CL] == pytest.approx(l_cl, abs=1e-9)
        assert out[DISTANCE] == pytest.approx(float(np.hypot(*(m["goal"] - m["target"]))), abs=1e-9)
        assert out[STRIDE] == pytest.approx(float(np.hypot(*move)), abs=1e-9)
        samples, counts = straight_trajectory(m["base"], m["target"][None], m["step"])
        np.testing.assert_array_equal(traj, samples[0, : counts[0]])
        want = point_segment_distance(traj[1:], m["start"], m["goal"])
        np.testing.assert_allclose(dev, want, rtol=0, atol=1e-9)


def test_build_observation_nb_equals_build_observation() -> None:
    rng = np.random.default_rng(1)
    for _ in range(200):
        base, goal = rng.normal(0, 100, 2), rng.normal(0, 3000, 2)  # far goals get clipped
        feet = base + rng.normal(0, 60, (4, 2))
        yaw, pitch, bound = float(rng.uniform(-np.pi, np.pi)), 27.43, 40.0
        swing = int(rng.integers(4))
        mask = rng.random(23) < 0.5
        want = build_observation(base, yaw, goal, feet, swing, mask, pitch, bound)
        got = np.full(want.shape, np.nan, dtype=np.float32)
        build_observation_nb(
            got, base, math.cos(yaw), math.sin(yaw), goal, feet, swing, mask, pitch, bound
        )
        np.testing.assert_array_equal(got, want)


def test_observation_equals_to_base_route() -> None:
    rng = np.random.default_rng(1)
    for _ in range(50):
        base, goal = rng.normal(0, 100, 2), rng.normal(0, 3000, 2)
        feet = base + rng.normal(0, 60, (4, 2))
        yaw, pitch, bound = float(rng.uniform(-np.pi, np.pi)), 27.43, 40.0
        mask = rng.random(17) < 0.5
        obs = build_observation(base, yaw, goal, feet, 2, mask, pitch, bound)
        rel = np.clip(to_base(np.vstack([goal, feet]), base, yaw) / pitch, -bound, bound)
        np.testing.assert_allclose(obs[GOAL_SLICE], rel[0], rtol=1e-6)
        np.testing.assert_allclose(obs[FEET_SLICE], rel[1:].ravel(), rtol=1e-6)
        assert obs.dtype == np.float32 and obs[12:16].tolist() == [0, 0, 1, 0]
        np.testing.assert_array_equal(obs[16:], mask)


def test_episode_deviations_equal_point_segment_distance() -> None:
    rng = np.random.default_rng(2)
    start, goal = np.array([10.0, -5.0]), np.array([250.0, 80.0])
    m = EpisodeMetrics(start, goal, 10.0)
    traj = rng.normal(100, 150, (9, 2))  # beyond both ends too: the segment, not the line
    m.record_step(27.0, 12.0, traj, -0.1)
    want = point_segment_distance(traj[1:], start, goal)
    assert m.deviations[1:] == pytest.approx(want.tolist(), abs=1e-12)


def test_max_progress_by_hand() -> None:
    """``d_max`` on offsets whose projections are easy to see: the best forward offset; the
    longest valid offset when none moves forward; 1 mm without any valid offset."""
    offsets = np.array([[30.0, 40.0], [-10.0, 0.0], [0.0, -20.0], [100.0, 100.0]])
    u = np.array([0.6, 0.8])  # projections 50, -6, -16, 140
    assert max_progress(offsets, np.array([True, True, True, False]), u) == pytest.approx(50.0)
    assert max_progress(offsets, np.array([False, True, True, False]), u) == pytest.approx(20.0)
    assert max_progress(offsets, np.zeros(4, dtype=bool), u) == 1.0


@pytest.mark.parametrize("plugged", [False, True])
def test_compiled_nominal_holes_equal_numpy_route(plugged: bool) -> None:
    """Start and goal stances: the compiled hole choice against ``nearest_ij`` + ``is_free``,
    on and off the plate and across plugged holes."""
    env = TubeClimbEnv("square_patch_plugged" if plugged else "triangular_patch")
    sampler = env.world.sampler
    assert isinstance(sampler, CompiledEpisodeSampler)  # the compiled route is in use
    plate = env.world.plate_for(5) if plugged else env.world.plate
    x0, y0, x1, y1 = plate.bounds
    rng = np.random.default_rng(4)
    found = 0
    for _ in range(1500):
        feet = sampler._nominal_world + rng.uniform([x0 - 90, y0 - 90], [x1 + 90, y1 + 90])
        got = sampler.free_holes(feet, plate)
        want = EpisodeSampler.free_holes(sampler, feet, plate)  # the reference
        assert (got is None) == (want is None)
        if want is not None:
            np.testing.assert_array_equal(got, want)
            found += 1
    assert 100 < found < 1400  # both outcomes were exercised
