"""Environment throughput: random masked actions on the default task, one process.

Modes, each the median over repeats of steps/s (resets included, as in training):

- ``memo``: the default environment (landability memo on, warming up as it runs);
- ``memo_warm``: the same after the memo has seen the episodes once (a second pass over the
  same seeds: the regime of a policy that has settled on its gaits);
- ``no_memo``: every mask computed from scratch (the cold cost of one step);
- ``pybullet``: ``verify_with_pybullet``, every landing and base motion re-checked in PyBullet.

Writes runs/bench/env.json. ``--task NAME`` measures another task (e.g. ``cpr1000_hot_legs``,
whose keep-out zones send states near them through the numpy geometry) into
runs/bench/env_NAME.json. Run with OMP_NUM_THREADS=1.
"""

from __future__ import annotations

import os
import random
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_report  # noqa: E402

from tubeclimb.env import TubeClimbEnv  # noqa: E402


def run(env: TubeClimbEnv, steps: int, seed: int) -> tuple[float, int]:
    """Steps/s of ``steps`` random masked steps from episode seed ``seed``; and episodes.

    As in training, only the first reset is seeded; the action is uniform among the valid
    ones, drawn by a seeded ``random.Random`` (numpy's ``Generator.choice`` alone costs 10 us,
    a tenth of a step: the harness should not weigh on what it measures).
    """
    rng = random.Random(seed)
    env.reset(seed=seed)
    episodes = 0
    start = time.perf_counter()
    for _ in range(steps):
        valid = np.flatnonzero(env.action_masks())
        _, _, term, trunc, _ = env.step(int(valid[rng.randrange(len(valid))]))
        if term or trunc:
            episodes += 1
            env.reset()
    return steps / (time.perf_counter() - start), episodes


def median_rate(env: TubeClimbEnv, steps: int, seeds: list[int]) -> tuple[float, int]:
    rates, eps = [], 0
    for seed in seeds:
        rate, n = run(env, steps, seed)
        rates.append(rate)
        eps += n
    return statistics.median(rates), eps


def main(argv: list[str]) -> None:
    task = argv[argv.index("--task") + 1] if "--task" in argv else None
    results: dict[str, object] = {}
    env = TubeClimbEnv(task)
    results["task"] = env.task.name
    results["n_actions"] = env.n_actions
    seeds = [11, 12, 13]
    env.oracle.memo.clear()
    env.oracle.hits = env.oracle.misses = 0
    rate, eps = median_rate(env, 1500, seeds)
    results["memo_steps_per_s"] = rate
    results["memo_hit_rate"] = env.oracle.hits / max(env.oracle.hits + env.oracle.misses, 1)
    results["episodes_per_repeat"] = eps / len(seeds)
    env.oracle.hits = env.oracle.misses = 0
    results["memo_warm_steps_per_s"], _ = median_rate(env, 1500, seeds)
    results["memo_warm_hit_rate"] = env.oracle.hits / max(env.oracle.hits + env.oracle.misses, 1)
    results["memo_entries"] = len(env.oracle.memo)

    cold = TubeClimbEnv(task, mask_cache=False)
    results["no_memo_steps_per_s"], _ = median_rate(cold, 600, seeds)

    pb = TubeClimbEnv(task, verify_with_pybullet=True, mask_cache=False)
    results["pybullet_steps_per_s"], _ = median_rate(pb, 60, seeds)
    results["pybullet_over_no_memo"] = (
        results["pybullet_steps_per_s"] / results["no_memo_steps_per_s"]
    )  # type: ignore[operator]
    results["target_steps_per_s"] = 5000
    write_report("env" if task is None else f"env_{task}", results)


if __name__ == "__main__":
    main(sys.argv[1:])
