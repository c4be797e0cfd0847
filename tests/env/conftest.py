"""Shared fixtures of the environment tests: one env per task, built once per test session."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.world import World, build_world


@pytest.fixture(scope="session")
def tiny_env() -> TubeClimbEnv:
    """The CI task (shared: tests must reset it before use)."""
    return TubeClimbEnv("tiny")


@pytest.fixture(scope="session")
def default_env() -> TubeClimbEnv:
    """The default task, square_patch."""
    return TubeClimbEnv()


@pytest.fixture(scope="session")
def reference_world() -> Callable[[TubeClimbEnv], World]:
    """``reference_world(env)``: the world of ``env``'s task on the numpy reference route
    (``compiled_masks`` off), to compare the compiled route's results with."""

    def build(env: TubeClimbEnv) -> World:
        task = env.task.model_copy(update={"compiled_masks": False})
        return build_world(task, env.world.base_dir)

    return build
