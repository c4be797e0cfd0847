"""Plan files: the committed schema, round trips, and one-line errors for malformed files."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import pytest

from tubeclimb.cli import main
from tubeclimb.config.base import ConfigError
from tubeclimb.mission.io import load_plan, save_plan
from tubeclimb.mission.schema import SCHEMA_PATH, Plan, plan_json_schema


def test_committed_schema_is_the_models() -> None:
    committed = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
    assert committed == plan_json_schema()


def test_schema_states_units() -> None:
    defs = plan_json_schema()["$defs"]
    assert "mm" in defs["Pose"]["properties"]["x"]["description"]
    assert "rad" in defs["Pose"]["properties"]["yaw"]["description"]
    assert "rad" in defs["LegJoints"]["properties"]["hip"]["description"]


def test_round_trip(clean_plan: Plan, tmp_path: Path) -> None:
    path = save_plan(clean_plan, tmp_path / "p.json")
    assert load_plan(path) == clean_plan


def _write(tmp_path: Path, data: Any, name: str = "plan.json") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def _one_line_error(path: Path) -> str:
    with pytest.raises(ConfigError) as info:
        load_plan(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(str(path))
    return message


def test_bad_json(tmp_path: Path) -> None:
    assert "not valid JSON" in _one_line_error(_write(tmp_path, '{"schema_version": 1,'))


def test_missing_field(clean_dict: dict, tmp_path: Path) -> None:
    del clean_dict["events"][0]["to_hole"]
    message = _one_line_error(_write(tmp_path, clean_dict))
    assert "events.0.foot_swing.to_hole" in message and "required" in message


def test_wrong_type_names_the_field(clean_dict: dict, tmp_path: Path) -> None:
    clean_dict["start"]["pose"]["yaw"] = "north"
    assert "start.pose.yaw" in _one_line_error(_write(tmp_path, clean_dict))


@pytest.mark.parametrize("version", [2, "1", None])
def test_wrong_version(clean_dict: dict, tmp_path: Path, version: Any) -> None:
    if version is None:
        del clean_dict["schema_version"]
    else:
        clean_dict["schema_version"] = version
    assert "schema_version" in _one_line_error(_write(tmp_path, clean_dict))


def test_not_an_object(tmp_path: Path) -> None:
    assert "JSON object" in _one_line_error(_write(tmp_path, "[1, 2]"))


def test_cli_malformed_is_one_line_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = _write(tmp_path, "{oops")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err


def test_loading_never_unpickles(
    clean_plan: Plan, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A pickle is rejected as bad JSON, and a clean load never reaches pickle at all."""
    path = tmp_path / "evil.json"
    path.write_bytes(pickle.dumps({"schema_version": 1}))
    with pytest.raises(ConfigError):
        load_plan(path)

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("pickle used while loading a plan")

    for name in ("load", "loads", "Unpickler"):
        monkeypatch.setattr(pickle, name, refuse)
    assert load_plan(save_plan(clean_plan, tmp_path / "p.json")) == clean_plan
