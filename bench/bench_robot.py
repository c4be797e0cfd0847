"""Robot benchmark: stance check per call, analytic (single and batched) vs PyBullet; IK.

The gait environment checks ~10^3 candidate base positions per step, so the analytic checker
must be orders of magnitude cheaper per stance than the PyBullet reference it agrees with. All
figures are medians over repeats of the same stances, measured in one run, with the ratios
computed from them.

    python bench/bench_robot.py      # writes runs/bench/robot.json, prints a table (< 60 s)
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import median_time, write_report  # noqa: E402

from tubeclimb.geometry import to_world  # noqa: E402
from tubeclimb.robot import StanceChecker, leg_ik, load_robot  # noqa: E402
from tubeclimb.robot.pybullet_check import PyBulletStanceChecker  # noqa: E402

REPEATS = 7
N_STANCES = 200  # stances per timed repeat (single-call paths)
BATCH = 1000  # base positions per batched call (the env's hot path)
PITCH = 27.43  # mm, CPR1000


def stances(robot, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Feet around nominal within 1.1x three pitches, base jittered, any yaw (mm, rad)."""
    rng = np.random.default_rng(seed)
    ang = rng.uniform(0, 2 * np.pi, (n, 4))
    rad = 3 * PITCH * 1.1 * np.sqrt(rng.uniform(0, 1, (n, 4)))
    feet_b = robot.nominal_feet + np.stack([rad * np.cos(ang), rad * np.sin(ang)], -1)
    layout = rng.uniform(-300, 300, (n, 2))
    yaw = rng.uniform(-np.pi, np.pi, n)
    feet = to_world(feet_b, layout[:, None], yaw[:, None])
    return layout + rng.normal(0, 15.0, (n, 2)), yaw, feet


def main() -> dict[str, float | int | str]:
    start = time.perf_counter()
    robot = load_robot()
    base, yaw, feet = stances(robot, N_STANCES)
    checker = StanceChecker(robot)
    results: dict[str, float | int | str] = {
        "robot": robot.name,
        "stances_per_repeat": N_STANCES,
        "batch": BATCH,
        "repeats": REPEATS,
    }

    def analytic_single() -> None:
        for i in range(N_STANCES):
            checker.check(base[i], yaw[i], feet[i])

    def analytic_batched() -> None:
        checker.check(base, yaw, feet)

    # The env's pattern: one stance's feet, a batch of candidate base positions around it.
    rng = np.random.default_rng(1)
    cand = base[0] + rng.normal(0, 30.0, (BATCH, 2))

    def analytic_base_batch() -> None:
        checker.legs_ok(cand, yaw[0], feet[0])

    pb = PyBulletStanceChecker(robot)

    def pybullet_single() -> None:
        for i in range(N_STANCES):
            pb.check(base[i], yaw[i], feet[i])

    feet_b = robot.nominal_feet[0] + rng.normal(0, 40.0, (N_STANCES, 2))

    def ik_single() -> None:
        for f in feet_b:
            leg_ik(robot, 0, f)

    def ik_batched() -> None:
        leg_ik(robot, 0, feet_b)

    def pb_ik_single() -> None:
        pb.set_base([0.0, 0.0], 0.0)
        for f in feet_b:
            pb.solve_leg(0, f)

    try:
        t = {
            "analytic_single": median_time(analytic_single, REPEATS) / N_STANCES,
            "analytic_batched": median_time(analytic_batched, REPEATS) / N_STANCES,
            "analytic_base_batch": median_time(analytic_base_batch, REPEATS) / BATCH,
            "pybullet": median_time(pybullet_single, 3) / N_STANCES,
            "ik_analytic_single": median_time(ik_single, REPEATS) / N_STANCES,
            "ik_analytic_batched": median_time(ik_batched, REPEATS) / N_STANCES,
            "ik_pybullet": median_time(pb_ik_single, 3) / N_STANCES,
        }
    finally:
        pb.close()
    results["stance_us_analytic_single"] = t["analytic_single"] * 1e6
    results["stance_us_analytic_batched"] = t["analytic_batched"] * 1e6
    results["stance_us_analytic_base_batch"] = t["analytic_base_batch"] * 1e6
    results["stance_us_pybullet"] = t["pybullet"] * 1e6
    results["ratio_pybullet_over_analytic_single"] = t["pybullet"] / t["analytic_single"]
    results["ratio_pybullet_over_analytic_batched"] = t["pybullet"] / t["analytic_batched"]
    results["ik_us_analytic_single"] = t["ik_analytic_single"] * 1e6
    results["ik_us_analytic_batched"] = t["ik_analytic_batched"] * 1e6
    results["ik_us_pybullet"] = t["ik_pybullet"] * 1e6
    results["ratio_ik_pybullet_over_analytic_single"] = t["ik_pybullet"] / t["ik_analytic_single"]
    results["wall_s"] = time.perf_counter() - start
    print(
        "robot benchmark: microseconds per stance (or per IK), medians; batched = "
        f"{N_STANCES} stances in one call, base_batch = {BATCH} base positions, one stance"
    )
    write_report("robot", results)
    return results


if __name__ == "__main__":
    main()
