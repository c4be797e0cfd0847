"""``tubeclimb evaluate RUN_DIR``: the metric table of a trained run on fixed episodes.

The model (best, final or last checkpoint) plays the task's fixed evaluation episodes
deterministically, masked when the agent is (an unmasked agent is scored as it acts, invalid
actions included). The task and agent are the ones stored in the run's ``config.yml``, so
editing a task file after training does not change the score. Results go to
``evaluation.json`` (summary, definitions, settings) and ``evaluation.csv`` (one row per
episode) in the run folder; ``--env OTHER`` writes ``evaluation_<OTHER>.json`` / ``.csv``
beside them instead. The model file is loaded without unpickling anything
(:mod:`tubeclimb.experiments.model_io`).

Every episode of a TubeClimb task also gets its **optimality gap** against the exact optimum of
its case (:mod:`tubeclimb.experiments.optima`, cached under ``runs/cache/optima``).
:func:`evaluate_planner` scores the search planners (``exact``, ``greedy``) on the same cases
with the same table: each plan is replayed through the environment, so its metrics are the
env's own; a case whose exact search ran out of budget is a failed episode with termination
reason ``budget_exhausted`` (no moves played, no gap), and so is a case whose cached optimum
took a larger search than the budget asked for. Its files go to
``runs/planners/<name>/<task>/``.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch as th
from sb3_contrib.common.maskable.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecEnv

from tubeclimb.config.agent import AgentConfig
from tubeclimb.config.base import ConfigError, runs_dir
from tubeclimb.experiments.callbacks import EPISODE_METRICS_KEY
from tubeclimb.experiments.checkpoint import read_checkpoint
from tubeclimb.experiments.envs import (
    DEFAULT_EVAL_EPISODES,
    EnvTarget,
    make_eval_env,
    resolve_env,
)
from tubeclimb.experiments.metrics import METRICS, summarize
from tubeclimb.experiments.model_io import load_model_file
from tubeclimb.experiments.optima import add_gaps, exact_optima
from tubeclimb.experiments.run_dir import RunDir
from tubeclimb.protocols import SEARCH_PLANNERS

MODEL_FILES = {
    "best": "best_model.zip",
    "final": "final_model.zip",
    "last": "the latest checkpoint",
}


@dataclass(frozen=True)
class Evaluation:
    """Per-episode rows and their summary (:data:`tubeclimb.experiments.metrics.METRICS`)."""

    summary: dict[str, float]
    episodes: list[dict[str, Any]]
    model_file: Path
    env_name: str
    saved_as: Path | None = None


def evaluate_run(
    run_dir: Path,
    episodes: int | None = None,
    which: str = "best",
    env: str | None = None,
    save: bool = True,
    optimality: bool = True,
    node_budget: int | None = None,
    time_budget: float | None = None,
) -> Evaluation:
    """Play ``episodes`` fixed cases (default: all of them) with the run's ``which`` model.

    ``optimality``: also compute (or read from the cache) each case's exact optimum and the
    episodes' optimality gap (off: the gap columns are absent and the summary's gap is NaN);
    ``node_budget`` / ``time_budget`` bound each exact search (default: the search module's).
    """
    th.set_num_threads(1)
    run = RunDir.open(Path(run_dir))
    _, cfg, target, _ = run.settings()
    if env is not None:
        target = resolve_env(env)
    else:  # the run's own task: the files it reads by path as they were at training
        run.check_inputs()
    model_file = _model_file(run, which)
    eval_env = make_eval_env(target)
    try:
        budgets = _budgets(node_budget, time_budget)
        return _evaluate(
            run, cfg, target, model_file, eval_env, episodes, which, env, save, optimality, budgets
        )
    finally:
        eval_env.close()


def _evaluate(
    run: RunDir,
    cfg: AgentConfig,
    target: EnvTarget,
    model_file: Path,
    eval_env: VecEnv,
    episodes: int | None,
    which: str,
    env: str | None,
    save: bool,
    optimality: bool = True,
    budgets: tuple[int, float] | None = None,
) -> Evaluation:
    n_cases = eval_env.get_attr("n_cases")[0]
    count = episodes if episodes is not None else (n_cases or DEFAULT_EVAL_EPISODES)
    if count <= 0:
        raise ConfigError(f"--episodes {count}: must be positive")
    if n_cases and count > n_cases:
        raise ConfigError(
            f"--episodes {count}: {target.name} has {n_cases} fixed evaluation episodes "
            "(raise evaluation.count in the task file for more)"
        )
    model = load_model_file(cfg, model_file, eval_env, target.name)
    rows: list[dict[str, Any]] = []

    def record(local: dict[str, Any], _: dict[str, Any]) -> None:
        if local["done"]:
            info = local["info"]
            row = {"episode": len(rows), **info.get(EPISODE_METRICS_KEY, {})}
            row.setdefault("success", bool(info.get("is_success", False)))
            row["return"] = float(info["episode"]["r"]) if "episode" in info else None
            rows.append(row)

    masked = cfg.uses_masking
    # sb3-contrib annotates its evaluation with MaskablePPO; it calls only predict(action_masks=)
    evaluate_policy(
        model,  # type: ignore[arg-type]
        eval_env,
        n_eval_episodes=count,
        callback=record,
        use_masking=masked,
        warn=False,
    )
    if n_cases and optimality:  # row i played fixed case i % n_cases (FixedEpisodes, one env)
        task_env = eval_env.envs[0].unwrapped  # type: ignore[attr-defined]  # a DummyVecEnv
        cases = task_env.evaluation_episodes()
        nodes, seconds = budgets or _budgets(None, None)
        specs = [cases[i % n_cases] for i in range(len(rows))]
        add_gaps(rows, exact_optima(task_env, specs, node_budget=nodes, time_budget=seconds))
    result = Evaluation(summarize(rows), rows, model_file, target.name)
    if save:
        stem = "evaluation" if env is None else f"evaluation_{target.name}"
        _save(run, result, which, masked, stem)
        result = Evaluation(
            result.summary, rows, model_file, target.name, run.path / f"{stem}.json"
        )
    return result


def _budgets(node_budget: int | None, time_budget: float | None) -> tuple[int, float]:
    """The exact search's (nodes, seconds): the given ones, else the search module's."""
    from tubeclimb.planners import search

    nodes = search.NODE_BUDGET if node_budget is None else int(node_budget)
    return nodes, search.TIME_BUDGET_S if time_budget is None else float(time_budget)


def _model_file(run: RunDir, which: str) -> Path:
    if which not in MODEL_FILES:
        raise ConfigError(f"--model {which}: must be one of {', '.join(MODEL_FILES)}")
    if which == "last":
        return read_checkpoint(run.checkpoints).model_file
    path = run.path / MODEL_FILES[which]
    if not path.is_file():
        raise ConfigError(f"{run.path}: no {which} model ({path.name} missing)")
    return path


def _save(run: RunDir, result: Evaluation, which: str, masked: bool, stem: str) -> None:
    settings = {"model": which, "model_file": str(result.model_file), "masked": masked}
    _write(run.path, result, settings, stem)


def _write(folder: Path, result: Evaluation, settings: dict[str, Any], stem: str) -> None:
    """``<stem>.json`` (summary, definitions, settings) and ``<stem>.csv`` (one row/episode)."""
    summary = {
        "env": result.env_name,
        **settings,
        "episodes": len(result.episodes),
        "metrics": result.summary,
        "definitions": METRICS,
    }
    (folder / f"{stem}.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    keys: list[str] = []
    for row in result.episodes:
        keys += [k for k in row if k not in keys]
    with (folder / f"{stem}.csv").open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys)
        writer.writeheader()
        writer.writerows(result.episodes)


#: The search planners :func:`evaluate_planner` knows.
PLANNERS = SEARCH_PLANNERS


def evaluate_planner(
    name: str,
    task: str,
    episodes: int | None = None,
    save: bool = True,
    node_budget: int | None = None,
    time_budget: float | None = None,
) -> Evaluation:
    """Play ``episodes`` fixed cases (default: all) of ``task`` with planner ``name``.

    The result has the type of :func:`evaluate_run`'s, rows with ``optimality_gap`` too; the
    budgets (default: :mod:`tubeclimb.planners.search`'s) bound each exact search.
    """
    from tubeclimb.env.gait_env import TubeClimbEnv
    from tubeclimb.env.search_model import SearchModel
    from tubeclimb.planners import search

    if name not in PLANNERS:
        raise ConfigError(f"--planner {name}: must be one of {', '.join(PLANNERS)}")
    target = resolve_env(task)
    env = target.make()
    if not isinstance(env.unwrapped, TubeClimbEnv):
        raise ConfigError(f"--env {task}: planners need a TubeClimb task")
    env = env.unwrapped
    cases = env.evaluation_episodes()
    count = len(cases) if episodes is None else episodes
    if not 0 < count <= len(cases):
        raise ConfigError(f"--episodes {count}: {target.name} has {len(cases)} fixed cases")
    specs = cases[:count]
    nodes, seconds = _budgets(node_budget, time_budget)
    budgets = {"node_budget": nodes, "time_budget": seconds}
    optima = exact_optima(env, specs, node_budget=nodes, time_budget=seconds)
    rows = []
    for index, (spec, opt) in enumerate(zip(specs, optima, strict=True)):
        if name == "exact":
            # An optimum cached by a search with a larger budget is not this search's result:
            # over this budget's nodes or seconds, the case is budget_exhausted here too.
            within = opt["expanded"] <= nodes and opt["seconds"] <= seconds
            solved = opt["status"] == search.OPTIMAL and within
            actions = opt["actions"] if solved else None
            status = opt["status"] if solved or opt["status"] != search.OPTIMAL else search.BUDGET
        else:
            actions = list(search.greedy_plan(SearchModel(env, spec)).actions)
            status = opt["status"]
        rows.append(_replay(env, index, actions, status))
    add_gaps(rows, optima)
    where = runs_dir() / "planners" / name / target.name
    result = Evaluation(summarize(rows), rows, where, target.name)
    if save:
        where.mkdir(parents=True, exist_ok=True)
        _write(where, result, {"planner": name, **budgets}, "evaluation")
        result = Evaluation(result.summary, rows, where, target.name, where / "evaluation.json")
    return result


def _replay(env: Any, index: int, actions: list[int] | None, status: str) -> dict[str, Any]:
    """The env's own episode metrics of a plan played on fixed case ``index``."""
    if actions is None:
        return {
            "episode": index,
            "success": False,
            "steps": 0,
            "invalid_actions": 0,
            "termination_reason": status,
            "return": None,
        }
    env.reset(options={"eval_index": index})
    total, info, done = 0.0, {}, False
    for action in actions:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
        if done:
            break
    if not done:  # a plan that stops early: the env has not ended the episode
        return {
            "episode": index,
            "success": False,
            "steps": len(actions),
            "termination_reason": "plan_ended",
            "return": total,
        }
    row = {"episode": index, **info[EPISODE_METRICS_KEY]}
    row["return"] = total
    return row
