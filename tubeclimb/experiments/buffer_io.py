"""Replay buffers on disk as plain arrays plus JSON, so that loading one executes no code.

SB3's ``save_replay_buffer`` pickles the whole object: a crafted file runs arbitrary code on
``--resume``, and the file holds every preallocated row (160 MB for a 200-step run). Here the
buffer's per-row arrays (every ``numpy`` array in its ``__dict__`` whose first axis is the
capacity: SB3's observations, actions, rewards, dones, timeouts, and the project's legs and
next-state masks of :mod:`tubeclimb.agents.buffers`) are written filled part only, in an
``.npz`` read back with ``allow_pickle=False``; position, fill flag and array layout go to JSON.
Loading fills a freshly built buffer of the same class, after checking every name, dtype and
shape, so a truncated or foreign file is a one-line error instead of a silently wrong buffer.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.buffers import ReplayBuffer

from tubeclimb.config.base import ConfigError

ARRAYS_FILE = "replay_buffer.npz"
META_FILE = "replay_buffer.json"


def filled_rows(buffer: ReplayBuffer) -> int:
    """Rows holding transitions: all of them once the ring has wrapped, else up to ``pos``."""
    return int(buffer.buffer_size if buffer.full else buffer.pos)


def row_arrays(buffer: ReplayBuffer) -> dict[str, np.ndarray]:
    """The buffer's per-row arrays by attribute name (the arrays themselves, not copies)."""
    return {
        name: value
        for name, value in vars(buffer).items()
        if isinstance(value, np.ndarray)
        and value.ndim >= 1
        and value.shape[0] == buffer.buffer_size
    }


def save_buffer(buffer: ReplayBuffer, folder: Path, step: int) -> list[Path]:
    """Write :data:`ARRAYS_FILE` and :data:`META_FILE` into ``folder``; returns both paths."""
    rows = filled_rows(buffer)
    arrays = {name: value[:rows] for name, value in row_arrays(buffer).items()}
    for name, value in arrays.items():
        if value.dtype == object:
            raise TypeError(f"replay buffer array {name!r} holds Python objects")
    with (folder / ARRAYS_FILE).open("wb") as handle:
        np.savez(handle, **arrays)  # type: ignore[arg-type]
    meta = {
        "class": type(buffer).__qualname__,
        "step": int(step),
        "buffer_size": int(buffer.buffer_size),
        "n_envs": int(buffer.n_envs),
        "pos": int(buffer.pos),
        "full": bool(buffer.full),
        "rows": rows,
        "arrays": {name: [str(v.dtype), list(v.shape[1:])] for name, v in arrays.items()},
    }
    (folder / META_FILE).write_text(json.dumps(meta, indent=1), encoding="utf-8")
    return [folder / ARRAYS_FILE, folder / META_FILE]


def read_buffer_meta(folder: Path) -> dict[str, Any]:
    """The JSON part; a missing or malformed file is a one-line error."""
    path = folder / META_FILE
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ConfigError(f"{path}: unreadable replay buffer description ({_why(exc)})") from None
    if not isinstance(meta, dict) or not {"class", "step", "pos", "full", "rows"} <= set(meta):
        raise ConfigError(f"{path}: not a replay buffer description")
    return meta


def load_buffer(buffer: ReplayBuffer, folder: Path, step: int) -> None:
    """Fill ``buffer`` (freshly built, same class and capacity) from ``folder``.

    ``step`` is the checkpoint's step count, which the buffer's own record must repeat.
    """
    meta = read_buffer_meta(folder)
    path = folder / ARRAYS_FILE
    expected = row_arrays(buffer)
    problem = _meta_mismatch(meta, buffer, step)
    if problem:
        raise ConfigError(f"{folder / META_FILE}: {problem}")
    rows = int(meta["rows"])
    try:
        with np.load(path, allow_pickle=False) as data:
            if set(data.files) != set(expected):
                raise ConfigError(
                    f"{path}: arrays {sorted(data.files)} do not match the buffer's "
                    f"{sorted(expected)}"
                )
            for name, target in expected.items():
                value = data[name]
                if value.dtype != target.dtype or value.shape != (rows, *target.shape[1:]):
                    raise ConfigError(
                        f"{path}: array {name!r} is {value.dtype}{list(value.shape)}, expected "
                        f"{target.dtype}{[rows, *target.shape[1:]]}"
                    )
                target[:rows] = value
    except ConfigError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: unreadable replay buffer ({_why(exc)})") from None
    buffer.pos = int(meta["pos"])
    buffer.full = bool(meta["full"])


def _meta_mismatch(meta: dict[str, Any], buffer: ReplayBuffer, step: int) -> str:
    if meta["class"] != type(buffer).__qualname__:
        return f"a {meta['class']}, the agent uses a {type(buffer).__qualname__}"
    if int(meta["step"]) != int(step):
        return f"buffer of step {meta['step']}, checkpoint of step {step}"
    if meta.get("buffer_size") != buffer.buffer_size or meta.get("n_envs") != buffer.n_envs:
        return (
            f"capacity {meta.get('buffer_size')} x {meta.get('n_envs')} envs, the agent's "
            f"{buffer.buffer_size} x {buffer.n_envs}"
        )
    rows, pos, full = int(meta["rows"]), int(meta["pos"]), bool(meta["full"])
    if not 0 <= pos < buffer.buffer_size or rows != (buffer.buffer_size if full else pos):
        return f"inconsistent position {pos} / rows {rows} / full {full}"
    return ""


def _why(exc: BaseException) -> str:
    return str(exc).splitlines()[0] if str(exc) else type(exc).__name__
