"""Fixtures of the experiment tests: the toy masked env as a gymnasium id, a private runs root."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch as th

sys.path.insert(0, str(Path(__file__).parent))

th.set_num_threads(1)

import experiments_helpers  # noqa: E402,F401  (registers the toy env id)


@pytest.fixture
def runs_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Run folders go to a temporary directory (``$TUBECLIMB_RUNS``)."""
    root = tmp_path / "runs"
    monkeypatch.setenv("TUBECLIMB_RUNS", str(root))
    return root
