"""Shared fixtures of the agent tests: one torch thread, the toy masked environment."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
import torch as th

sys.path.insert(0, str(Path(__file__).parent))

from toy_env import ToyMaskedEnv  # noqa: E402

th.set_num_threads(1)


@pytest.fixture
def toy_env() -> ToyMaskedEnv:
    """A fresh small toy environment (6 actions, observation of size 22)."""
    return ToyMaskedEnv(size=5, n_blocked=3, max_steps=20)
