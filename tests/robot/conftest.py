"""Shared fixtures for the robot tests: the reference robot, variants and PyBullet checkers."""

from __future__ import annotations

import copy
from collections.abc import Iterator

import pytest

from tubeclimb.config.base import load_yaml
from tubeclimb.robot import DEFAULT_ROBOT_PATH, Robot, load_robot


@pytest.fixture(scope="session")
def robot() -> Robot:
    return load_robot()


@pytest.fixture()
def robot_dict() -> dict:
    """A fresh, mutable copy of the reference description."""
    return copy.deepcopy(load_yaml(DEFAULT_ROBOT_PATH))


@pytest.fixture(scope="session")
def pb_checker(robot: Robot) -> Iterator[object]:
    from tubeclimb.robot.pybullet_check import PyBulletStanceChecker

    with PyBulletStanceChecker(robot) as checker:
        yield checker
