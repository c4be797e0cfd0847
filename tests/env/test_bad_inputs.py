"""Every config-level mistake is one line on stderr, exit status 2, and leaves no file behind.

Each case is a copy of the CI task (``envs/tasks/tiny.yaml``) with one bad value, or an agent
override, given to ``tubeclimb train`` as a user would. The expected message fragments are
written from the mistake itself (the key and the value the user typed), not taken from the
code's output; and the runs folder must stay empty: no run folder, no workspace cache.
"""

from __future__ import annotations

import copy
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import torch
import yaml

from tubeclimb import cli
from tubeclimb.config.base import PROJECT_ROOT

TINY = yaml.safe_load((PROJECT_ROOT / "envs" / "tasks" / "tiny.yaml").read_text(encoding="utf-8"))


def _set(path: str, value: Any) -> Callable[[dict], None]:
    """A mutation putting ``value`` at the dotted key ``path`` of a task mapping."""

    def mutate(data: dict) -> None:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node[part]
        node[last] = value

    return mutate


def _tiny_pitch(pitch: float, hole: float) -> Callable[[dict], None]:
    def mutate(data: dict) -> None:
        data["plate"]["lattice"]["pitch"] = pitch
        data["plate"]["hole_diameter"] = hole
        data["plate"].pop("tube_od")

    return mutate


def _plugging_map(tmp_path: Path, csv: bytes) -> Callable[[dict], None]:
    (tmp_path / "map.csv").write_bytes(csv)
    return _set("plate.plugging", {"kind": "map", "csv": str(tmp_path / "map.csv")})


#: name -> (mutation of tiny.yaml, fragments the one-line message must contain)
TASK_CASES: dict[str, tuple[Callable[..., Any], tuple[str, ...]]] = {
    "outline_too_small": (
        lambda tmp: _set("plate.outline", {"kind": "patch", "rows": 5, "columns": 5}),
        ("plate.outline", "stance"),
    ),
    "pitch_inf": (
        lambda tmp: _set("plate.lattice.pitch", float("inf")),
        ("plate.lattice.pitch", "inf", "finite"),
    ),
    "pitch_2mm": (lambda tmp: _tiny_pitch(2.0, 1.0), ("plate.hole_diameter", "1 mm", "toe")),
    "pitch_beyond_reach": (
        lambda tmp: _tiny_pitch(400.0, 100.0),
        ("plate.lattice.pitch", "400 mm", "allowed"),
    ),
    "yaw_nan": (lambda tmp: _set("base_yaw_rad", float("nan")), ("base_yaw_rad", "nan")),
    "start_region_off_plate": (
        lambda tmp: _set("start_goal.start_region", [5000.0, 5000.0, 5100.0, 5100.0]),
        ("start_goal.start_region", "5000", "allowed"),
    ),
    "plugging_row_beyond_int64": (
        lambda tmp: _plugging_map(tmp, b"row,column\n99999999999999999999,3\n"),
        ("map.csv", "line 2", "99999999999999999999", "rows 0..19"),
    ),
    "success_tolerance_inf": (
        lambda tmp: _set("termination.success_tolerance_mm", float("inf")),
        ("termination.success_tolerance_mm", "inf"),
    ),
    "step_penalty_inf": (
        lambda tmp: _set("reward.step_penalty", float("inf")),
        ("reward.step_penalty", "inf"),
    ),
    "progress_weight_1e308": (
        lambda tmp: _set("reward.progress_weight", 1e308),
        ("reward.progress_weight", "1e+308", "1000"),
    ),
    "inline_plate_negative_pitch": (
        lambda tmp: _set("plate.lattice.pitch", -27.43),
        ("plate.lattice.pitch", "-27.43"),
    ),
    "evaluation_case_off_plate": (
        lambda tmp: _set("evaluation.episodes", [{"start": [300.0, 260.0], "goal": [9e3, 260.0]}]),
        ("evaluation.episodes.0.goal", "9000", "allowed"),
    ),
    "evaluation_seed_negative": (
        lambda tmp: _set("evaluation.seed", -1),
        ("evaluation.seed", "-1"),
    ),
    "boolean_for_a_number": (
        lambda tmp: _set("termination.max_steps", True),
        ("termination.max_steps", "boolean"),
    ),
}


