"""Per-step and per-episode metrics: definitions checked by hand and on real episodes."""

from __future__ import annotations

import numpy as np
import pytest

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.metrics import EpisodeMetrics


def test_episode_summary_by_hand() -> None:
    m = EpisodeMetrics(np.zeros(2), np.array([100.0, 0.0]), stability_threshold=10.0)
    m.record_step(27.0, 12.0, np.array([[0.0, 0.0], [10.0, 3.0], [20.0, 4.0]]), 0.5)
    m.record_step(54.0, 8.0, np.array([[20.0, 4.0], [40.0, -2.0]]), -0.25)
    m.record_invalid(-1.0)
    s = m.summary(success=False, reason="invalid_action")
    assert s["steps"] == 2 and s["invalid_actions"] == 1
    assert s["mean_stride_length"] == pytest.approx(40.5)
    assert s["stability_rate"] == pytest.approx(0.5)  # 12 >= 10, 8 < 10
    assert s["overall_return"] == pytest.approx(-0.75)
    # deviations from the segment (0,0)-(100,0): start 0, then 3, 4, 2
    assert s["max_deviation"] == pytest.approx(4.0)
    assert s["mean_deviation"] == pytest.approx((0 + 3 + 4 + 2) / 4)
    assert s["termination_reason"] == "invalid_action" and not s["success"]


def test_deviation_is_to_the_segment_not_the_line() -> None:
    m = EpisodeMetrics(np.zeros(2), np.array([100.0, 0.0]), stability_threshold=0.0)
    assert m.deviation(np.array([[130.0, 40.0]]))[0] == pytest.approx(50.0)


def test_episode_metrics_agree_with_the_steps(default_env: TubeClimbEnv) -> None:
    env = default_env
    rng = np.random.default_rng(9)
    for seed in range(3):
        env.reset(seed=seed)
        strides, margins, rewards = [], [], []
        while True:
            a = int(rng.choice(np.flatnonzero(env.action_masks())))
            foot0 = env.lattice.to_xy(env.state["feet_ij"][env.state["swing"]])
            foot1 = env.lattice.to_xy(env.landing_table.targets_ij[a])
            _, r, term, trunc, info = env.step(a)
            assert info["stride_length"] == pytest.approx(np.linalg.norm(foot1 - foot0))
            assert info["stable"] == (info["stability_margin"] >= env.task.stable_margin_mm)
            strides.append(info["stride_length"])
            margins.append(info["stability_margin"])
            rewards.append(r)
            if term or trunc:
                break
        em = info["episode_metrics"]
        assert em["steps"] == len(strides)
        assert em["mean_stride_length"] == pytest.approx(np.mean(strides))
        assert em["stability_rate"] == pytest.approx(
            np.mean(np.asarray(margins) >= env.task.stable_margin_mm)
        )
        assert em["overall_return"] == pytest.approx(sum(rewards))
        assert em["success"] == (em["termination_reason"] == "success") == info["is_success"]
        if em["success"]:
            assert info["distance_to_goal"] <= env.task.termination.success_tolerance_mm


def test_stuck_when_next_leg_has_no_landable_point() -> None:
    env = TubeClimbEnv("tiny")
    env.reset(seed=3)
    # Plug every hole the next leg (rf) could reach once lf has landed: rf is stuck.
    a = int(np.flatnonzero(env.action_masks())[0])
    rf = env.state["feet_ij"][1]
    near = rf + env.oracle.offsets[env.oracle.leg_valid[1]]
    plate = env.state["plate"]
    lf_target = env.landing_table.targets_ij[a]
    keep = plate.has_hole(near) & ~np.all(near == lf_target, axis=1)
    env._plate = plate.with_plugged(near[keep])
    _, r, term, trunc, info = env.step(a)
    assert term and info["termination_reason"] == "stuck"
    assert not info["action_mask"].any()
    assert info["reward_terms"]["terminal"] == -env.task.reward.failure_penalty
