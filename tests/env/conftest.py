"""Shared fixtures of the environment tests: one env per task, built once per test session."""

from __future__ import annotations

import pytest

from tubeclimb.env import TubeClimbEnv


@pytest.fixture(scope="session")
def tiny_env() -> TubeClimbEnv:
    """The CI task (shared: tests must reset it before use)."""
    return TubeClimbEnv("tiny")


@pytest.fixture(scope="session")
def default_env() -> TubeClimbEnv:
    """The default task, square_patch."""
    return TubeClimbEnv()
