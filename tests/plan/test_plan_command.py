"""``tubeclimb plan``: paths planned, written, validated; the split rule; refusals in one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from plan_helpers import plan_exact

from tubeclimb.cli import main
from tubeclimb.config.base import ConfigError
from tubeclimb.mission.path import parse_path, segments, split_legs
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
    plan = plan_exact(plate_file, "250,260;400,260", out, capsys)
    end = plan.events[-1].keyframe.pose
    # The gait env's success tolerance (default rules): within 10 mm of the path's end.
    assert np.hypot(end.x - 400.0, end.y - 260.0) <= 10.0 + 1e-9
    assert plan.summary.foot_moves >= 4 and plan.summary.turns == 0


def test_unfollowable_path_writes_nothing(
    plate_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "plan.json"
    # The robot's feet span 400 mm: it cannot stand with its base 30 mm from the plate's edge.
    args = ["--path", "30,260;200,260", "--planner", "greedy", "--out", str(out)]
    code = main(["plan", "--plate", str(plate_file), *args])
    assert code == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "waypoint 1" in err and "(30.0, 260.0)" in err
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
    ends = split_legs(np.array([0.0, 0.0]), np.array([250.0, 0.0]), 85.0)
    assert len(ends) == 3  # ceil(250 / 85)
    assert np.allclose(np.diff(np.vstack([[0.0, 0.0], ends])[:, 0]), 250.0 / 3)
    assert len(split_legs(np.zeros(2), np.array([0.0, 85.0]), 85.0)) == 1  # exactly one leg


def test_segments_merge_collinear_waypoints_and_keep_numbering() -> None:
    points = np.array([[0.0, 0.0], [100.0, 0.0], [300.0, 0.0], [300.0, 50.0], [200.0, 50.0]])
    segs = segments(points)
    assert [s.waypoint for s in segs] == [1, 3, 4]  # waypoint 2 is on a straight line
    assert [round(np.degrees(s.heading)) for s in segs] == [0, 90, 180]
    assert [s.length for s in segs] == pytest.approx([300.0, 50.0, 100.0])


def test_plan_needs_one_gait_planner(plate_file: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "plan.json"
    with pytest.raises(SystemExit) as info:  # argparse's exit, with the parser's one line
        main(["plan", "--plate", str(plate_file), "--path", "250,260;400,260", "--out", str(out)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--policy" in err and "--planner" in err
    assert not out.exists()
