"""Mask helpers against hand-computed answers, dead ends included."""

from __future__ import annotations

import numpy as np
import torch as th
from gymnasium import spaces

from tubeclimb.agents.masking import (
    has_valid_action,
    masked_argmax,
    sample_valid_action,
    target_argmax,
)


def test_masked_argmax_by_hand() -> None:
    q = th.tensor([[1.0, 5.0, 3.0], [2.0, 0.0, 4.0], [0.0, 7.0, 1.0]])
    masks = th.tensor([[True, False, True], [False, True, False], [False, False, False]])
    # row 0: best valid is 3.0 at 2; row 1: only 1 valid; row 2: dead end -> plain argmax 1
    assert masked_argmax(q, masks).tolist() == [2, 1, 1]
    assert masked_argmax(q, None).tolist() == [1, 2, 1]


def test_masked_argmax_prefers_valid_even_when_invalid_values_are_huge() -> None:
    q = th.tensor([[1e30, -5.0, -7.0]])
    assert masked_argmax(q, th.tensor([[False, False, True]])).tolist() == [2]


def test_target_argmax_by_hand_and_finite_at_dead_ends() -> None:
    q = th.tensor([[1.0, 5.0, 3.0], [2.0, 0.0, 4.0], [0.0, 7.0, 1.0]])
    masks = th.tensor([[True, False, True], [False, True, False], [False, False, False]])
    chosen = target_argmax(q, masks)
    assert chosen.shape == (3, 1)
    assert chosen[:2, 0].tolist() == [2, 1]  # same as masked_argmax where an action is valid
    assert th.isfinite(q.gather(1, chosen)).all()  # a dead end still indexes a real Q-value


def test_has_valid_action() -> None:
    masks = th.tensor([[True, False], [False, False]])
    assert has_valid_action(masks).tolist() == [[1.0], [0.0]]


def test_sample_valid_action_only_valid_and_covers_them() -> None:
    space = spaces.Discrete(6, seed=0)
    mask = np.array([False, True, False, True, True, False])
    draws = {sample_valid_action(space, mask) for _ in range(300)}
    assert draws == {1, 3, 4}


def test_sample_valid_action_dead_end_is_uniform_not_zero() -> None:
    space = spaces.Discrete(6, seed=0)
    draws = [sample_valid_action(space, np.zeros(6, dtype=bool)) for _ in range(300)]
    assert set(draws) == set(range(6))  # Discrete.sample(mask) would return 0 every time
