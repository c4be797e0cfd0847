"""YAML loading and validation with one-line errors.

Every user-facing config (plates, robots, tasks, agents) is a pydantic model derived from
:class:`StrictModel`: unknown keys are rejected and values are validated where they are
declared, so no module needs hand-written checks. :func:`load_model` turns both YAML syntax
errors and validation errors into a :class:`ConfigError` whose message is a single line naming
the file, the key and what is allowed; the CLI prints that line instead of a traceback.

Three rules hold for every schema, because each silently produced a wrong run before:

- numbers are finite (``.inf`` made every episode a success, ``.nan`` a workspace from NaN);
- a boolean is not a number (``learning_rate: true`` became 1.0);
- a key appears once per mapping (YAML lets the last duplicate win without a word).
"""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError, model_validator
from pydantic_core import PydanticCustomError
from yaml.constructor import ConstructorError

ModelT = TypeVar("ModelT", bound=BaseModel)

#: The repository root (the folder holding ``envs/`` and ``agents/``) when run from a checkout.
PROJECT_ROOT = Path(__file__).resolve().parents[2]

#: Union members tagged with a name in angle brackets are left out of error key paths, so
#: ``plate: {lattice: {pitch: -1}}`` reports ``plate.lattice.pitch``, not ``plate.<inline>...``.
TRANSPARENT_TAG_PREFIX = "<"
#: Error type of a boolean given for a number (raised by the model, reported at the field).
BOOL_NOT_NUMBER = "bool_not_number"


class ConfigError(ValueError):
    """A user mistake in a config file or a command-line override; its message is one line."""


def _is_numeric(annotation: Any) -> bool:
    """Whether a value for ``annotation`` may be a bare number but never a boolean."""
    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _is_numeric(typing.get_args(annotation)[0])
    if origin in (typing.Union, types.UnionType):
        members = typing.get_args(annotation)
        return bool not in members and any(_is_numeric(m) for m in members)
    return annotation in (int, float)


def _bool_where_number(annotation: Any, value: Any) -> bool:
    """Whether ``value`` holds a boolean where ``annotation`` asks for a number (nested in
    tuples, lists and dict values too)."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return _bool_where_number(args[0], value)
    if isinstance(value, bool):
        return _is_numeric(annotation)
    if origin in (typing.Union, types.UnionType):
        return any(_bool_where_number(member, value) for member in args if member is not type(None))
    if origin in (tuple, list, set, frozenset) and isinstance(value, list | tuple):
        if origin is tuple and args and args[-1] is not Ellipsis:
            return any(_bool_where_number(a, v) for a, v in zip(args, value, strict=False))
        item = args[0] if args else Any
        return any(_bool_where_number(item, v) for v in value)
    if origin is dict and isinstance(value, dict) and len(args) == 2:
        return any(_bool_where_number(args[1], v) for v in value.values())
    return False


class StrictModel(BaseModel):
    """Base of every config schema: unknown keys are errors, instances are immutable, numbers
    are finite and never booleans."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False
    )

    @model_validator(mode="before")
    @classmethod
    def _no_bool_for_numbers(cls, data: Any) -> Any:
        """pydantic reads ``true`` as 1 for int and float fields; in a config that is always a
        mistake (a flag given to a number), so it is rejected by each field's declared type.
        (A model-level check: a per-field one would clash with the ``kind`` discriminators.)"""
        if not isinstance(data, dict):
            return data
        for name, field in cls.model_fields.items():
            key = field.alias or name
            if key in data and _bool_where_number(field.annotation, data[key]):
                raise PydanticCustomError(
                    BOOL_NOT_NUMBER,
                    "a boolean is not a number (allowed: a finite number)",
                    {"key": key, "value": data[key]},
                )
        return data


class UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that rejects a key given twice in one mapping.

    Plain YAML keeps the last duplicate, so a task file that sets ``base_yaw_rad`` twice runs
    with whichever came last; here that is a syntax error with its line.
    """

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict[Any, Any]:
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen: dict[Any, yaml.Node] = {}
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=deep)
                try:
                    duplicate = key in seen
                except TypeError:  # an unhashable key: SafeLoader reports it below
                    continue
                if duplicate:
                    first = seen[key].start_mark.line + 1
                    raise ConstructorError(
                        None,
                        None,
                        f"duplicate key {key!r} (first given on line {first}; allowed: each key "
                        "once per mapping)",
                        key_node.start_mark,
                    )
                seen[key] = key_node
        return super().construct_mapping(node, deep=deep)


def safe_load(text: str) -> Any:
    """``yaml.safe_load`` with :class:`UniqueKeyLoader`: the one YAML reader of the project."""
    return yaml.load(text, Loader=UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass


def resolve_path(path: str | Path, base_dir: Path | None = None) -> Path:
    """Resolve a config path: absolute, else relative to ``base_dir``, the cwd or the project."""
    candidate = Path(path)
    if candidate.is_absolute():
        return candidate
    for root in (base_dir, Path.cwd(), PROJECT_ROOT):
        if root is not None and (root / candidate).exists():
            return root / candidate
    return (base_dir or Path.cwd()) / candidate


def read_text(path: str | Path, what: str = "file") -> str:
    """A config file's text as UTF-8 (a leading byte-order mark, as spreadsheets and some
    editors write, is dropped); a binary or unreadable file is a one-line :class:`ConfigError`.
    """
    file = Path(path)
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise ConfigError(f"{file}: cannot read {what}: {exc.strerror or exc}") from None
    if b"\x00" in data:
        raise ConfigError(
            f"{file}: not a text file (it holds NUL bytes; allowed: a UTF-8 text {what})"
        )
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{file}: not a UTF-8 text file (byte 0x{data[exc.start]:02x} at "
            f"offset {exc.start}; allowed: a UTF-8 text {what})"
        ) from None


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping with :func:`safe_load`; raise :class:`ConfigError` on any problem."""
    file = Path(path)
    if not file.is_file():
        raise ConfigError(f"{file}: file not found")
    text = read_text(file, "YAML file")
    try:
        data = safe_load(text)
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


def _key_path(loc: tuple[Any, ...]) -> str:
    parts = [
        str(p) for p in loc if not (isinstance(p, str) and p.startswith(TRANSPARENT_TAG_PREFIX))
    ]
    return ".".join(parts) or "<top level>"


def format_validation_error(source: str, exc: ValidationError) -> str:
    """One line naming the source, the first offending key path and what is allowed."""
    err = exc.errors()[0]
    loc = tuple(err.get("loc", ()))
    if err.get("type") == BOOL_NOT_NUMBER:  # raised by the model: point at the field itself
        ctx = err.get("ctx") or {}
        loc, err = (*loc, ctx.get("key", "?")), {**err, "input": ctx.get("value")}
    key = _key_path(loc)
    # pydantic prefixes the messages of our own validators with "Value error, ".
    msg = str(err.get("msg", "invalid value")).replace("\n", " ").removeprefix("Value error, ")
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
