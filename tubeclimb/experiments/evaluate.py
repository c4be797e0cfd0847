"""``tubeclimb evaluate RUN_DIR``: the metric table of a trained run on fixed episodes.

The model (best, final or last checkpoint) plays the task's fixed evaluation episodes
deterministically, masked when the agent is (an unmasked agent is scored as it acts, invalid
actions included). The task and agent are the ones stored in the run's ``config.yml``, so
editing a task file after training does not change the score. Results go to
``evaluation.json`` (summary, definitions, settings) and ``evaluation.csv`` (one row per
episode) in the run folder; ``--env OTHER`` writes ``evaluation_<OTHER>.json`` / ``.csv``
beside them instead. The model file is loaded without unpickling anything
(:mod:`tubeclimb.experiments.model_io`).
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
from tubeclimb.config.base import ConfigError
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
from tubeclimb.experiments.run_dir import RunDir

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
) -> Evaluation:
    """Play ``episodes`` fixed cases (default: all of them) with the run's ``which`` model."""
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
        return _evaluate(run, cfg, target, model_file, eval_env, episodes, which, env, save)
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
        eval_env, n_eval_episodes=count, callback=record, use_masking=masked, warn=False
    )
    result = Evaluation(summarize(rows), rows, model_file, target.name)
    if save:
        stem = "evaluation" if env is None else f"evaluation_{target.name}"
        _save(run, result, which, masked, stem)
        result = Evaluation(result.summary, rows, model_file, target.name,
                            run.path / f"{stem}.json")
    return result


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
    summary = {
        "env": result.env_name,
        "model": which,
        "model_file": str(result.model_file),
        "episodes": len(result.episodes),
        "masked": masked,
        "metrics": result.summary,
        "definitions": METRICS,
    }
    (run.path / f"{stem}.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    keys: list[str] = []
    for row in result.episodes:
        keys += [k for k in row if k not in keys]
    with (run.path / f"{stem}.csv").open("w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys)
        writer.writeheader()
        writer.writerows(result.episodes)
