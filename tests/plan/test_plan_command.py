"""``tubeclimb plan`` on straight paths: planned, written, validated; refusals in one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tubeclimb.cli import main
from tubeclimb.config.base import ConfigError
from tubeclimb.mission.io import load_plan
from tubeclimb.mission.path import check_straight, parse_path, split_legs
from tubeclimb.mission.validate import validate_plan
from tubeclimb.plate.build import load_plate

PLATE = """\
name: plan_test_patch
lattice: {kind: square, pitch: 27.43}
hole_diameter: 16.87
tube_od: 19.05
outline: {kind: patch, rows: 20, columns: 24}
"""


@pytest.fixture()
def plate_file(tmp_path: Path) -> Path:
    path = tmp_path / "plate.yaml"
    path.write_text(PLATE, encoding="utf-8")
    return path


def test_straight_path_planned_and_validated(
    plate_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "plan.json"
    code = main(
        ["plan", "--plate", str(plate_file), "--path", "250,260;400,260", "--out", str(out)]
    )
    assert code == 0, capsys.readouterr().err
    plan = load_plan(out)
    assert validate_plan(plan).ok
    end = plan.events[-1].keyframe.pose
    # The gait env's success tolerance (tiny task rules): within 10 mm of the path's end.
    assert np.hypot(end.x - 400.0, end.y - 260.0) <= 10.0 + 1e-9
    assert plan.summary.foot_moves >= 4 and plan.summary.turns == 0


def test_turn_is_refused_in_one_line(
    plate_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "plan.json"
    code = main(
        ["plan", "--plate", str(plate_file), "--path", "250,260;350,260;350,330", "--out", str(out)]
    )
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "turns not supported yet" in err and "+90.0 deg" in err
    assert not out.exists()


def test_unfollowable_path_writes_nothing(
    plate_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "plan.json"
    # The robot's feet span 400 mm: it cannot stand with its base 30 mm from the plate's edge.
    code = main(["plan", "--plate", str(plate_file), "--path", "30,260;200,260", "--out", str(out)])
    assert code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "leg 1" in err and "(30.0, 260.0)" in err
    assert not out.exists()


def test_path_file_and_rowcol(plate_file: Path, tmp_path: Path) -> None:
    plate = load_plate(plate_file)
    file = tmp_path / "path.csv"
    file.write_text("# inspection path\nrow,column\n9,3\n9,20\n", encoding="utf-8")
    points = parse_path(str(file), plate)
    expected = plate.lattice.to_xy(plate.lattice.rowcol_to_ij(np.array([[9, 3], [9, 20]])))
    assert np.allclose(points, expected)
    assert np.allclose(parse_path("rc:9,3;9,20", plate), expected)


@pytest.mark.parametrize(
    "text, message",
    [
        ("x,y\n1,2\nthree,4\n", "line 3: expected two numbers"),
        ("row,column\n1,2.5\n", "line 2: expected two integers"),
        ("x,y\n5,5\n", "at least two distinct waypoints"),
    ],
)
def test_malformed_path_file(plate_file: Path, tmp_path: Path, text: str, message: str) -> None:
    file = tmp_path / "path.csv"
    file.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match=message) as info:
        parse_path(str(file), load_plate(plate_file))
    assert "\n" not in str(info.value) and str(file) in str(info.value)


def test_split_rule() -> None:
    ends = split_legs(np.array([[0.0, 0.0], [250.0, 0.0]]), 85.0)
    assert len(ends) == 3  # ceil(250 / 85)
    assert np.allclose(np.diff(np.vstack([[0.0, 0.0], ends])[:, 0]), 250.0 / 3)
    check_straight(np.array([[0.0, 0.0], [100.0, 0.0], [300.0, 0.0]]))  # collinear: no turn
