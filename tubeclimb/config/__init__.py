"""Config schemas (pydantic) for every YAML file; the loader turns mistakes into one line."""

from tubeclimb.config.base import (
    ConfigError,
    StrictModel,
    load_model,
    load_yaml,
    read_text,
    resolve_path,
    runs_dir,
    safe_load,
    validate,
)

__all__ = [
    "ConfigError",
    "StrictModel",
    "load_model",
    "load_yaml",
    "read_text",
    "resolve_path",
    "runs_dir",
    "safe_load",
    "validate",
]
