"""Random inspection paths on a full sheet: how the whole planner does, policy against search.

An inspection engineer's path follows the tube rows: a polyline along the lattice's
nearest-neighbour directions, with corners where it changes row. :func:`random_paths` draws
such paths (1 to 3 m, at least two turns), each kept only when the nominal stance exists at
every 40 mm along it (no plugged hole, keep-out or plate edge under the nominal feet), so that a
failure says something about the planner, not about an impossible path.

:func:`run_paths` plans every path with the learned policy and the exact planner taking over
the legs the policy gives up (``tubeclimb plan --policy RUN --fallback exact``), and, unless
told not to, with the exact planner alone (``--planner exact``), and records per path: success,
foot moves, turns, legs taken over, planning time (s, and s per metre of path). The policy is
deterministic, so the policy alone reaches the same stances up to the first leg it gives up:
a path succeeds with the policy alone exactly when it succeeds with the fallback and no leg was
taken over. Results go to ``OUT/paths.jsonl`` (one line per path and planner, appended as they
finish, so a rerun continues) and ``OUT/summary.md`` (rewritten after every path).
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.run_dir import run_metadata

FloatArray = NDArray[np.float64]

#: Spacing (mm) of the points along a drawn path whose nominal stance must exist.
CHECK_STEP_MM = 40.0
#: Shortest segment of a drawn path, mm.
MIN_SEGMENT_MM = 250.0


@dataclass(frozen=True)
class PathCase:
    """One drawn path: its waypoints (K, 2) mm."""

    index: int
    points: FloatArray

    @property
    def length(self) -> float:
        """Length, mm."""
        return float(np.sum(np.hypot(*np.diff(self.points, axis=0).T)))


def random_paths(
    world: Any,
    count: int,
    seed: int,
    length_mm: tuple[float, float] = (1000.0, 3000.0),
    turns: tuple[int, int] = (2, 3),
) -> list[PathCase]:
    """``count`` lattice-aligned paths on the world's plate (see the module docstring)."""
    from tubeclimb.planners.turning import lattice_directions

    plate = world.plate
    lat = plate.lattice
    directions = lattice_directions(lat.a1, lat.a2)
    holes = plate.free_holes()
    rng = np.random.default_rng(seed)
    out: list[PathCase] = []
    samplers: dict[float, Any] = {}
    for _ in range(2000 * count):
        if len(out) == count:
            break
        n_turns = int(rng.integers(turns[0], turns[1] + 1))
        total = float(rng.uniform(*length_mm))
        parts = rng.dirichlet(np.ones(n_turns + 1))
        lengths = MIN_SEGMENT_MM + parts * (total - MIN_SEGMENT_MM * (n_turns + 1))
        if np.any(lengths < MIN_SEGMENT_MM):
            continue
        start = lat.to_xy(holes[int(rng.integers(len(holes)))]).astype(np.float64)
        k = int(rng.integers(len(directions)))
        points = [start]
        ok = True
        for n, seg in enumerate(lengths):
            if n > 0:  # a corner: any other direction but straight back
                choices = [
                    j
                    for j in range(len(directions))
                    if j != k
                    and abs(math.remainder(directions[j] - directions[k], math.tau))
                    < math.pi - 1e-6
                ]
                k = int(rng.choice(choices))
            yaw = float(directions[k])
            step = np.array([math.cos(yaw), math.sin(yaw)])
            end = points[-1] + seg * step
            sampler = samplers.get(yaw)
            if sampler is None:
                sampler = samplers[yaw] = world.at_heading(yaw).sampler
            m = max(1, math.ceil(seg / CHECK_STEP_MM))
            for t in np.arange(m + 1) / m:
                if sampler.nominal_holes(points[-1] + t * (end - points[-1]), plate) is None:
                    ok = False
                    break
            if not ok:
                break
            points.append(end)
        if ok:
            out.append(PathCase(len(out), np.array(points)))
    if len(out) < count:
        raise ConfigError(
            f"only {len(out)} of {count} paths of {length_mm[0]:.0f}-{length_mm[1]:.0f} mm fit "
            f"plate {plate.name!r} (nominal stance at every {CHECK_STEP_MM:.0f} mm)"
        )
    return out


