"""The per-step float paths of the environment against the array functions they replace."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.env.gait_env import segment_samples
from tubeclimb.env.metrics import EpisodeMetrics
from tubeclimb.env.observation import FEET_SLICE, GOAL_SLICE, build_observation
from tubeclimb.env.reward import max_progress, max_progress_of
from tubeclimb.geometry import point_segment_distance, to_base
from tubeclimb.planners.base_motion import straight_trajectory


def test_segment_samples_equal_straight_trajectory() -> None:
    rng = np.random.default_rng(0)
    for _ in range(300):
        start, end = rng.normal(0, 40, 2), rng.normal(0, 40, 2)
        if rng.random() < 0.1:
            end = start.copy()  # a motion of length zero still has two samples
        step = float(rng.uniform(0.5, 5.0))
        samples, counts = straight_trajectory(start, end[None], step)
        np.testing.assert_array_equal(segment_samples(start, end, step),
                                      samples[0, : counts[0]])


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


def test_max_progress_of_selected_offsets() -> None:
    rng = np.random.default_rng(3)
    offsets = rng.normal(0, 50, (40, 2))
    valid = rng.random(40) < 0.6
    u = np.array([0.6, 0.8])
    assert max_progress_of(offsets[valid], u) == max_progress(offsets, valid, u)
    assert max_progress_of(offsets[valid], u) == pytest.approx(float((offsets[valid] @ u).max()))
