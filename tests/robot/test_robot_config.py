"""Robot description: loads, and bad input gives one-line errors naming file and key."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from tubeclimb.config.base import ConfigError
from tubeclimb.robot import LEGS, load_robot


def test_reference_robot_shapes_and_mirror_symmetry(robot) -> None:
    assert robot.hips.shape == (4, 2) and robot.nominal_feet.shape == (4, 2)
    # lf at +x+y, rf +x-y, rb -x-y, lb -x+y (the shared convention).
    signs = np.sign(robot.hips)
    np.testing.assert_array_equal(signs, [[1, 1], [1, -1], [-1, -1], [-1, 1]])
    # Mirroring lf in y negates both joint ranges (rf); mirroring in x maps q1 -> pi - q1 (lb).
    lf, rf, lb = (LEGS.index(n) for n in ("lf", "rf", "lb"))
    np.testing.assert_allclose(robot.hip_limits[rf], -robot.hip_limits[lf][::-1])
    np.testing.assert_allclose(robot.knee_limits[rf], -robot.knee_limits[lf][::-1])
    lb_expect = math.pi - robot.hip_limits[lf][::-1]
    np.testing.assert_allclose(robot.hip_limits[lb], lb_expect, atol=1e-4)
    # One elbow branch per leg: knee ranges do not contain 0.
    assert np.all(np.sign(robot.knee_limits[:, 0]) == np.sign(robot.knee_limits[:, 1]))
    # The toe fits a CPR1000 tube bore (19.05 mm OD, ~1.09 mm wall).
    assert 2 * robot.toe_radius < 19.05 - 2 * 1.09


def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "robot.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda d: d.update(colour="red"), "colour"),
        (lambda d: d["legs"]["lf"].update(link1=-5.0), "legs.lf.link1"),
        (lambda d: d["legs"]["rf"].update(knee_limits=[-0.5, 0.5]), "legs.rf"),
        (lambda d: d["legs"]["lb"].update(hip_limits=[2.0, 1.0]), "legs.lb"),
        (lambda d: d["legs"].pop("rb"), "legs.rb"),
        (lambda d: d["toe"].update(insertion_depth=100.0), "toe"),
        (lambda d: d["legs"]["lf"].update(nominal_foot=[900.0, 900.0]), "nominal_foot"),
    ],
)
def test_bad_input_is_one_line_error(tmp_path: Path, robot_dict: dict, mutate, key: str) -> None:
    mutate(robot_dict)
    path = _write(tmp_path, robot_dict)
    with pytest.raises(ConfigError) as info:
        load_robot(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert str(path) in msg and key in msg


def test_malformed_yaml_and_missing_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_robot(bad)
    with pytest.raises(ConfigError, match="not found"):
        load_robot(tmp_path / "nope.yaml")


def test_config_hash_tracks_content_not_comments(tmp_path: Path, robot_dict: dict) -> None:
    a = load_robot(_write(tmp_path, robot_dict))
    text = (tmp_path / "robot.yaml").read_text()
    (tmp_path / "robot.yaml").write_text("# a comment\n" + text)
    assert load_robot(tmp_path / "robot.yaml").config_hash == a.config_hash
    robot_dict["link_radius"] = 9.0
    assert load_robot(_write(tmp_path, robot_dict)).config_hash != a.config_hash