def run_paths(
    plate: str,
    policy_dir: Path,
    out: Path,
    count: int = 20,
    seed: int = 0,
    exact: bool = True,
    progress: Callable[[str], None] = print,
    exact_count: int | None = None,
    max_leg_mm: float | None = None,
) -> list[dict[str, Any]]:
    """Plan ``count`` random paths on ``plate`` (see the module docstring); the records.

    ``exact_count``: plan only the first that many paths with the exact planner alone (it is
    slow on the numpy route near keep-outs); default all. ``max_leg_mm``: the split length of
    the policy's legs (default: its training task's longest distance).
    """
    from tubeclimb.mission.gait import SearchGait
    from tubeclimb.mission.policy import load_run_policy
    from tubeclimb.mission.route import Gait, PlanFailed, RoutePlanner, plate_config

    act, task = load_run_policy(policy_dir)
    cfg = plate_config(plate, None)
    gaits = {"policy+fallback": Gait(SearchGait("exact"), act, task, True)}
    if exact:
        gaits["exact"] = Gait(SearchGait("exact"), task=task)
    # The split length applies to the policy's legs; the exact planner keeps its own sub-legs.
    planners = {
        name: RoutePlanner(cfg, g, max_leg_mm if g.policy is not None else None)
        for name, g in gaits.items()
    }
    cases = random_paths(planners["policy+fallback"].env.task_world, count, seed)
    out.mkdir(parents=True, exist_ok=True)
    meta = {
        "plate": plate,
        "policy": str(policy_dir),
        "count": count,
        "seed": seed,
        "max_leg_mm": max_leg_mm,
    }
    meta_file = out / "meta.json"
    if meta_file.is_file():
        known = json.loads(meta_file.read_text(encoding="utf-8"))
        if {k: known.get(k) for k in meta} != meta:
            raise ConfigError(f"{out}: holds paths of other settings ({known}); use another --out")
    else:
        meta_file.write_text(
            json.dumps({**meta, **run_metadata(seed), "command": sys.argv}, indent=1) + "\n",
            encoding="utf-8",
        )
    file = out / "paths.jsonl"
    done = {(r["path"], r["planner"]) for r in _read(file)}
    for case in cases:
        for name, planner in planners.items():
            if (case.index, name) in done:
                continue
            if name == "exact" and exact_count is not None and case.index >= exact_count:
                continue
            started = time.perf_counter()
            record: dict[str, Any] = {
                "path": case.index,
                "planner": name,
                "waypoints": case.points.round(3).tolist(),
                "length_mm": case.length,
            }
            try:
                plan = planner.plan(case.points)
            except PlanFailed as exc:
                record.update(success=False, error=str(exc))
            else:
                route = plan.route
                assert route is not None
                record.update(
                    success=True,
                    foot_moves=plan.summary.foot_moves,
                    turns=len(route.turns),
                    legs=len(route.legs),
                    fallback_legs=route.legs_taken_over,
                    planning_s=route.planning_seconds,
                )
            record["wall_s"] = time.perf_counter() - started
            with file.open("a", encoding="utf-8") as fh:
                fh.write(json.dumps(record) + "\n")
            summary = summary_table(_read(file), plate, policy_dir)
            (out / "summary.md").write_text(summary, encoding="utf-8")  # so far
            verdict = "ok" if record["success"] else "failed"
            progress(
                f"path {case.index + 1}/{len(cases)} ({case.length:.0f} mm) {name}: {verdict} "
                f"in {record['wall_s']:.1f} s"
            )
    records = _read(file)
    (out / "summary.md").write_text(summary_table(records, plate, policy_dir), encoding="utf-8")
    return records


def summary_table(records: list[dict[str, Any]], plate: str, policy_dir: Path) -> str:
    """The Markdown summary of :func:`run_paths`' records."""
    fb = {r["path"]: r for r in records if r["planner"] == "policy+fallback"}
    ex = {r["path"]: r for r in records if r["planner"] == "exact"}
    n = len(fb)
    alone = sum(r["success"] and r["fallback_legs"] == 0 for r in fb.values())
    ok = [r for r in fb.values() if r["success"]]
    metres = sum(r["length_mm"] for r in ok) / 1000.0
    lines = [
        f"Random inspection paths on `{plate}`, policy `{policy_dir}` ({n} paths, "
        f"{_mean([r['length_mm'] for r in fb.values()]) / 1000:.2f} m on average; "
        "units: mm, s).",
        "",
        "| planner | success | foot moves (successes) | legs taken over by exact | "
        "planning s per m |",
        "|---|---|---|---|---|",
        f"| learned policy alone | {alone}/{n} | | | |",
        f"| policy + exact fallback | {len(ok)}/{n} | {_mean([r['foot_moves'] for r in ok]):.1f}"
        f" | {sum(r['fallback_legs'] for r in ok)} of {sum(r['legs'] for r in ok)} | "
        f"{sum(r['planning_s'] for r in ok) / max(metres, 1e-9):.1f} |",
    ]
    if ex:
        eok = [r for r in ex.values() if r["success"]]
        em = sum(r["length_mm"] for r in eok) / 1000.0
        lines.append(
            f"| exact planner alone | {len(eok)}/{len(ex)} | "
            f"{_mean([r['foot_moves'] for r in eok]):.1f} | | "
            f"{sum(r['planning_s'] for r in eok) / max(em, 1e-9):.1f} |"
        )
        both = [p for p in fb if fb[p]["success"] and p in ex and ex[p]["success"]]
        if both:
            ratio = _mean([fb[p]["foot_moves"] / ex[p]["foot_moves"] for p in both])
            lines += [
                "",
                f"On the {len(both)} paths both solved, the policy's plans take {ratio:.3f} "
                "times the exact planner's foot moves (mean of per-path ratios; the exact "
                "planner's sub-legs are each optimal, so its total bounds the optimum from above).",
            ]
    return "\n".join(lines) + "\n"


def _mean(values: list[float]) -> float:
    return float(np.mean(values)) if values else math.nan


def _read(file: Path) -> list[dict[str, Any]]:
    if not file.is_file():
        return []
    return [json.loads(line) for line in file.read_text(encoding="utf-8").splitlines() if line]
