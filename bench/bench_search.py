"""Exact planner (A*) time per case against the start-goal distance, square_patch.

Cases are drawn by the task's own sampler (seeded) and binned by distance; each is solved once
with the default budgets (:mod:`tubeclimb.planners.search`), and the medians per bin are
reported with how many cases were solved to optimality within the budget. The landability memo
is warm after the first cases, as it is in an evaluation of all fixed cases. Writes
``runs/bench/search.json``.
"""

from __future__ import annotations

import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import write_report  # noqa: E402

from tubeclimb.env import TubeClimbEnv  # noqa: E402
from tubeclimb.env.search_model import SearchModel  # noqa: E402
from tubeclimb.planners.search import OPTIMAL, exact_plan, greedy_plan  # noqa: E402

#: Distance bins (mm) and cases per bin.
BINS = ((110.0, 150.0), (150.0, 200.0), (200.0, 250.0), (250.0, 300.0))
PER_BIN = 3
NODE_BUDGET = 50_000
TIME_BUDGET_S = 20.0


def main() -> None:
    env = TubeClimbEnv("square_patch")
    rng = np.random.default_rng(2024)
    binned: dict[int, list] = {i: [] for i in range(len(BINS))}
    while any(len(v) < PER_BIN for v in binned.values()):
        spec, _ = env.world.sampler.sample(rng)
        model = SearchModel(env, spec)
        d = model.start_distance
        for i, (lo, hi) in enumerate(BINS):
            if lo <= d < hi and len(binned[i]) < PER_BIN and model.moves(model.start()):
                binned[i].append(model)
    results: dict[str, object] = {
        "node_budget": NODE_BUDGET,
        "time_budget_s": TIME_BUDGET_S,
        "per_bin": PER_BIN,
    }
    for i, (lo, hi) in enumerate(BINS):
        times, expanded, costs, greedy, solved = [], [], [], [], 0
        for model in binned[i]:
            r = exact_plan(model, NODE_BUDGET, TIME_BUDGET_S)
            times.append(r.seconds)
            expanded.append(r.expanded)
            if r.status == OPTIMAL:
                solved += 1
                costs.append(r.cost)
            g = greedy_plan(model)
            greedy.append(len(g.actions) if g.solved else None)
        tag = f"{int(lo)}-{int(hi)}mm"
        results[f"{tag}_median_s"] = statistics.median(times)
        results[f"{tag}_max_s"] = max(times)
        results[f"{tag}_median_expanded"] = float(statistics.median(expanded))
        results[f"{tag}_optimal"] = f"{solved}/{len(times)}"
        results[f"{tag}_optimal_moves"] = str(costs)
        results[f"{tag}_greedy_moves"] = str(greedy)
    write_report("search", results)


if __name__ == "__main__":
    main()
