"""Helpers for the robot tests (imported by name: pytest puts this folder on sys.path)."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np

from tubeclimb.config.base import load_yaml
from tubeclimb.robot import DEFAULT_ROBOT_PATH, Robot, robot_from_dict


def variant(**changes: object) -> Robot:
    """The reference robot with dotted-key changes, e.g. ``variant(**{"legs.lf.link1": 150})``."""
    data = copy.deepcopy(load_yaml(DEFAULT_ROBOT_PATH))
    for key, value in changes.items():
        node = data
        *path, last = key.split(".")
        for part in path:
            node = node[part]
        node[last] = value
    return robot_from_dict(data)


def keepouts(circles: object = None, rects: object = None) -> SimpleNamespace:
    """A duck-typed keep-out set (the plate package's KeepOuts has the same two arrays), mm."""
    return SimpleNamespace(
        circles=np.asarray([] if circles is None else circles, dtype=float).reshape(-1, 3),
        rects=np.asarray([] if rects is None else rects, dtype=float).reshape(-1, 4),
    )


def lattice(kind: str, pitch: float) -> SimpleNamespace:
    """A duck-typed lattice (``.kind``, ``.pitch``, ``.a1``, ``.a2``, mm) per the contract."""
    a2 = np.array([0.0, pitch]) if kind == "square" else np.array([pitch / 2, pitch * 3**0.5 / 2])
    return SimpleNamespace(kind=kind, pitch=pitch, a1=np.array([pitch, 0.0]), a2=a2)
