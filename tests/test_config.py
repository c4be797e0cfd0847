"""The config loader turns every user mistake into one line naming the file and the key."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import Field

from tubeclimb.config import ConfigError, StrictModel, load_model


class Inner(StrictModel):
    pitch: float = Field(gt=0, description="hole pitch, mm")


class Outer(StrictModel):
    name: str
    lattice: Inner


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plate.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_valid_file_loads(tmp_path: Path) -> None:
    cfg = load_model(Outer, write(tmp_path, "name: a\nlattice:\n  pitch: 27.43\n"))
    assert cfg.lattice.pitch == pytest.approx(27.43)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: a\nlattice:\n  pitch: -1\n", "lattice.pitch: Input should be greater than 0"),
        ("name: a\nlattice:\n  pitch: 1\n  pich: 2\n", "lattice.pich: unknown key"),
        ("name: a\n", "lattice: Field required"),
        ("name: [a\n", "malformed YAML"),
        ("- 1\n- 2\n", "top level must be a mapping"),
    ],
)
def test_mistakes_give_one_line_naming_file_and_key(
    tmp_path: Path, text: str, expected: str
) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_model(Outer, path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    assert expected in message


def test_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="nowhere.yaml: file not found"):
        load_model(Outer, tmp_path / "nowhere.yaml")


class Numbers(StrictModel):
    rate: float = 1.0
    count: int = 1
    pair: tuple[float, float] = (0.0, 0.0)
    widths: list[int] = Field(default_factory=list)
    flag: bool = False
    maybe: float | None = None


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("rate: .inf\n", "rate"),
        ("rate: -.inf\n", "rate"),
        ("rate: .nan\n", "rate"),
        ("pair: [1.0, .nan]\n", "pair.1"),
        ("maybe: .inf\n", "maybe"),
    ],
)
def test_non_finite_numbers_are_rejected(tmp_path: Path, text: str, key: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_model(Numbers, write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message and f": {key}: " in message and "finite" in message


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ("rate: true\n", "rate"),
        ("count: false\n", "count"),
        ("pair: [1.0, true]\n", "pair"),
        ("widths: [64, true]\n", "widths"),
        ("maybe: true\n", "maybe"),
    ],
)
def test_a_boolean_is_not_a_number(tmp_path: Path, text: str, key: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_model(Numbers, write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message and f": {key}: a boolean is not a number" in message


def test_booleans_and_numbers_where_declared_still_load(tmp_path: Path) -> None:
    cfg = load_model(Numbers, write(tmp_path, "rate: 1e-3\ncount: 3\nflag: true\nmaybe: 2\n"))
    assert (cfg.rate, cfg.count, cfg.flag, cfg.maybe) == (0.001, 3, True, 2.0)


@pytest.mark.parametrize(
    ("text", "line"),
    [
        ("name: a\nlattice:\n  pitch: 1\nname: b\n", 4),
        ("name: a\nlattice:\n  pitch: 1\n  pitch: 2\n", 4),
        ("name: a\nlattice: {pitch: 1, pitch: 2}\n", 2),
    ],
)
def test_duplicate_keys_are_rejected(tmp_path: Path, text: str, line: int) -> None:
    with pytest.raises(ConfigError) as info:
        load_model(Outer, write(tmp_path, text))
    message = str(info.value)
    assert "\n" not in message and "duplicate key" in message and f"(line {line}," in message


def test_yaml_with_utf8_bom_loads(tmp_path: Path) -> None:
    path = tmp_path / "plate.yaml"
    path.write_bytes(b"\xef\xbb\xbfname: a\nlattice:\n  pitch: 27.43\n")
    assert load_model(Outer, path).name == "a"


@pytest.mark.parametrize(
    "data", [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", b"name: \xff\xfe\n"], ids=["nul", "latin"]
)
def test_binary_file_is_a_one_line_error(tmp_path: Path, data: bytes) -> None:
    path = tmp_path / "task.yaml"
    path.write_bytes(data)
    with pytest.raises(ConfigError) as info:
        load_model(Outer, path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: not a")
