"""Random inspection paths (``tubeclimb paths``): what is drawn, and how it is summarised."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tubeclimb.experiments.paths import MIN_SEGMENT_MM, random_paths, summary_table
from tubeclimb.mission.route import mission_env, plate_config


@pytest.fixture(scope="module")
def sheet_world():
    return mission_env(None, plate_config("cpr1000_hot", None)).task_world


def test_drawn_paths_are_inspection_paths(sheet_world) -> None:
    paths = random_paths(sheet_world, count=4, seed=3)
    assert [p.index for p in paths] == [0, 1, 2, 3]
    plate = sheet_world.plate
    nominal = np.asarray(sheet_world.robot.nominal_feet, float)
    for case in paths:
        d = np.diff(case.points, axis=0)
        lengths = np.hypot(*d.T)
        headings = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
        assert 1000.0 - 1e-6 <= lengths.sum() <= 3000.0 + 1e-6
        assert len(d) >= 3  # at least two turns
        assert np.all(lengths >= MIN_SEGMENT_MM - 1e-6)
        # Along the square lattice's rows and columns; every corner turns by exactly 90 deg.
        assert np.allclose(np.remainder(headings + 1e-9, 90.0), 0.0, atol=1e-6)
        turns = np.abs(np.remainder(np.diff(headings) + 180.0, 360.0) - 180.0)
        assert np.allclose(turns, 90.0)
        # At each waypoint the holes nearest the nominal feet (at the segment heading) are free.
        for point, heading in zip(case.points[:-1], np.radians(headings), strict=True):
            c, s = math.cos(heading), math.sin(heading)
            feet = point + nominal @ np.array([[c, s], [-s, c]])
            holes = plate.lattice.nearest_ij(feet)
            assert plate.is_free(holes).all(), f"path {case.index}: a nominal foot hole is not free"
    again = random_paths(sheet_world, count=4, seed=3)
    assert all(np.array_equal(a.points, b.points) for a, b in zip(paths, again, strict=True))


def test_summary_table_by_hand() -> None:
    def row(path: int, planner: str, ok: bool, moves: int = 0, fb: int = 0) -> dict:
        out = {"path": path, "planner": planner, "success": ok, "length_mm": 1000.0 * (path + 1)}
        if ok:
            out.update(foot_moves=moves, fallback_legs=fb, legs=4, planning_s=10.0 * (path + 1))
        return out

    records = [
        row(0, "policy+fallback", True, 12, 0),
        row(1, "policy+fallback", True, 30, 1),
        row(2, "policy+fallback", False),
        row(0, "exact", True, 10),
        row(1, "exact", True, 20),
        row(2, "exact", False),
    ]
    text = summary_table(records, "sheet", Path("run"))
    assert "| learned policy alone | 1/3 |" in text
    # 2 successes: (12 + 30) / 2 = 21.0 moves; 1 of 8 legs taken over; (10 + 20) s / 3 m = 10.0
    assert "| policy + exact fallback | 2/3 | 21.0 | 1 of 8 | 10.0 |" in text
    assert "| exact planner alone | 2/3 | 15.0 | | 10.0 |" in text
    # mean(12 / 10, 30 / 20) = 1.35
    assert "take 1.350 times the exact planner's foot moves" in text
