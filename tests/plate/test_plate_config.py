"""Plate YAML: the shipped files load with their documented sizes; mistakes are one line."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tubeclimb.config import ConfigError, load_model
from tubeclimb.config.plate import PlateConfig
from tubeclimb.plate import DiskOutline, build_plate, load_plate
from tubeclimb.plate.build import PLATES_DIR

GOOD = """name: t
lattice:
  kind: square
  pitch: 27.43
hole_diameter: 16.87
outline:
  kind: patch
  rows: 4
  columns: 3
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plate.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def error_of(tmp_path: Path, text: str) -> str:
    with pytest.raises(ConfigError) as err:
        load_plate(write(tmp_path, text))
    msg = str(err.value)
    assert "\n" not in msg and "plate.yaml" in msg
    return msg


def test_good_file_builds(tmp_path: Path) -> None:
    plate = load_plate(write(tmp_path, GOOD))
    assert plate.n_holes == 12 and plate.name == "t" and plate.hole_diameter == 16.87


def test_malformed_yaml(tmp_path: Path) -> None:
    assert "malformed YAML" in error_of(tmp_path, "name: t\nlattice: [kind: square\n")


def test_unknown_key(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD.replace("  pitch: 27.43", "  pitch: 27.43\n  pich: 1"))
    assert "lattice.pich: unknown key" in msg


def test_non_positive_pitch(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD.replace("pitch: 27.43", "pitch: -1"))
    assert "lattice.pitch: Input should be greater than 0 (got -1)" in msg


def test_hole_not_smaller_than_pitch(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD.replace("hole_diameter: 16.87", "hole_diameter: 27.43"))
    assert "hole_diameter:" in msg and "smaller than lattice.pitch = 27.43 mm" in msg


def test_tube_od_must_exceed_hole(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD + "tube_od: 10.0\n")
    assert "tube_od:" in msg and "greater than hole_diameter" in msg


def test_unknown_lattice_kind(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD.replace("kind: square", "kind: hexagonal"))
    assert "lattice.kind:" in msg and "'square' or 'triangular'" in msg


def test_patch_needs_rows_and_columns_or_size(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD.replace("  columns: 3\n", ""))
    assert "outline" in msg and "rows and columns, or width and height" in msg


def test_unknown_outline_kind(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD.replace("kind: patch", "kind: ellipse"))
    assert "outline" in msg and "'patch'" in msg and "'sg_disk'" in msg


def test_bad_plugging_fraction(tmp_path: Path) -> None:
    msg = error_of(tmp_path, GOOD + "plugging: {kind: random, fraction: 1.5}\n")
    assert "plugging.random.fraction" in msg and "less than or equal to 1" in msg


def test_rect_keepout_order(tmp_path: Path) -> None:
    text = GOOD + "keepouts:\n  - {kind: rect, xmin: 5, ymin: 0, xmax: 1, ymax: 3}\n"
    msg = error_of(tmp_path, text)
    assert "keepouts.0.rect.xmax" in msg and "greater than xmin" in msg


def test_keepouts_and_random_plugging_from_yaml(tmp_path: Path) -> None:
    text = GOOD + (
        "plugging: {kind: random, fraction: 0.25, mode: uniform, seed: 4}\n"
        "keepouts:\n  - {kind: circle, center: [0.0, 0.0], radius: 5.0}\n"
    )
    a, b = load_plate(write(tmp_path, text)), load_plate(write(tmp_path, text))
    assert a.n_plugged == 3 and np.array_equal(a.plugged_holes(), b.plugged_holes())
    assert a.keepouts.circles.tolist() == [[0.0, 0.0, 5.0]]
    assert not a.is_free([0, 0])


def test_missing_file_is_one_line() -> None:
    with pytest.raises(ConfigError, match="file not found"):
        load_plate("no_such_plate")


SHIPPED = sorted(PLATES_DIR.glob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_plates_load_and_are_named_after_their_file(path: Path) -> None:
    plate = load_plate(path)
    assert plate.name == path.stem and plate.n_holes > 0
    cfg = load_model(PlateConfig, path)
    assert cfg.hole_diameter < cfg.lattice.pitch


def test_shipped_families_match_public_figures() -> None:
    cpr = load_plate("cpr1000_patch")
    assert (cpr.lattice.kind, cpr.lattice.pitch, cpr.n_holes) == ("square", 27.43, 256)
    assert cpr.hole_diameter == pytest.approx(19.05 - 2 * 1.09)
    ap = load_plate("ap1000_patch")
    assert (ap.lattice.kind, ap.lattice.pitch, ap.n_holes) == ("triangular", 24.89, 256)
    hot, full = load_plate("cpr1000_hot"), load_plate("cpr1000_full")
    assert abs(hot.n_holes - 4640) < 0.01 * 4640
    assert full.n_holes == 2 * hot.n_holes and full.n_holes >= 5000
    ap_hot = load_plate("ap1000_hot")
    assert abs(ap_hot.n_holes - 10025) < 0.01 * 10025
    assert isinstance(ap_hot.outline, DiskOutline) and ap_hot.outline.half == "hot"
    expect = ap_hot.outline.area() / ap_hot.lattice.cell_area
    assert abs(ap_hot.n_holes - expect) / expect < 0.02
    assert math.isclose(load_plate("cpr1000_patch_plugged").n_plugged, round(0.05 * 256))


def test_build_plate_from_model_directly() -> None:
    cfg = PlateConfig.model_validate(
        {
            "name": "direct",
            "lattice": {"kind": "triangular", "pitch": 10.0},
            "hole_diameter": 6.0,
            "outline": {"kind": "sg_disk", "radius": 100.0, "lane_width": 10.0, "half": "cold"},
        }
    )
    plate = build_plate(cfg)
    assert np.all(plate.all_holes_xy()[:, 1] < -5.0)
