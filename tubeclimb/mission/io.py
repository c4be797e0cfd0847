"""Reading and writing plan files: JSON only, and one-line errors naming the file and field.

``json.loads`` builds dicts, lists, strings and numbers and nothing else, and the pydantic
model accepts only those: no path from a plan file leads to ``pickle`` or to importing code.
"""

from __future__ import annotations

import json
from pathlib import Path

from tubeclimb.config.base import ConfigError, validate
from tubeclimb.mission.schema import SCHEMA_VERSION, Plan


def load_plan(path: str | Path) -> Plan:
    """Parse and validate a plan file; any problem raises a one-line :class:`ConfigError`."""
    shown = str(path)
    file = Path(path)
    if not file.is_file():
        raise ConfigError(f"{shown}: plan file not found")
    try:
        text = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(
            f"{shown}: cannot read the plan as UTF-8 text ({exc.__class__.__name__})"
        ) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(
            f"{shown}: not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}"
        ) from None
    if not isinstance(data, dict):
        raise ConfigError(f"{shown}: <top level>: a plan is a JSON object")
    version = data.get("schema_version")
    if version != SCHEMA_VERSION:
        got = "missing" if "schema_version" not in data else f"got {version!r}"
        raise ConfigError(
            f"{shown}: schema_version: this tubeclimb reads plan version {SCHEMA_VERSION} ({got})"
        )
    return validate(Plan, data, shown)


def plan_text(plan: Plan) -> str:
    """The plan as the JSON text written to files."""
    return json.dumps(plan.model_dump(mode="json"), indent=1) + "\n"


def save_plan(plan: Plan, path: str | Path) -> Path:
    """Write ``plan`` as JSON; written to a sibling temporary file first, so no half file."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(plan_text(plan), encoding="utf-8")
    tmp.replace(out)
    return out
