"""Plugging maps (CSV) and seeded random plugging: reproducible, with the intended statistics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from tubeclimb.config import ConfigError
from tubeclimb.plate import (
    Lattice,
    PatchOutline,
    TubePlate,
    load_plate,
    plugging_map_holes,
    random_plugging,
    read_plugging_csv,
    write_plugging_csv,
)

PLATE_YAML = """name: mapped
lattice: {kind: triangular, pitch: 24.89}
hole_diameter: 15.45
outline: {kind: patch, rows: 6, columns: 5}
plugging: {kind: map, csv: maps/m.csv}
"""


def patch(rows: int = 40, columns: int = 40, kind: str = "square") -> TubePlate:
    lat = Lattice(kind, 27.43)  # type: ignore[arg-type]
    return TubePlate("p", lat, 16.87, PatchOutline(rows=rows, columns=columns))


def write_case(tmp_path: Path, csv_text: str) -> Path:
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "m.csv").write_text(csv_text, encoding="utf-8")
    yaml_path = tmp_path / "mapped.yaml"
    yaml_path.write_text(PLATE_YAML, encoding="utf-8")
    return yaml_path


def test_plugging_map_loads_rowcol_addresses(tmp_path: Path) -> None:
    plate = load_plate(write_case(tmp_path, "# outage 2021\nrow,column\n1,0\n4,3\n\n1,0\n"))
    assert plate.n_plugged == 2
    rc = plate.lattice.ij_to_rowcol(plate.plugged_holes())
    assert sorted(map(tuple, rc.tolist())) == [(1, 0), (4, 3)]
    # row 1 column 0 of a triangular plate is at (p/2, p sqrt(3)/2)
    assert bool(plate.is_plugged(plate.lattice.nearest_ij((24.89 / 2, 21.555))))


def test_out_of_plate_hole_is_a_one_line_error(tmp_path: Path) -> None:
    path = write_case(tmp_path, "row,column\n1,0\n2,2\n\n6,3\n")
    with pytest.raises(ConfigError) as err:
        load_plate(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert "m.csv" in msg and "line 5" in msg and "row 6, column 3" in msg
    assert "'mapped'" in msg and "rows 0..5" in msg and "columns 0..4" in msg


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("row;column\n1;2\n", "line 1: expected the header"),
        ("row,column\n1,2\n3\n", "line 3: expected two integers"),
        ("row,column\n1,x\n", "line 2: expected two integers"),
        ("row,column\n1,2,3\n", "line 2: expected two integers"),
        ("# only a comment\n", "empty plugging map"),
    ],
)
def test_malformed_csv_is_a_one_line_error(tmp_path: Path, text: str, needle: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_plate(write_case(tmp_path, text))
    assert needle in str(err.value) and "m.csv" in str(err.value)
    assert "\n" not in str(err.value)


def test_missing_csv_names_the_key(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text(PLATE_YAML, encoding="utf-8")
    with pytest.raises(ConfigError, match=r"p\.yaml: plugging\.csv: file not found"):
        load_plate(path)


def test_csv_write_read_round_trip(tmp_path: Path) -> None:
    plate = patch(8, 8, "triangular")
    ij = random_plugging(plate, 0.2, "uniform", 5)
    out = tmp_path / "x.csv"
    write_plugging_csv(out, plate, ij, comment="test map\nsecond line")
    assert len(read_plugging_csv(out)) == len(ij)
    assert np.array_equal(plugging_map_holes(plate, out), np.unique(ij, axis=0))


@pytest.mark.parametrize("mode", ["uniform", "clustered", "periphery"])
def test_random_plugging_exact_count_reproducible_and_on_holes(mode: str) -> None:
    plate = patch(20, 20)
    a = random_plugging(plate, 0.1, mode, np.random.default_rng(11))  # type: ignore[arg-type]
    b = random_plugging(plate, 0.1, mode, np.random.default_rng(11))  # type: ignore[arg-type]
    c = random_plugging(plate, 0.1, mode, np.random.default_rng(12))  # type: ignore[arg-type]
    assert len(a) == 40 and len(np.unique(a, axis=0)) == 40
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.all(plate.has_hole(a))


def mean_nn_distance(plate: TubePlate, ij: np.ndarray) -> float:
    xy = plate.lattice.to_xy(ij)
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    np.fill_diagonal(d, np.inf)
    return float(d.min(axis=1).mean())


def test_clustered_plugging_is_clustered() -> None:
    plate = patch(40, 40)
    uni = [mean_nn_distance(plate, random_plugging(plate, 0.05, "uniform", s)) for s in range(5)]
    clu = [mean_nn_distance(plate, random_plugging(plate, 0.05, "clustered", s)) for s in range(5)]
    # uniform 80 of 1600 holes: about half the mean spacing, ~2.2 pitches; clusters: ~1 pitch
    assert np.mean(clu) < 0.7 * np.mean(uni)
    assert np.mean(clu) < 1.5 * 27.43


def test_periphery_plugging_hugs_the_edges() -> None:
    plate = load_plate("cpr1000_hot")
    ij = random_plugging(plate, 0.03, "periphery", 0)
    d_plugged = plate.outline.edge_distance(plate.lattice.to_xy(ij)).mean()
    d_all = plate.outline.edge_distance(plate.all_holes_xy()).mean()
    assert d_plugged < 0.3 * d_all


def test_shipped_sample_map_concentrates_at_periphery_and_lane() -> None:
    plate = load_plate("cpr1000_hot_mapped")
    assert 50 <= plate.n_plugged <= 200
    xy = plate.lattice.to_xy(plate.plugged_holes())
    near = plate.outline.edge_distance(xy) < 4 * plate.lattice.pitch
    assert near.mean() > 0.7


def test_fraction_bounds() -> None:
    plate = patch(4, 4)
    assert len(random_plugging(plate, 0.0, "clustered", 0)) == 0
    assert len(random_plugging(plate, 1.0, "uniform", 0)) == 16
    with pytest.raises(ValueError):
        random_plugging(plate, 1.5, "uniform", 0)


def test_plugging_map_with_utf8_bom_loads(tmp_path: Path) -> None:
    """Spreadsheets save CSV with a byte-order mark before the header; it is not a typo."""
    path = write_case(tmp_path, "")
    (tmp_path / "maps" / "m.csv").write_bytes(b"\xef\xbb\xbfrow,column\r\n1,0\r\n4,3\r\n")
    plate = load_plate(path)
    rc = plate.lattice.ij_to_rowcol(plate.plugged_holes())
    assert sorted(map(tuple, rc.tolist())) == [(1, 0), (4, 3)]


def test_address_beyond_int64_is_a_one_line_error(tmp_path: Path) -> None:
    path = write_case(tmp_path, "row,column\n99999999999999999999,3\n")
    with pytest.raises(ConfigError) as err:
        load_plate(path)
    msg = str(err.value)
    assert "\n" not in msg and "line 2" in msg and "99999999999999999999" in msg
    assert "rows 0..5" in msg


def test_binary_plugging_map_is_a_one_line_error(tmp_path: Path) -> None:
    path = write_case(tmp_path, "")
    (tmp_path / "maps" / "m.csv").write_bytes(b"PK\x03\x04\x00\xff\xfe" * 20)
    with pytest.raises(ConfigError, match="m.csv: not a text file"):
        load_plate(path)
