"""Rendering: top view and PyBullet camera view as RGB arrays, and the stance PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.render import _LEG_COLOURS, save_stance_png


def _pixels_of(img: np.ndarray, colour: str) -> np.ndarray:
    """(row, column) of every pixel of exactly ``colour`` ("#rrggbb")."""
    rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)], dtype=np.uint8)
    return np.argwhere(np.all(img == rgb, axis=-1))


def test_top_view_array() -> None:
    """The picture shows the state: each leg in its colour, front legs right of hind legs and
    left legs above right legs (yaw 0: plate x to the right, y up; the legend's short samples
    of the colours do not move the centres that far), and a new picture after a move."""
    env = TubeClimbEnv("tiny", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(int(np.flatnonzero(env.action_masks())[0]))
    img = env.render()
    assert img is not None and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 10  # not a blank canvas
    assert env.yaw == 0.0
    centre = {}
    for leg, colour in zip(("lf", "rf", "rb", "lb"), _LEG_COLOURS, strict=True):
        px = _pixels_of(img, colour)
        assert len(px) > 100, leg  # a foot disc and the leg's links
        centre[leg] = px.mean(axis=0)  # (row, column)
    for front, hind in (("lf", "lb"), ("rf", "rb")):
        assert centre[front][1] > centre[hind][1] + 20, (front, hind)
    for left, right in (("lf", "rf"), ("lb", "rb")):
        assert centre[left][0] + 20 < centre[right][0], (left, right)
    env.step(int(np.flatnonzero(env.action_masks())[0]))
    assert not np.array_equal(env.render(), img)


def test_pybullet_view_array() -> None:
    env = TubeClimbEnv("tiny", render_mode="pybullet")
    env.reset(seed=0)
    img = env.render()
    assert img is not None and img.shape == (480, 640, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # robot and plate drawn


def test_stance_png(tmp_path: Path) -> None:
    out = save_stance_png(tmp_path / "stance.png", "tiny")
    assert out.is_file() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
