"""Plate benchmark: full-sheet load time, and neighbourhood queries on a patch vs a full sheet.

The gait environment queries the plate in its inner loop, so a query must cost the same on a
256-hole training patch and on a 9,000-hole SG sheet. This script measures both in one run and
reports the full/patch ratio (about 1 means the cost does not grow with the hole count).

    python bench/bench_plate.py      # writes runs/bench/plate.json, prints a table (< 30 s)
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import median_time, write_report  # noqa: E402

from tubeclimb.plate import TubePlate, load_plate  # noqa: E402

REPEATS = 7
CALLS = 1000  # query calls per timed repeat
PATCH, FULL = "cpr1000_patch", "cpr1000_full"


def query_points(plate: TubePlate, n: int, seed: int = 0) -> np.ndarray:
    """Points near random holes of the plate (mm): where a foot or base actually queries."""
    rng = np.random.default_rng(seed)
    holes = plate.all_holes_xy()
    pick = holes[rng.integers(0, len(holes), size=n)]
    return pick + rng.uniform(-0.5, 0.5, size=(n, 2)) * plate.lattice.pitch


def query(plate: TubePlate, what: str) -> Callable[[], None]:
    """A closure running CALLS queries of one kind on ``plate``."""
    pts = query_points(plate, CALLS)
    radius = 4 * plate.lattice.pitch
    ij = plate.lattice.nearest_ij(pts)

    def holes_within() -> None:
        for xy in pts:
            plate.holes_within(xy, radius)

    def nearest_hole() -> None:
        for xy in pts:
            plate.nearest_hole(xy)

    def is_free_batch() -> None:
        plate.is_free(ij)

    return {
        "holes_within": holes_within,
        "nearest_hole": nearest_hole,
        "is_free_batch": is_free_batch,
    }[what]


def main() -> dict[str, float | int | str]:
    start = time.perf_counter()
    plates = {"patch": load_plate(PATCH), "full": load_plate(FULL)}
    results: dict[str, float | int | str] = {
        "patch_plate": PATCH,
        "patch_holes": plates["patch"].n_holes,
        "full_plate": FULL,
        "full_holes": plates["full"].n_holes,
        "query_radius_pitches": 4,
        "calls_per_repeat": CALLS,
        "repeats": REPEATS,
    }
    for key, name in (("patch", PATCH), ("full", FULL), ("ap1000_hot", "ap1000_hot")):
        results[f"load_ms_{key}"] = median_time(lambda n=name: load_plate(n), REPEATS) * 1e3
    results["ap1000_hot_holes"] = load_plate("ap1000_hot").n_holes
    for what in ("holes_within", "nearest_hole", "is_free_batch"):
        for key, plate in plates.items():
            results[f"{what}_us_{key}"] = median_time(query(plate, what), REPEATS) / CALLS * 1e6
        results[f"{what}_ratio_full_over_patch"] = (
            results[f"{what}_us_full"] / results[f"{what}_us_patch"]
        )  # type: ignore[operator]
    results["wall_s"] = time.perf_counter() - start
    print(
        f"plate benchmark: {PATCH} ({results['patch_holes']} holes) vs {FULL} "
        f"({results['full_holes']} holes); load in ms, queries in us per call "
        f"(is_free: per lattice point in a batch of {CALLS})"
    )
    write_report("plate", results)
    return results


if __name__ == "__main__":
    main()
