"""Rendering: top view and PyBullet camera view as RGB arrays, and the stance PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tubeclimb.env import TubeClimbEnv
from tubeclimb.env.render import save_stance_png


def test_top_view_array() -> None:
    env = TubeClimbEnv("tiny", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(int(np.flatnonzero(env.action_masks())[0]))
    img = env.render()
    assert img is not None and img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert img.std() > 10  # not a blank canvas


def test_pybullet_view_array() -> None:
    env = TubeClimbEnv("tiny", render_mode="pybullet")
    env.reset(seed=0)
    img = env.render()
    assert img is not None and img.shape == (480, 640, 3)
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # robot and plate drawn


def test_stance_png(tmp_path: Path) -> None:
    out = save_stance_png(tmp_path / "stance.png", "tiny")
    assert out.is_file() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
