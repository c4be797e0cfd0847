"""``tubeclimb tune``: a small, resumable hyperparameter search, so that a baseline is fair.

RL-Zoo style (``rl_zoo3 train -optimize``), cut to what a comparison needs:

- **Search**: Optuna's TPE sampler over an agent's :data:`SEARCH_SPACES` entry. The first trial
  of a new study is the agent file's own values (enqueued), so the study itself compares the
  default with what it finds, on the same budget and seed. TPE starts after
  :data:`N_STARTUP_TRIALS` trials (random ones, seeded); with a dozen trials TPE can do little
  more than that, and the docs say so.
- **Trial**: an ordinary ``tubeclimb train`` run (its own run folder under
  ``STUDY_DIR/runs/trial_NNN/``) with the trial's values as ``--set`` overrides, the same seed
  for every trial, then ``tubeclimb evaluate`` of the final model on the task's fixed
  evaluation cases. Periodic evaluations and checkpoints are switched off (a trial is scored
  once, at the end of its budget).
- **Objective**: the success rate, with the overall score as tie-break. Optuna needs one
  number, so the score enters as ``TIE_BREAK * tanh(score / SCORE_SCALE) / n_cases``: it is
  below half a case, so it never outranks one more success, and ``tanh`` keeps its order.
- **Storage**: Optuna's journal file ``STUDY_DIR/study.journal`` (a text file, no database
  server), so a rerun with a larger ``--trials`` continues the same study: ``--trials N`` is
  the number of finished trials wanted in total. A trial killed or interrupted half-way is run
  again with the same values. ``STUDY_DIR/study.json`` fixes agent, task, budget and seed: a
  rerun that changes them is a one-line :class:`ConfigError` (it would mix budgets).
- **Records**: ``STUDY_DIR/trials/trial_NNN.json`` per finished trial (values, resolved agent
  config, metrics, wall time) and ``STUDY_DIR/trials.md``, the table of all of them, made by
  :func:`trials_table` from those files; :func:`write_doc_table` puts the same table into a
  Markdown document between :data:`DOC_BEGIN` and :data:`DOC_END` (both, and the reading of
  the records, in :mod:`tubeclimb.experiments.tune_records`).
"""

from __future__ import annotations

import json
import math
import shlex
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from tubeclimb.config.agent import agent_path, load_agent_config
from tubeclimb.config.base import ConfigError, runs_dir
from tubeclimb.experiments.tune_records import (
    DOC_BEGIN,
    DOC_END,
    TABLE_COLUMNS,
    best_trial,
    read_trials,
    trials_table,
    write_doc_table,
)

#: The records and tables live in :mod:`tubeclimb.experiments.tune_records`; re-exported.
__all__ = [
    "DOC_BEGIN",
    "DOC_END",
    "JOURNAL_FILE",
    "N_STARTUP_TRIALS",
    "SCORE_SCALE",
    "SEARCH_SPACES",
    "STUDY_FILE",
    "TABLE_COLUMNS",
    "TIE_BREAK",
    "SearchSpace",
    "StudySettings",
    "best_trial",
    "default_study_dir",
    "maskable_ppo_space",
    "objective_value",
    "read_trials",
    "run_trial",
    "trials_table",
    "tune",
    "write_doc_table",
]

#: Seeded random trials before TPE models the results (Optuna's default is 10).
N_STARTUP_TRIALS = 5
#: Scale of the overall score (an episode return) in the tie-break term.
SCORE_SCALE = 10.0
#: Largest tie-break, in cases: under half a case, so it never outranks one more success.
TIE_BREAK = 0.45
STUDY_FILE = "study.json"
JOURNAL_FILE = "study.journal"

#: A search space: draws one trial's values (config keys of the agent's schema).
SearchSpace = Callable[[Any], dict[str, Any]]


def maskable_ppo_space(trial: Any) -> dict[str, Any]:
    """MaskablePPO: learning rate, rollout length, entropy bonus and minibatch size.

    The ranges hold the agent file's values (3e-4, 1024, 0.01, 64) so that the default is a
    point of the space; ``n_epochs``, ``gae_lambda`` and the clip range stay as RL Zoo's
    defaults, since a dozen trials cannot tell more than four dimensions apart.
    """
    return {
        "learning_rate": trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True),
        "n_steps": trial.suggest_categorical("n_steps", [256, 512, 1024, 2048]),
        "ent_coef": trial.suggest_categorical("ent_coef", [0.0, 0.001, 0.01, 0.03]),
        "batch_size": trial.suggest_categorical("batch_size", [32, 64, 128]),
    }


