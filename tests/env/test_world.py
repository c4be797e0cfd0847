"""The world of a task is built once and shared, so environments cannot write into it."""

from __future__ import annotations

import dataclasses

import pytest

from tubeclimb.env import TubeClimbEnv


def test_world_is_shared_and_frozen(tiny_env: TubeClimbEnv) -> None:
    other = TubeClimbEnv("tiny")
    assert other.world is tiny_env.world  # one world per task (and one landability memo)
    with pytest.raises(dataclasses.FrozenInstanceError):
        other.world.plate = None  # type: ignore[misc]
    cases = other.evaluation_episodes()
    assert cases is other.evaluation_episodes()  # kept by the environment, not the world
    assert not hasattr(other.world, "_eval")
