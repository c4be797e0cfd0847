"""YAML loading and validation with one-line errors.

Every user-facing config (plates, robots, tasks, agents) is a pydantic model derived from
:class:`StrictModel`: unknown keys are rejected and values are validated where they are
declared, so no module needs hand-written checks. :func:`load_model` turns both YAML syntax
errors and validation errors into a :class:`ConfigError` whose message is a single line naming
the file, the key and what is allowed; the CLI prints that line instead of a traceback.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

ModelT = TypeVar("ModelT", bound=BaseModel)

#: The repository root (the folder holding ``envs/`` and ``agents/``) when run from a checkout.
PROJECT_ROOT = Path(__file__).resolve().parents[2]


class ConfigError(ValueError):
    """A user mistake in a config file or a command-line override; its message is one line."""


class StrictModel(BaseModel):
    """Base of every config schema: unknown keys are errors, instances are immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


def resolve_path(path: str | Path, base_dir: Path | None = None) -> Path:
    """Resolve a config path: absolute, else relative to ``base_dir``, the cwd or the project."""
    candidate = Path(path)
    if candidate.is_absolute():
        return candidate
    for root in (base_dir, Path.cwd(), PROJECT_ROOT):
        if root is not None and (root / candidate).exists():
            return root / candidate
    return (base_dir or Path.cwd()) / candidate


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping with ``safe_load``; raise :class:`ConfigError` on any problem."""
    file = Path(path)
    if not file.is_file():
        raise ConfigError(f"{file}: file not found")
    try:
        data = yaml.safe_load(file.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{file}{where}: malformed YAML: {problem}") from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError(f"{file}: top level must be a mapping of keys, got {type(data).__name__}")
    return data


def format_validation_error(source: str, exc: ValidationError) -> str:
    """One line naming the source, the first offending key path and what is allowed."""
    err = exc.errors()[0]
    key = ".".join(str(part) for part in err.get("loc", ())) or "<top level>"
    msg = err.get("msg", "invalid value")
    if err.get("type") == "extra_forbidden":
        msg = "unknown key"
    value = err.get("input")
    shown = "" if err.get("type") in ("missing", "extra_forbidden") else f" (got {value!r})"
    if len(shown) > 80:
        shown = shown[:77] + "...)"
    more = len(exc.errors()) - 1
    tail = f" [+{more} more]" if more > 0 else ""
    return f"{source}: {key}: {msg}{shown}{tail}"


def validate(model: type[ModelT], data: dict[str, Any], source: str) -> ModelT:
    """Validate ``data`` against ``model``; a failure becomes a one-line :class:`ConfigError`."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(source, exc)) from None


def load_model(model: type[ModelT], path: str | Path) -> ModelT:
    """Load and validate one YAML file against ``model``."""
    return validate(model, load_yaml(path), str(path))


def runs_dir() -> Path:
    """Root of all outputs (run folders, caches, benchmarks): ``$TUBECLIMB_RUNS`` or ``runs/``."""
    import os

    return Path(os.environ.get("TUBECLIMB_RUNS", PROJECT_ROOT / "runs"))
