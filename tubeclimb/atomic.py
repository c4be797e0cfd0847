"""Atomic file writes that several processes may race on (caches shared by parallel runs).

A writer saves to a temporary sibling, then renames it over the target: a reader never sees
half a file. The temporary name is unique per process and call, so two processes building the
same cache entry at once (two trainings started together, study workers) do not rename each
other's file away; the last rename wins, and both wrote the same content.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path


def temp_sibling(path: str | Path) -> Path:
    """A unique temporary path beside ``path`` with the same suffix (``np.savez`` keeps it)."""
    target = Path(path)
    return target.with_name(f".{target.stem}.{os.getpid()}.{uuid.uuid4().hex[:8]}{target.suffix}")
