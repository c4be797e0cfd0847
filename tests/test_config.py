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
