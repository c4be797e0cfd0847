"""The plan's pictures: a PNG, a GIF with one frame per keyframe, PyBullet replay frames."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from tubeclimb.cli import main
from tubeclimb.mission.builder import PlanBuilder, Stance
from tubeclimb.mission.io import save_plan


@pytest.fixture(scope="module")
def short_plan_file(
    builder: PlanBuilder, clean_stances: list[Stance], tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, int]:
    plan = builder.build(clean_stances[:3])
    path = save_plan(plan, tmp_path_factory.mktemp("pics") / "short.json")
    return path, len(plan.events) + 1


def test_validate_draws_png_gif_and_frames(
    short_plan_file: tuple[Path, int], tmp_path: Path
) -> None:
    path, keyframes = short_plan_file
    png, gif, frames = tmp_path / "p.png", tmp_path / "p.gif", tmp_path / "frames"
    code = main(
        ["validate", str(path), "--png", str(png), "--gif", str(gif), "--frames", str(frames)]
    )
    assert code == 0
    image = imageio.imread(png)
    assert image.ndim == 3 and min(image.shape[:2]) > 200
    animation = imageio.mimread(gif)
    assert len(animation) == keyframes
    # The robot moves between keyframes, so consecutive frames differ.
    assert any(not np.array_equal(a, b) for a, b in zip(animation[:-1], animation[1:], strict=True))
    shots = sorted(frames.glob("frame_*.png"))
    assert len(shots) == keyframes
    rgb = imageio.imread(shots[0])
    assert rgb.shape[:2] == (360, 480) and rgb.std() > 5  # a scene, not a blank image
