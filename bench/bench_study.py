"""Ablation worker throughput: runs per hour of one tiny study, local process pool against Ray.

The same four-run study (``tiny``, md3qn, 150 steps, no held-out tasks) runs twice from an
empty folder on each engine with two workers: a process pool (spawned workers, one torch
thread each) and a local Ray started by ``run_study`` with ``num_cpus=2``. Runs per hour
include each engine's start-up (process spawn and imports, Ray's own start), which is what a
short study pays; for long runs both tend to the per-run training time. The machine is shared,
so the load average at start and end is recorded beside the figures. Writes
``runs/bench/study.json``.
"""

from __future__ import annotations

import os
import shutil
import sys
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_report  # noqa: E402

from tubeclimb.config.base import runs_dir  # noqa: E402
from tubeclimb.experiments.study import run_study  # noqa: E402

RUNS = 4
WORKERS = 2
STUDY = {
    "name": "bench_study",
    "description": "ablation throughput benchmark",
    "agents": [
        {
            "name": "md3qn",
            "set": {
                "learning_starts": 50,
                "eval_freq": 75,
                "checkpoint_freq": 75,
                "replay_size": 2000,
            },
        }
    ],
    "tasks": ["tiny"],
    "seeds": list(range(RUNS)),
    "budgets": {"default": 150},
    "eval_episodes": 5,
}


def one(backend: str, folder: Path, study: Path) -> float:
    """Seconds of one study from an empty folder."""
    shutil.rmtree(folder, ignore_errors=True)
    start = time.perf_counter()
    result = run_study(
        study,
        folder,
        workers=WORKERS,
        backend=backend,  # type: ignore[arg-type]
        progress=False,
    )
    took = time.perf_counter() - start
    if result.failed or len(result.outcomes) != RUNS:
        raise SystemExit(f"{backend}: {result.failed or result.outcomes}")
    return took


def main() -> None:
    base = runs_dir() / "bench" / "study"
    base.mkdir(parents=True, exist_ok=True)
    study = base / "study.yaml"
    study.write_text(yaml.safe_dump(STUDY, sort_keys=False), encoding="utf-8")
    load_start = os.getloadavg()
    local = one("local", base / "local", study)
    ray = one("ray", base / "ray", study)
    load_end = os.getloadavg()
    write_report(
        "study",
        {
            "runs": RUNS,
            "workers": WORKERS,
            "timesteps_per_run": STUDY["budgets"]["default"],
            "local_seconds": local,
            "ray_seconds": ray,
            "local_runs_per_hour": RUNS * 3600.0 / local,
            "ray_runs_per_hour": RUNS * 3600.0 / ray,
            "ray_over_local_time": ray / local,
            "load_average_1min_start": load_start[0],
            "load_average_1min_end": load_end[0],
        },
    )


if __name__ == "__main__":
    main()