#: Algorithm (the config's ``algo``) -> its search space.
SEARCH_SPACES: dict[str, SearchSpace] = {"maskable_ppo": maskable_ppo_space}


@dataclass(frozen=True)
class StudySettings:
    """What every trial of a study shares; fixed when the study is created."""

    agent: str
    env: str
    timesteps: int
    seed: int
    sampler_seed: int
    #: ``--set`` values every trial shares (the space's values come after them).
    fixed: tuple[str, ...] = ()
    #: The resolved agent config without the searched keys (checked when a study resumes).
    fixed_config: dict[str, Any] | None = None

    def as_dict(self) -> dict[str, Any]:
        return {
            "agent": self.agent,
            "env": self.env,
            "timesteps": self.timesteps,
            "seed": self.seed,
            "sampler_seed": self.sampler_seed,
            "set": list(self.fixed),
            "fixed_config": self.fixed_config,
        }


def objective_value(success_rate: float, overall_score: float, n_cases: int) -> float:
    """One number that orders trials by success rate, then overall score (module docstring)."""
    success = 0.0 if math.isnan(success_rate) else success_rate
    score = 0.0 if math.isnan(overall_score) else overall_score
    return success + TIE_BREAK * math.tanh(score / SCORE_SCALE) / max(n_cases, 1)


def default_study_dir(agent: str, env: str) -> Path:
    """``$TUBECLIMB_RUNS/tune/<agent>_<env>``."""
    return runs_dir() / "tune" / f"{Path(agent).stem}_{Path(env).stem}"


