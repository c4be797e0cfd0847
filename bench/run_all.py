"""Run every ``bench/bench_*.py`` and keep their JSON results for comparison over time.

Each benchmark writes ``runs/bench/<name>.json`` itself (medians over repeats, ratios measured
in the same run). This driver runs them one after another in fresh processes with one
torch/BLAS thread, then copies the results it wrote into
``runs/bench/history/<UTC time>_<commit>/`` and prints a one-line status per benchmark, so a
later run can be diffed against an earlier one.
"""

from __future__ import annotations

import datetime as dt
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from tubeclimb.config.base import runs_dir


def git_commit(repo: Path) -> str:
    """The short commit of the checkout (``unknown`` outside git), for the history folder name."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=repo, capture_output=True, text=True
        )
        return out.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def main(argv: list[str]) -> int:
    here = Path(__file__).resolve().parent
    wanted = set(argv)
    scripts = sorted(p for p in here.glob("bench_*.py") if not wanted or p.stem[6:] in wanted)
    env = dict(os.environ, OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    out_dir = runs_dir() / "bench"
    out_dir.mkdir(parents=True, exist_ok=True)
    failed = []
    started = time.time()
    for script in scripts:
        print(f"== {script.name}", flush=True)
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, str(script)], env=env)
        took = time.perf_counter() - start
        status = "ok" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
        print(f"== {script.name}: {status} in {took:.1f} s", flush=True)
        if proc.returncode != 0:
            failed.append(script.name)
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    history = out_dir / "history" / f"{stamp}_{git_commit(here.parent)}"
    history.mkdir(parents=True, exist_ok=True)
    # Only what this run wrote: a partial run must not file older results under its commit.
    for result in out_dir.glob("*.json"):
        if result.stat().st_mtime >= started:
            shutil.copy2(result, history / result.name)
    print(f"results: {out_dir}/*.json (copied to {history})")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
