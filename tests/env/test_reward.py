"""Reward terms against hand computation, on a constructed stance and on real steps."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.config.task import RewardConfig
from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.reference import (
    centroid_distances,
    max_progress,
    motion_direction,
    point_line_distance,
)
from tubeclimb.env.reward import step_reward


def test_constructed_stance_by_hand() -> None:
    cfg = RewardConfig(
        step_penalty=0.1, progress_weight=1.0, centroid_base_weight=0.05, centroid_line_weight=0.05
    )
    pitch = 25.0
    u = motion_direction(np.zeros(2), np.array([100.0, 0.0]), np.array([0.0, 1.0]))
    assert np.allclose(u, [1.0, 0.0])
    progress = float((np.array([100.0, 85.0]) - np.array([50.0, 60.0])) @ u)  # 50 mm forward
    offsets = np.array([[25.0, 0.0], [50.0, 25.0], [-25.0, 0.0], [0.0, 75.0], [90.0, 0.0]])
    valid = np.array([True, True, True, True, False])  # the 90 mm offset is not this leg's
    d_max = max_progress(offsets, valid, u)
    assert d_max == 50.0
    tri = np.array([[-60.0, -30.0], [60.0, -30.0], [0.0, 90.0]])  # centroid (0, 10)
    l_cb, l_cl = centroid_distances(tri, np.array([3.0, 14.0]), np.zeros(2), np.array([100.0, 0]))
    assert l_cb == pytest.approx(5.0) and l_cl == pytest.approx(10.0)
    terms = step_reward(cfg, pitch, progress, d_max, l_cb, l_cl)
    # -0.1 + 1 * 50/50 - 0.05 * 5/25 - 0.05 * 10/25
    assert terms.total == pytest.approx(0.87)
    assert terms.progress == pytest.approx(1.0)
    assert terms.centroid_base == pytest.approx(-0.01)
    assert terms.centroid_line == pytest.approx(-0.02)


def test_moving_away_is_negative_progress() -> None:
    cfg = RewardConfig()
    terms = step_reward(cfg, 25.0, -25.0, 50.0, 0.0, 0.0)
    assert terms.progress == pytest.approx(-0.5 * cfg.progress_weight)


def test_point_line_distance_is_perpendicular() -> None:
    assert point_line_distance(np.array([5.0, 5.0]), np.zeros(2), np.array([2.0, 2.0])) == 0.0
    assert point_line_distance(np.array([0.0, 3.0]), np.zeros(2), np.array([4.0, 0.0])) == 3.0


def test_env_reward_terms_match_recomputation(tiny_env: TubeClimbEnv) -> None:
    env = tiny_env
    cfg = env.task.reward
    rng = np.random.default_rng(3)
    env.reset(seed=11)
    checked = 0
    for _ in range(40):
        before = env.state
        mask = env.action_masks()
        a = int(rng.choice(np.flatnonzero(mask)))
        k = before["swing"]
        foot0 = env.lattice.to_xy(before["feet_ij"][k])
        foot1 = env.lattice.to_xy(env.landing_table.targets_ij[a])
        _, r, term, trunc, info = env.step(a)
        after = env.state
        u = (before["goal"] - before["base"]) / np.linalg.norm(before["goal"] - before["base"])
        offs = env.lattice.to_xy(env.oracle.offsets[env.oracle.leg_valid[k]])
        progress = (foot1 - foot0) @ u / np.max(offs @ u)
        feet = env.lattice.to_xy(after["feet_ij"])
        centroid = np.delete(feet, after["swing"], axis=0).mean(axis=0)
        start, goal = env._start, after["goal"]
        normal = np.array([-(goal - start)[1], (goal - start)[0]]) / np.linalg.norm(goal - start)
        expected = (
            -cfg.step_penalty
            + cfg.progress_weight * progress
            - cfg.centroid_base_weight * np.linalg.norm(centroid - after["base"]) / env.pitch
            - cfg.centroid_line_weight * abs((centroid - start) @ normal) / env.pitch
        )
        terms = info["reward_terms"]
        assert terms["total"] - terms["terminal"] == pytest.approx(expected, abs=1e-9)
        assert r == pytest.approx(terms["total"])
        checked += 1
        if term or trunc:
            env.reset(seed=int(rng.integers(1000)))
    assert checked == 40