def tune(
    agent: str,
    env: str,
    trials: int,
    timesteps: int,
    study_dir: Path,
    seed: int = 0,
    sampler_seed: int = 0,
    space: SearchSpace | None = None,
    overrides: list[str] | None = None,
    log: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the study in ``study_dir`` until it holds ``trials`` finished trials; returns the
    records of all of them (a study already that large runs nothing). ``overrides``: ``--set``
    values of every trial (the default trial too), e.g. a shorter rollout on a small task."""
    import optuna
    from optuna.storages.journal import JournalFileBackend

    from tubeclimb.experiments.envs import resolve_env
    from tubeclimb.experiments.train import check_seed, with_budget

    say = log or (lambda text: print(text, file=sys.stderr))
    if trials <= 0:
        raise ConfigError(f"--trials {trials}: must be positive")
    check_seed(seed)
    # Every input is checked (one-line errors) before the study folder is written.
    cfg = with_budget(load_agent_config(agent, overrides), timesteps)
    algo = cfg.algo
    if space is None:
        if algo not in SEARCH_SPACES:
            raise ConfigError(
                f"--agent {agent}: no search space for algo {algo!r} (known: "
                f"{', '.join(SEARCH_SPACES)})"
            )
        space = SEARCH_SPACES[algo]
    resolve_env(env)
    defaults = _defaults_in_space(space, cfg, agent)
    # What the trials take from the agent file: fixed for the study, like budget and seed.
    fixed_config = cfg.model_dump(mode="json", exclude=set(defaults) | {"description"})
    settings = StudySettings(
        agent_path(agent).stem,
        env,
        int(timesteps),
        seed,
        sampler_seed,
        tuple(overrides or ()),
        fixed_config,
    )
    study_dir = Path(study_dir)
    _check_or_write_settings(study_dir, settings)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = optuna.storages.JournalStorage(JournalFileBackend(str(study_dir / JOURNAL_FILE)))
    name = f"{settings.agent}_{Path(env).stem}"
    existing = optuna.study.get_all_study_names(storage)
    done = _finished(storage, name) if name in existing else 0
    # A fresh sampler seed per session: the same seed would replay the first random draws.
    sampler = optuna.samplers.TPESampler(
        n_startup_trials=N_STARTUP_TRIALS, seed=sampler_seed + done, multivariate=True
    )
    study = optuna.create_study(
        study_name=name,
        storage=storage,
        sampler=sampler,
        direction="maximize",
        load_if_exists=True,
    )
    if name not in existing:
        study.enqueue_trial(defaults, user_attrs={"origin": "agent file defaults"})
    _requeue_unfinished(study, storage, study_dir, say)

    def objective(trial: optuna.Trial) -> float:
        record = run_trial(trial, space, settings, study_dir, say)
        for key in ("success_rate", "overall_score"):
            trial.set_user_attr(key, record[key])
        return float(record["value"])

    left = trials - _finished(storage, name)
    if left > 0:
        say(f"tune: {name}: {trials - left} trial(s) finished, running {left} more")
        study.optimize(objective, n_trials=left)
    records = read_trials(study_dir)
    (study_dir / "trials.md").write_text(trials_table(records, settings) + "\n", encoding="utf-8")
    return records


def run_trial(
    trial: Any,
    space: SearchSpace,
    settings: StudySettings,
    study_dir: Path,
    say: Callable[[str], None],
) -> dict[str, Any]:
    """Train and evaluate one trial; write and return its record (``trials/trial_NNN.json``)."""
    from tubeclimb.experiments.evaluate import evaluate_run
    from tubeclimb.experiments.train import TrainingFailed, train

    params = space(trial)
    # Off: periodic evaluations and checkpoints (a trial is scored once, on its final model).
    off = settings.timesteps + 1
    chosen = {**params, "eval_freq": off, "checkpoint_freq": off}
    sets = [*settings.fixed, *(f"{key}={_yaml_scalar(value)}" for key, value in chosen.items())]
    root = study_dir / "runs" / f"trial_{trial.number:03d}"
    start = time.perf_counter()
    say(f"tune: trial {trial.number}: {', '.join(sets[: len(sets) - 2])}")
    record: dict[str, Any] = {
        "number": trial.number,
        "params": params,
        "origin": trial.user_attrs.get("origin", "sampler"),
        **settings.as_dict(),
    }
    try:
        result = train(
            settings.agent,
            settings.env,
            settings.seed,
            settings.timesteps,
            sets,
            overwrite=True,
            progress_bar=False,
            runs_root=root,
        )
        evaluation = evaluate_run(result.run_dir, which="final")
    except TrainingFailed as exc:  # diverged: the worst value, and the reason on record
        record.update(
            failed=str(exc),
            success_rate=0.0,
            overall_score=math.nan,
            value=objective_value(0.0, -math.inf, 1),
            num_timesteps=None,
        )
    else:
        summary = evaluation.summary
        record.update(summary)
        record["n_cases"] = len(evaluation.episodes)
        record["value"] = objective_value(
            summary["success_rate"], summary["overall_score"], len(evaluation.episodes)
        )
        record["num_timesteps"] = result.num_timesteps
        record["run_dir"] = str(result.run_dir)
        run_config = yaml.safe_load((result.run_dir / "config.yml").read_text("utf-8"))
        record["config"] = run_config["agent"]
    record["wall_s"] = time.perf_counter() - start
    record["command"] = " ".join(
        [
            "tubeclimb",
            "train",
            "--agent",
            settings.agent,
            "--env",
            settings.env,
            "--seed",
            str(settings.seed),
            "--timesteps",
            str(settings.timesteps),
        ]
        + [f"--set {shlex.quote(s)}" for s in sets]
    )
    folder = study_dir / "trials"
    folder.mkdir(parents=True, exist_ok=True)
    text = json.dumps(_json_safe(record), indent=2, allow_nan=False)
    (folder / f"trial_{trial.number:03d}.json").write_text(text + "\n", encoding="utf-8")
    say(
        f"tune: trial {trial.number}: success {record['success_rate']:.2f}, score "
        f"{record['overall_score']:.3f}, objective {record['value']:.4f} "
        f"({record['wall_s']:.0f} s)"
    )
    return record


# ------------------------------------------------------------------ helpers
def _check_or_write_settings(study_dir: Path, settings: StudySettings) -> None:
    """Write ``study.json`` for a new study; for an existing one, refuse other settings."""
    path = study_dir / STUDY_FILE
    if path.is_file():
        try:
            saved = json.loads(path.read_text("utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ConfigError(f"{path}: not a study settings file ({exc})") from None
        wanted = settings.as_dict()
        if "fixed_config" not in saved:  # written before the study recorded it
            wanted.pop("fixed_config")
        changed = [_change(k, saved.get(k), v) for k, v in wanted.items() if saved.get(k) != v]
        if changed:
            raise ConfigError(
                f"{path}: this study was made with other settings "
                f"({'; '.join(changed)}); use another --study-dir"
            )
        return
    if study_dir.exists() and (study_dir / JOURNAL_FILE).exists():
        raise ConfigError(f"{study_dir}: has a study journal but no {STUDY_FILE}")
    study_dir.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(settings.as_dict(), indent=2) + "\n", encoding="utf-8")


def _change(key: str, old: Any, new: Any) -> str:
    """``key old -> new``; for two configs, only the keys that differ."""
    if isinstance(old, dict) and isinstance(new, dict):
        keys = sorted(k for k in {*old, *new} if old.get(k) != new.get(k))
        return "; ".join(f"{key}.{k} {old.get(k)!r} -> {new.get(k)!r}" for k in keys)
    return f"{key} {old!r} -> {new!r}"


def _finished(storage: Any, name: str) -> int:
    from optuna.trial import TrialState

    study_id = storage.get_study_id_from_name(name)
    return sum(t.state == TrialState.COMPLETE for t in storage.get_all_trials(study_id))


def _requeue_unfinished(
    study: Any, storage: Any, study_dir: Path, say: Callable[[str], None]
) -> None:
    """Trials a killed or interrupted session left (running or failed, with no record): mark
    them failed, remove their partial run folders and enqueue their values again, once."""
    from optuna.trial import TrialState

    study_id = storage.get_study_id_from_name(study.study_name)
    requeued = set(study.user_attrs.get("requeued", []))
    for t in storage.get_all_trials(study_id):
        if t.state == TrialState.RUNNING:  # one session at a time: its process is gone
            trial_id = storage.get_trial_id_from_study_id_trial_number(study_id, t.number)
            storage.set_trial_state_values(trial_id, TrialState.FAIL)
        elif t.state != TrialState.FAIL:
            continue
        if t.number in requeued:
            continue
        shutil.rmtree(study_dir / "runs" / f"trial_{t.number:03d}", ignore_errors=True)
        if t.params:
            study.enqueue_trial(t.params, user_attrs=dict(t.user_attrs))
            say(f"tune: trial {t.number} did not finish; its values run again")
        requeued.add(t.number)
    study.set_user_attr("requeued", sorted(requeued))


def _defaults_in_space(space: SearchSpace, cfg: Any, agent: str) -> dict[str, Any]:
    """The agent config's values of the keys ``space`` draws (found by calling it on a stand-in
    trial that answers with those values); a value outside its range is a one-line error,
    since the study could not then compare the default with its own trials."""

    def own(name: str) -> Any:
        if not hasattr(cfg, name):
            raise ConfigError(f"search space: {name!r} is not a key of {agent}")
        return getattr(cfg, name)

    def outside(name: str, value: Any, allowed: str) -> ConfigError:
        return ConfigError(
            f"{agent}: {name}: {value!r} is outside the search space "
            f"(allowed: {allowed}); the default must be one of its points"
        )

    class _Defaults:
        def __init__(self) -> None:
            self.values: dict[str, Any] = {}

        def suggest_float(self, name: str, low: float, high: float, **_: Any) -> float:
            value = own(name)
            if not low <= value <= high:
                raise outside(name, value, f"[{low}, {high}]")
            self.values[name] = value
            return value

        suggest_int = suggest_float

        def suggest_categorical(self, name: str, choices: list[Any]) -> Any:
            value = own(name)
            if value not in choices:
                raise outside(name, value, ", ".join(map(str, choices)))
            self.values[name] = value
            return value

    stand_in = _Defaults()
    space(stand_in)
    return stand_in.values


def _yaml_scalar(value: Any) -> str:
    """A ``--set`` value that YAML reads back as the same number (``1e-05`` is a string to
    YAML 1.1; ``1.0e-05`` is a float)."""
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def _json_safe(value: Any) -> Any:
    """NaN and infinities as ``null`` (strict JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    return value
