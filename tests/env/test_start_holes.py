"""Explicit start holes in a task's evaluation cases: used as given, or a one-line error."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from tubeclimb.config.base import PROJECT_ROOT, ConfigError
from tubeclimb.env import TubeClimbEnv

LEGS = ("lf", "rf", "rb", "lb")


def _task_with_cases(tmp_path: Path, feet: dict[str, list[int]], plugged: list[list[int]]) -> Path:
    """The tiny task with one explicit evaluation case, its plate plugged from a CSV map."""
    task = yaml.safe_load((PROJECT_ROOT / "envs" / "tasks" / "tiny.yaml").read_text())
    task["robot"] = str(PROJECT_ROOT / "envs" / "robots" / "spibot.yaml")
    csv = tmp_path / "plugs.csv"
    csv.write_text("row,column\n" + "".join(f"{r},{c}\n" for r, c in plugged))
    task["plate"]["plugging"] = {"kind": "map", "csv": str(csv)}
    reference = TubeClimbEnv("tiny").evaluation_episodes()[0]
    task["evaluation"] = {
        "episodes": [
            {
                "start": [float(v) for v in reference.start_base],
                "goal": [float(v) for v in reference.goal],
                "feet": feet,
            }
        ]
    }
    path = tmp_path / "explicit.yaml"
    path.write_text(yaml.safe_dump(task))
    return path


def _reference_rowcol() -> dict[str, list[int]]:
    env = TubeClimbEnv("tiny")
    spec = env.evaluation_episodes()[0]
    rowcol = env.lattice.ij_to_rowcol(spec.feet_ij)
    return {leg: [int(r), int(c)] for leg, (r, c) in zip(LEGS, rowcol, strict=True)}


def test_explicit_start_holes_are_used_as_given(tmp_path: Path) -> None:
    feet = _reference_rowcol()
    env = TubeClimbEnv(_task_with_cases(tmp_path, feet, plugged=[[0, 0]]))
    spec = env.evaluation_episodes()[0]
    got = env.lattice.ij_to_rowcol(spec.feet_ij)
    assert [list(map(int, rc)) for rc in got] == [feet[leg] for leg in LEGS]


def test_start_hole_on_a_plugged_hole_is_one_line_naming_file_and_key(tmp_path: Path) -> None:
    feet = _reference_rowcol()
    path = _task_with_cases(tmp_path, feet, plugged=[feet["rb"]])
    env = TubeClimbEnv(path)
    with pytest.raises(ConfigError) as info:
        env.evaluation_episodes()
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    row, col = feet["rb"]
    assert f"evaluation.episodes.0.feet.rb: hole (row {row}, column {col})" in message
    assert "is plugged" in message and "a foot needs a free hole" in message


def test_two_feet_in_one_hole_is_refused(tmp_path: Path) -> None:
    feet = _reference_rowcol()
    feet["rf"] = feet["lf"]
    env = TubeClimbEnv(_task_with_cases(tmp_path, feet, plugged=[[0, 0]]))
    with pytest.raises(ConfigError, match=r"feet: two feet share a hole"):
        env.evaluation_episodes()


def test_three_feet_is_a_schema_error(tmp_path: Path) -> None:
    feet = _reference_rowcol()
    del feet["lb"]
    with pytest.raises(ConfigError, match=r"evaluation\.episodes\.0.*missing: \['lb'\]"):
        TubeClimbEnv(_task_with_cases(tmp_path, feet, plugged=[[0, 0]]))
