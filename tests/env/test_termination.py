"""Oscillation failures: swing backtracking (A -> B -> A) and the base-progress window."""

from __future__ import annotations

import numpy as np

from tubeclimb.config.task import TerminationConfig
from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.termination import BASE_OSCILLATION, SWING_OSCILLATION, OscillationMonitor


def _monitor(window: int = 4, eps: float = 5.0, backtrack: bool = True) -> OscillationMonitor:
    cfg = TerminationConfig(
        success_tolerance_mm=10.0,
        max_steps=100,
        oscillation_window=window,
        oscillation_min_progress_mm=eps,
        swing_backtrack=backtrack,
    )
    mon = OscillationMonitor(cfg)
    mon.reset(1000.0)
    return mon


def ij(i: int, j: int) -> np.ndarray:
    return np.array([i, j])


def test_swing_foot_returning_to_the_hole_it_left_fails() -> None:
    mon = _monitor()
    assert mon.update(0, ij(0, 0), ij(1, 0), 900.0) is None  # lf: A -> B
    assert mon.update(1, ij(5, 0), ij(6, 0), 800.0) is None  # other legs in between
    assert mon.update(2, ij(5, 5), ij(6, 5), 700.0) is None
    assert mon.update(0, ij(1, 0), ij(0, 0), 600.0) == SWING_OSCILLATION  # lf: B -> A


def test_forward_moves_and_other_legs_holes_do_not_fail() -> None:
    mon = _monitor()
    assert mon.update(0, ij(0, 0), ij(1, 0), 900.0) is None
    assert mon.update(0, ij(1, 0), ij(2, 0), 800.0) is None  # A -> B -> C
    # rf lands in the hole lf left: not the swing foot's own back-and-forth.
    assert mon.update(1, ij(3, 3), ij(1, 0), 700.0) is None


def test_backtrack_rule_can_be_disabled() -> None:
    mon = _monitor(backtrack=False)
    mon.update(0, ij(0, 0), ij(1, 0), 900.0)
    assert mon.update(0, ij(1, 0), ij(0, 0), 800.0) is None


def test_base_without_progress_over_the_window_fails() -> None:
    mon = _monitor(window=4, eps=5.0)
    dists = [999.0, 998.0, 997.0, 996.0]  # 4 mm closer after W = 4 steps: <= 5 mm
    results = [mon.update(k % 4, ij(k, 0), ij(k + 1, 0), d) for k, d in enumerate(dists)]
    assert results == [None, None, None, BASE_OSCILLATION]


def test_base_going_back_and_forth_fails_but_steady_progress_does_not() -> None:
    mon = _monitor(window=4, eps=5.0)
    dists = [990.0, 1000.0, 990.0, 1000.0]
    results = [mon.update(k % 4, ij(k, 0), ij(k + 1, 0), d) for k, d in enumerate(dists)]
    assert results[-1] == BASE_OSCILLATION
    mon = _monitor(window=4, eps=5.0)
    for k in range(12):
        assert mon.update(k % 4, ij(k, 0), ij(k + 1, 0), 1000.0 - 2.0 * (k + 1)) is None


def _shortest(env: TubeClimbEnv) -> int:
    """The landable action with the shortest stride."""
    ok = np.flatnonzero(env.action_masks())
    return int(ok[np.argmin(np.linalg.norm(env.oracle.offsets_xy[ok], axis=1))])


def test_env_reports_swing_oscillation(default_env: TubeClimbEnv) -> None:
    """Drive lf back to its previous hole in a real episode, when the mask allows it."""
    env = default_env
    for seed in range(30):
        env.reset(seed=seed)
        start = env.state["feet_ij"][0].copy()
        env.step(_shortest(env))
        done = False
        for _ in range(3):  # rf, rb, lb: short moves
            _, _, term, trunc, _ = env.step(_shortest(env))
            if term or trunc:
                done = True
                break
        if done:
            continue
        back = np.flatnonzero(np.all(env.landing_table.targets_ij == start, axis=1))
        if len(back) and env.action_masks()[back[0]]:
            _, _, term, _, info = env.step(int(back[0]))
            assert term and info["termination_reason"] == SWING_OSCILLATION
            assert not info["is_success"]
            return
    raise AssertionError("no episode where lf could return to its start hole")