def _train(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    status = cli.main(["train", "--agent", "md3qn", "--timesteps", "100", "--no-progress", *args])
    return status, capsys.readouterr().err


def _assert_one_line_error(status: int, err: str, fragments: tuple[str, ...]) -> None:
    assert status == 2
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("tubeclimb: error: ") and "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


@pytest.fixture()
def runs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """An empty runs folder (run folders and the workspace cache go there)."""
    root = tmp_path / "runs"
    root.mkdir()
    monkeypatch.setenv("TUBECLIMB_RUNS", str(root))
    return root


@pytest.mark.parametrize("name", sorted(TASK_CASES))
def test_bad_task_value_is_one_line_and_writes_nothing(
    name: str, tmp_path: Path, runs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    make_mutation, fragments = TASK_CASES[name]
    data = copy.deepcopy(TINY)
    make_mutation(tmp_path)(data)
    task = tmp_path / "task.yaml"
    task.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    status, err = _train(["--env", str(task)], capsys)
    _assert_one_line_error(status, err, fragments)
    # The message starts with the file holding the mistake: the task, or the map it names.
    assert err.startswith(f"tubeclimb: error: {tmp_path}/")
    assert ("map.csv" in fragments) or err.startswith(f"tubeclimb: error: {task}: ")
    assert "plate.str" not in err
    assert list(runs.rglob("*")) == []


def test_duplicate_key_in_task_is_one_line(
    tmp_path: Path, runs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = (PROJECT_ROOT / "envs" / "tasks" / "tiny.yaml").read_text(encoding="utf-8")
    lines = text.splitlines()
    first = next(k for k, line in enumerate(lines, start=1) if line.startswith("base_yaw_rad:"))
    task = tmp_path / "task.yaml"
    task.write_text(text + "base_yaw_rad: 0.5\n", encoding="utf-8")
    status, err = _train(["--env", str(task)], capsys)
    _assert_one_line_error(
        status, err, ("duplicate key 'base_yaw_rad'", f"line {len(lines) + 1}", f"line {first}")
    )
    assert list(runs.rglob("*")) == []


OVERRIDE_CASES = {
    "device=foo": ("device", "'foo'"),
    "learning_rate=true": ("learning_rate", "boolean"),
    "learning_rate=.nan": ("learning_rate", "nan"),
    "net_arch=[64, true]": ("net_arch", "boolean"),
}
if not torch.cuda.is_available():
    OVERRIDE_CASES["device=cuda"] = ("device", "'cuda'", "CUDA is not available")


@pytest.mark.parametrize("override", sorted(OVERRIDE_CASES))
def test_bad_override_is_one_line_and_writes_nothing(
    override: str, runs: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, err = _train(["--env", "tiny", "--set", override], capsys)
    _assert_one_line_error(status, err, OVERRIDE_CASES[override])
    assert list(runs.rglob("*")) == []


def test_binary_task_file_through_the_command(tmp_path: Path, runs: Path) -> None:
    """The installed command itself: one line on stderr, exit 2, no traceback."""
    task = tmp_path / "task.bin"
    task.write_bytes(bytes(range(256)) * 8)
    script = "import sys; from tubeclimb.cli import main; sys.exit(main(sys.argv[1:]))"
    done = subprocess.run(
        [sys.executable, "-c", script, "train", "--env", str(task), "--timesteps", "100"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert str(task) in done.stderr and "not a text file" in done.stderr
    assert list(runs.rglob("*")) == []


def test_plugging_map_with_bom_trains_the_task_it_names(tmp_path: Path, runs: Path) -> None:
    """The BOM case the other way round: the task loads and its plate holds the plugged hole."""
    from tubeclimb.config.task import load_task
    from tubeclimb.plate import build_plate

    data = copy.deepcopy(TINY)
    _plugging_map(tmp_path, "row,column\n3,4\n".encode("utf-8-sig"))(data)
    path = tmp_path / "task.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    task, base = load_task(path)
    plate = build_plate(task.plate, base)  # type: ignore[arg-type]
    assert plate.lattice.ij_to_rowcol(plate.plugged_holes()).tolist() == [[3, 4]]
