"""Helpers shared by the plan tests (imported by name: pytest puts this folder on the path)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tubeclimb.cli import main
from tubeclimb.mission.io import load_plan
from tubeclimb.mission.schema import Plan
from tubeclimb.mission.validate import validate_plan


def plan_exact(plate_file: Path, path: str, out: Path, capsys: pytest.CaptureFixture) -> Plan:
    """``tubeclimb plan --planner exact`` of ``path``: written, loaded back, validated clean."""
    code = main(
        ["plan", "--plate", str(plate_file), "--path", path, "--planner", "exact"]
        + [
            "--out",
            str(out),
        ]
    )
    assert code == 0, capsys.readouterr().err
    plan = load_plan(out)
    assert validate_plan(plan).ok
    return plan
