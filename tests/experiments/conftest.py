"""Fixtures of the experiment tests: the toy masked env as a gymnasium id, private runs roots,
one short trained ``tiny`` run."""

from __future__ import annotations

import os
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


@pytest.fixture(scope="session")
def shared_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Workspace caches shared by every run root of the session (a fresh one costs ~25 s),
    seeded with a copy of the caches of ``$TUBECLIMB_RUNS`` (files keyed by the hash of the
    robot and lattice they were computed for, so any copy is valid)."""
    import shutil

    from tubeclimb.config.base import runs_dir

    cache = tmp_path_factory.mktemp("cache")
    for file in (runs_dir() / "cache").glob("*.npz"):
        shutil.copy2(file, cache / file.name)
    return cache


@pytest.fixture
def root(tmp_path: Path, shared_cache: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """``$TUBECLIMB_RUNS`` for this test, its cache the session's."""
    path = tmp_path / "runs"
    path.mkdir()
    (path / "cache").symlink_to(shared_cache, target_is_directory=True)
    monkeypatch.setenv("TUBECLIMB_RUNS", str(path))
    return path


@pytest.fixture(scope="session")
def trained(tmp_path_factory: pytest.TempPathFactory, shared_cache: Path) -> Path:
    """A 300-step tiny run (3 evaluations, checkpoint at 300), to copy and damage."""
    from tiny_runs import tiny_argv

    from tubeclimb.cli import main

    runs = tmp_path_factory.mktemp("trained")
    (runs / "cache").symlink_to(shared_cache, target_is_directory=True)
    old = os.environ.get("TUBECLIMB_RUNS")
    os.environ["TUBECLIMB_RUNS"] = str(runs)
    try:
        assert main(tiny_argv(0, 300)) == 0
    finally:
        if old is None:
            del os.environ["TUBECLIMB_RUNS"]
        else:
            os.environ["TUBECLIMB_RUNS"] = old
    return runs / "md3qn" / "tiny_0"
