"""Shared helpers for the benchmark scripts: repeat-and-median timing and the JSON report.

Machines here are noisy, so every figure is a median over repeats, and comparisons are ratios
measured in the same process run; nothing here asserts a time.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tubeclimb.config.base import runs_dir


def median_time(fn: Callable[[], Any], repeats: int = 7, number: int = 1) -> float:
    """Median over ``repeats`` of the wall time per call (s) of ``number`` calls of ``fn``."""
    fn()  # warm-up: imports, caches, JIT-free but allocation-heavy first calls
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - start) / number)
    return statistics.median(samples)


def machine_info() -> dict[str, Any]:
    """Enough about the machine to tell two result files apart."""
    return {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def write_report(name: str, results: dict[str, Any]) -> Path:
    """Write ``runs/bench/<name>.json`` with the machine info and print a compact table."""
    out = runs_dir() / "bench" / f"{name}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    payload = {"benchmark": name, "machine": machine_info(), "results": results}
    out.write_text(json.dumps(payload, indent=2, sort_keys=True), encoding="utf-8")
    width = max((len(k) for k in results), default=10)
    for key, value in results.items():
        shown = f"{value:.4g}" if isinstance(value, float) else value
        print(f"  {key:<{width}}  {shown}")
    print(f"  -> {out}")
    return out
