"""Task YAML schema: every shipped task loads; mistakes give one-line errors naming the key."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from tubeclimb.config.base import PROJECT_ROOT, ConfigError
from tubeclimb.config.task import TaskConfig, load_task

TASKS = sorted((PROJECT_ROOT / "envs" / "tasks").glob("*.yaml"))


def test_expected_tasks_exist() -> None:
    names = {p.stem for p in TASKS}
    assert {"square_patch", "triangular_patch", "square_patch_plugged", "tiny", "sg_half"} <= names


@pytest.mark.parametrize("path", TASKS, ids=lambda p: p.stem)
def test_task_loads_and_name_matches_file(path: Path) -> None:
    task, base = load_task(path)
    assert isinstance(task, TaskConfig)
    assert task.name == path.stem
    assert base == path.parent


def _write(tmp_path: Path, data: dict) -> Path:
    out = tmp_path / "task.yaml"
    out.write_text(yaml.safe_dump(data), encoding="utf-8")
    return out


def _base() -> dict:
    return yaml.safe_load((PROJECT_ROOT / "envs" / "tasks" / "tiny.yaml").read_text())


def test_unknown_key_is_one_line_error(tmp_path: Path) -> None:
    data = _base()
    data["reward"]["progres_weight"] = 1.0
    with pytest.raises(ConfigError) as err:
        load_task(_write(tmp_path, data))
    msg = str(err.value)
    assert "\n" not in msg and "reward.progres_weight" in msg and "unknown key" in msg


def test_reversed_distance_range_rejected(tmp_path: Path) -> None:
    data = _base()
    data["start_goal"]["distance_mm"] = [90.0, 50.0]
    with pytest.raises(ConfigError, match="distance_mm"):
        load_task(_write(tmp_path, data))


def test_negative_penalty_rejected(tmp_path: Path) -> None:
    data = _base()
    data["reward"]["step_penalty"] = -0.1
    with pytest.raises(ConfigError, match="reward.step_penalty"):
        load_task(_write(tmp_path, data))
