"""Helpers of the run-folder and checkpoint tests: short ``tiny`` runs through the CLI."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from tubeclimb.cli import main

#: Small and frequent: 3 evaluations and 3 checkpoints in a 300-step run.
FAST_TINY = [
    "learning_starts=50",
    "replay_size=2000",
    "batch_size=32",
    "eval_freq=100",
    "checkpoint_freq=100",
    "learning_rate=2e-3",
]


def tiny_argv(seed: int, timesteps: int, *extra: str) -> list[str]:
    argv = [
        "train",
        "--env",
        "tiny",
        "--seed",
        str(seed),
        "--timesteps",
        str(timesteps),
        "--no-progress",
    ]
    return argv + [f"--set={pair}" for pair in FAST_TINY] + list(extra)


def run_cli(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    status = main(argv)
    return status, capsys.readouterr().err


def one_line(err: str) -> bool:
    """One line on stderr, from the program, without a traceback."""
    return err.count("\n") == 1 and err.startswith("tubeclimb") and "Traceback" not in err


def cli_process(argv: list[str], root: Path) -> subprocess.Popen[str]:
    env = {**os.environ, "TUBECLIMB_RUNS": str(root), "OMP_NUM_THREADS": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "tubeclimb.cli", *argv],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def read_manifest(run: Path) -> dict:
    return json.loads((run / "checkpoints" / "manifest.json").read_text())


def wait_for(condition: Callable[[], bool], proc: subprocess.Popen[str], limit: float) -> None:
    deadline = time.monotonic() + limit
    while not condition():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def monitor_lengths(run: Path) -> list[int]:
    lines = (run / "0.monitor.csv").read_text().splitlines()[2:]
    return [int(line.split(",")[1]) for line in lines]


def copy_run(trained: Path, root: Path) -> Path:
    run = root / "md3qn" / "tiny_0"
    shutil.copytree(trained, run)
    return run
