"""``tubeclimb ablate STUDY.yaml``: many agents x tasks x seeds, each an ordinary run folder.

A study (``studies/*.yaml``, schema :class:`StudyConfig`) lists agents (agent YAML names, an
agent with ``--set``-style overrides under a new name, or a search planner), tasks, seeds,
budgets and the held-out evaluations. :func:`plan_study` expands it into :class:`RunSpec`
items; :func:`run_study` executes them in worker processes (``ProcessPoolExecutor``, one torch
thread each) or as Ray tasks (``backend="ray"``), RL-Zoo style: each learned run goes through
the ordinary :func:`tubeclimb.experiments.train.train` into
``<study>/runs/<entry>/<agent>/<task>_<seed>/``, so ``tubeclimb evaluate`` and ``--resume``
work on it as on any other run.

Why a marker file: a run is *finished* only when its folder holds ``final_model.zip`` and
``study_run.json`` (written last, after every evaluation). Restarting a study therefore skips
finished runs, resumes a folder that has a checkpoint but no final model (the existing exact
resume), evaluates a folder whose training finished but whose evaluations did not, and starts
again a folder that holds neither (killed before its first checkpoint).

Held-out evaluation (why: the fixed cases pick the best model, so they are not unseen): the
final model is also played on derived tasks written as YAML into ``<study>/tasks/``: the
training task with another evaluation seed, with 0/5/10/20 % random plugging, and other tasks
such as ``sg_half``. Each lands in the run folder as ``evaluation_<derived>.json`` like
``tubeclimb evaluate --env``.

Planners (``{name: exact, planner: exact}``) go through :func:`evaluate_planner`, which uses
``tubeclimb.experiments.evaluate.evaluate_planner`` when that exists; until then a study with a
planner entry stops before running anything with "planner X not available".
"""

from __future__ import annotations

import json
import os
import shlex
import sys
import time
import traceback
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, model_validator

from tubeclimb.config.base import (
    PROJECT_ROOT,
    ConfigError,
    StrictModel,
    load_yaml,
    resolve_path,
    runs_dir,
    validate,
)

#: Folder of the study YAML files (a bare name given to ``tubeclimb ablate`` is looked up here).
STUDIES_DIR = PROJECT_ROOT / "studies"
#: Written last into a run folder: the run is finished (training and every evaluation).
MARKER = "study_run.json"
#: Planners the study knows by name (they are not agent YAML files).
PLANNERS = ("exact", "greedy")


# ----------------------------------------------------------------------------- schema


class AgentEntry(StrictModel):
    """One column of the comparison: an agent YAML (with overrides) or a planner."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", description="Column name, folder name.")
    agent: str | None = Field(None, description="agents/<agent>.yaml (default: name).")
    planner: Literal["exact", "greedy"] | None = Field(None, description="A search planner.")
    set: dict[str, Any] = Field(default_factory=dict, description="Agent config overrides.")

    @model_validator(mode="after")
    def _agent_or_planner(self) -> AgentEntry:
        if self.planner is not None and (self.agent is not None or self.set):
            raise ValueError("a planner entry takes neither agent nor set")
        return self


class Budgets(StrictModel):
    """Training budgets (env steps): per agent entry, else per task, else the default."""

    default: int | None = Field(None, gt=0, description="None: the agent YAML's own budget.")
    tasks: dict[str, int] = Field(default_factory=dict)
    agents: dict[str, int] = Field(default_factory=dict)

    def timesteps(self, agent: str, task: str) -> int | None:
        return self.agents.get(agent, self.tasks.get(task, self.default))


class HeldOutConfig(StrictModel):
    """Cases training never saw, each a derived task evaluated like ``evaluate --env``."""

    eval_seeds: list[int] = Field(default_factory=list, description="Other start-goal seeds.")
    plugging: list[float] = Field(
        default_factory=list, description="Random plugging fractions (0-1), e.g. 0, .05, .1, .2."
    )
    plugging_mode: Literal["uniform", "clustered", "periphery"] = "uniform"
    tasks: list[str] = Field(default_factory=list, description="Other tasks, e.g. sg_half.")
    seed: int = Field(90210, ge=0, description="Evaluation seed of the plugging tasks.")
    episodes: int | None = Field(None, gt=0, description="Cases per held-out task (None: all).")

    @model_validator(mode="after")
    def _fractions(self) -> HeldOutConfig:
        for value in self.plugging:
            if not 0.0 <= value < 1.0:
                raise ValueError(f"plugging fraction {value} outside [0, 1)")
        return self


class StudyConfig(StrictModel):
    """A study YAML (``studies/*.yaml``)."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    agents: list[AgentEntry | str] = Field(min_length=1)
    tasks: list[str] = Field(min_length=1)
    seeds: list[int] = Field(min_length=1)
    budgets: Budgets = Field(default_factory=Budgets)
    set: dict[str, Any] = Field(
        default_factory=dict, description="Overrides for every learned agent (before its own)."
    )
    heldout: HeldOutConfig = Field(default_factory=HeldOutConfig)
    eval_episodes: int | None = Field(None, gt=0, description="Training-task cases (None: all).")

    def entries(self) -> list[AgentEntry]:
        out = [AgentEntry(name=a) if isinstance(a, str) else a for a in self.agents]
        return [AgentEntry(name=e.name, planner=e.name) if _is_bare_planner(e) else e for e in out]


def _is_bare_planner(entry: AgentEntry) -> bool:
    return (
        entry.agent is None and entry.planner is None and not entry.set and (entry.name in PLANNERS)
    )


# ----------------------------------------------------------------------------- plan


@dataclass(frozen=True)
class RunSpec:
    """One unit of work, plain data so that it pickles to a process or a Ray worker."""

    entry: str
    agent: str | None
    planner: str | None
    task: str
    seed: int
    timesteps: int | None
    overrides: list[str]
    run_dir: str
    runs_root: str
    cache_root: str
    heldout: list[str] = field(default_factory=list)
    heldout_episodes: int | None = None
    eval_episodes: int | None = None

    @property
    def label(self) -> str:
        return f"{self.entry}/{self.task}_{self.seed}"


@dataclass(frozen=True)
class StudyPlan:
    """A checked study: its folder, its config and every run."""

    config: StudyConfig
    folder: Path
    runs: list[RunSpec]


def _study_file(path: str | Path) -> Path:
    """A study path, or a bare name looked up in ``studies/``."""
    file = Path(path)
    if not file.is_file() and not file.suffix:
        file = STUDIES_DIR / f"{path}.yaml"
    return file


def load_study(path: str | Path) -> StudyConfig:
    """A study YAML, checked (one-line :class:`ConfigError` naming the file and the key)."""
    file = _study_file(path)
    data = load_yaml(file)
    study = validate(StudyConfig, data, str(file))
    _check_names(study, str(file))
    return study


def _check_names(study: StudyConfig, source: str) -> None:
    """Agents, tasks and budget keys must exist: errors now, not after hours of training."""
    from tubeclimb.config.agent import load_agent_config
    from tubeclimb.experiments.envs import resolve_env

    entries = study.entries()
    names = [e.name for e in entries]
    for i, entry in enumerate(entries):
        if names.count(entry.name) > 1:
            raise ConfigError(f"{source}: agents.{i}.name: {entry.name!r} given twice")
        if entry.planner is not None:
            continue
        try:
            load_agent_config(entry.agent or entry.name, _overrides(study.set, entry.set))
        except ConfigError as exc:
            raise ConfigError(f"{source}: agents.{i} ({entry.name}): {exc}") from None
    for key, tasks in (("tasks", study.tasks), ("heldout.tasks", study.heldout.tasks)):
        for i, task in enumerate(tasks):
            try:
                resolve_env(task)
            except ConfigError as exc:
                raise ConfigError(f"{source}: {key}.{i}: {exc}") from None
    for key in study.budgets.tasks:
        if key not in study.tasks:
            raise ConfigError(f"{source}: budgets.tasks.{key}: not one of the study's tasks")
    for key in study.budgets.agents:
        if key not in names:
            raise ConfigError(f"{source}: budgets.agents.{key}: not one of the study's agents")
    if len(set(study.seeds)) != len(study.seeds):
        raise ConfigError(f"{source}: seeds: a seed is given twice")


def _overrides(*layers: dict[str, Any]) -> list[str]:
    """``--set`` strings (YAML values) of the merged override layers, later ones winning."""
    merged: dict[str, Any] = {}
    for layer in layers:
        merged.update(layer)
    return [f"{k}={_yaml_value(v)}" for k, v in merged.items()]


def _yaml_value(value: Any) -> str:
    """``value`` as the one-line YAML that ``--set`` parses back to it."""
    text = yaml.safe_dump(value, default_flow_style=True).strip()
    return text.removesuffix("...").strip()


def default_folder(study: StudyConfig) -> Path:
    """Where a study lives unless ``--out`` says otherwise: ``runs/studies/<name>/``."""
    return runs_dir() / "studies" / study.name


def plan_study(path: str | Path, folder: Path | None = None) -> StudyPlan:
    """Check the study, write its folder (resolved YAML, command, commit, derived tasks) and
    list its runs. Planner entries need planner support (else a one-line error, nothing run)."""
    from tubeclimb.experiments.envs import resolve_env

    study = load_study(path)
    for i, entry in enumerate(study.entries()):
        if entry.planner is not None:
            try:
                planner_support(entry.planner)
            except ConfigError as exc:
                raise ConfigError(f"{_study_file(path)}: agents.{i}: {exc}") from None
    out = Path(folder) if folder is not None else default_folder(study)
    out.mkdir(parents=True, exist_ok=True)
    _write_study_files(out, study)
    runs: list[RunSpec] = []
    for task in study.tasks:
        target = resolve_env(task)
        derived = [str(p) for p in derive_heldout_tasks(task, study.heldout, out / "tasks")]
        derived += list(study.heldout.tasks)
        for entry in study.entries():
            seeds = study.seeds[:1] if entry.planner is not None else study.seeds
            for seed in seeds:
                root = out / "runs" / entry.name
                if entry.planner is not None:
                    run_dir = root / f"{target.name}_{seed}"
                    agent = None
                else:
                    from tubeclimb.config.agent import agent_path

                    agent = entry.agent or entry.name
                    run_dir = root / agent_path(agent).stem / f"{target.name}_{seed}"
                runs.append(
                    RunSpec(
                        entry=entry.name,
                        agent=agent,
                        planner=entry.planner,
                        task=task,
                        seed=seed,
                        timesteps=study.budgets.timesteps(entry.name, task),
                        overrides=[] if entry.planner else _overrides(study.set, entry.set),
                        run_dir=str(run_dir),
                        runs_root=str(root),
                        cache_root=str(runs_dir()),
                        heldout=derived,
                        heldout_episodes=study.heldout.episodes,
                        eval_episodes=study.eval_episodes,
                    )
                )
    return StudyPlan(study, out, runs)


def _write_study_files(out: Path, study: StudyConfig) -> None:
    """What reproducing the study needs: the resolved YAML (command and commit: below)."""
    text = yaml.safe_dump(study.model_dump(mode="json"), sort_keys=False)
    (out / "study.yml").write_text(text, encoding="utf-8")


def _write_attempt_files(out: Path) -> None:
    """The command and commit of the attempt that runs something (an attempt that finds
    every run finished leaves those of the attempt that did the work)."""
    from tubeclimb.experiments.run_dir import run_metadata

    command = " ".join(shlex.quote(p) for p in ["tubeclimb", *sys.argv[1:]])
    (out / "command.txt").write_text(command + "\n", encoding="utf-8")
    meta = run_metadata(0)
    meta.pop("seed", None)
    (out / "meta.yml").write_text(yaml.safe_dump(meta, sort_keys=False), encoding="utf-8")


# ----------------------------------------------------------------------------- held-out tasks


def derive_heldout_tasks(task: str, heldout: HeldOutConfig, folder: Path) -> list[Path]:
    """Write the held-out variants of ``task`` as task YAML files in ``folder``.

    Paths inside the task (plate, robot) are made absolute, so the files load from anywhere.
    Each derived task draws its own evaluation cases (``evaluation.seed``); a plugging
    variant also redraws the plugging of every case from that seed.
    """
    from tubeclimb.experiments.envs import resolve_env

    target = resolve_env(task)
    if target.task_path is None:
        return []  # a plain gymnasium id has no task file to derive from
    base = load_yaml(target.task_path)
    base_dir = target.task_path.parent
    for key in ("plate", "robot"):
        if isinstance(base.get(key), str):
            base[key] = str(resolve_path(base[key], base_dir).resolve())
    count = int((base.get("evaluation") or {}).get("count", 20))
    folder.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []

    def write(suffix: str, data: dict[str, Any]) -> None:
        name = f"{target.name}_{suffix}"
        data = {**data, "name": name, "description": f"held-out variant of {target.name}: {suffix}"}
        path = folder / f"{name}.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
        resolve_env(str(path))  # the same checks as any task file (fit, schema)
        written.append(path)

    for seed in heldout.eval_seeds:
        write(f"evalseed{seed}", {**base, "evaluation": {"count": count, "seed": seed}})
    for fraction in heldout.plugging:
        data = {**base, "evaluation": {"count": count, "seed": heldout.seed}}
        if fraction == 0.0:
            data.pop("plugging", None)
        else:
            old = dict(base.get("plugging") or {})
            mode = old.get("mode", heldout.plugging_mode)
            plug: dict[str, Any] = {"fraction": fraction, "mode": mode}
            plug.update({k: v for k, v in old.items() if k not in ("fraction", "mode")})
            data["plugging"] = plug
        write(f"plug{round(fraction * 100):02d}", data)
    return written


# ----------------------------------------------------------------------------- planners


def planner_support(name: str) -> Callable[..., Any]:
    """The planner evaluator of :mod:`tubeclimb.experiments.evaluate`, or a one-line error."""
    from tubeclimb.experiments import evaluate

    fn = getattr(evaluate, "evaluate_planner", None)
    if fn is None:
        raise ConfigError(
            f"planner {name} not available (tubeclimb.experiments.evaluate has no "
            "evaluate_planner yet); remove it from the study's agents"
        )
    return fn


def evaluate_planner(name: str, task: str, episodes: int | None) -> Any:
    """A planner on ``task``'s fixed cases: the same :class:`Evaluation` as ``evaluate_run``."""
    return planner_support(name)(name, task, episodes)


# ----------------------------------------------------------------------------- one run


@dataclass
class RunOutcome:
    """What a worker reports back (the run folder holds the details)."""

    label: str
    status: str  # "done", "failed" or "interrupted" (Ctrl-C / SIGTERM, checkpoint saved)
    action: str = ""  # "train", "resume", "evaluate" (training already finished), "plan"
    seconds: float = 0.0
    error: str = ""


def run_state(run_dir: Path) -> str:
    """``finished``, ``evaluate`` (trained, not evaluated), ``resume``, ``restart`` or ``new``."""
    if (run_dir / MARKER).is_file():
        return "finished"
    if (run_dir / "final_model.zip").is_file():
        return "evaluate"
    if (run_dir / "checkpoints" / "manifest.json").is_file():
        return "resume"
    if run_dir.exists() and any(run_dir.iterdir()):
        return "restart"
    return "new"


def execute_run(spec: RunSpec) -> RunOutcome:
    """Train (or resume), then evaluate one run; never raises (the error goes in the outcome).

    Runs in a worker process or a Ray worker: one torch thread, the study's cache root.
    """
    os.environ["TUBECLIMB_RUNS"] = spec.cache_root
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    start = time.perf_counter()
    from tubeclimb.experiments.train import TrainingInterrupted

    try:
        import torch as th

        th.set_num_threads(1)
        action = _execute(spec)
        return RunOutcome(spec.label, "done", action, time.perf_counter() - start)
    except TrainingInterrupted as exc:  # the checkpoint is saved; the study stops here
        return RunOutcome(spec.label, "interrupted", "", time.perf_counter() - start, str(exc))
    except Exception as exc:  # a worker reports; the study goes on with the other runs
        text = " ".join(str(exc).split()) or type(exc).__name__
        log = Path(spec.run_dir)
        if log.is_dir():
            (log / "study_error.log").write_text(traceback.format_exc(), encoding="utf-8")
        return RunOutcome(spec.label, "failed", "", time.perf_counter() - start, text)


def _execute(spec: RunSpec) -> str:
    run_dir = Path(spec.run_dir)
    state = run_state(run_dir)
    if state == "finished":
        return "skip"
    if spec.planner is not None:
        return _execute_planner(spec, run_dir)
    train_seconds = 0.0
    action = {"new": "train", "restart": "train", "resume": "resume", "evaluate": "evaluate"}[state]
    if state != "evaluate":
        train_seconds = _train(spec, resume=state == "resume", overwrite=state == "restart")
    else:
        train_seconds = _previous_train_seconds(run_dir)
    evaluations = _evaluate_all(spec, run_dir)
    marker = {
        **asdict(spec),
        "action": action,
        "train_seconds": train_seconds,
        "evaluations": evaluations,
        "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    _write_json(run_dir / MARKER, marker)
    return action


TIME_FILE = "study_train_seconds.json"


def _train(spec: RunSpec, resume: bool, overwrite: bool) -> float:
    """Ordinary ``train``; its wall time is added to the run's total (resumed runs too)."""
    from tubeclimb.experiments.train import train

    run_dir = Path(spec.run_dir)
    before = _previous_train_seconds(run_dir) if resume else 0.0
    start = time.perf_counter()
    if resume:  # the study's budget, so that a raised budget also applies to resumed runs
        train(agent="", env="", resume=run_dir, timesteps=spec.timesteps, progress_bar=False)
    else:
        assert spec.agent is not None
        train(
            agent=spec.agent,
            env=spec.task,
            seed=spec.seed,
            timesteps=spec.timesteps,
            overrides=spec.overrides,
            overwrite=overwrite,
            progress_bar=False,
            runs_root=Path(spec.runs_root),
        )
    total = before + time.perf_counter() - start
    _write_json(run_dir / TIME_FILE, {"train_seconds": total})
    return total


def _previous_train_seconds(run_dir: Path) -> float:
    file = run_dir / TIME_FILE
    if not file.is_file():
        return 0.0
    return float(json.loads(file.read_text(encoding="utf-8"))["train_seconds"])


def _evaluate_all(spec: RunSpec, run_dir: Path) -> dict[str, Any]:
    """The final model on the training task, then on every held-out task (an inapplicable
    one, e.g. another action count, is recorded as such, not scored)."""
    from tubeclimb.experiments.evaluate import evaluate_run

    main = evaluate_run(run_dir, episodes=spec.eval_episodes, which="final")
    out: dict[str, Any] = {"train_task": {"env": main.env_name, "metrics": main.summary}}
    for task in spec.heldout:
        try:
            result = evaluate_run(
                run_dir, episodes=_episodes(task, spec.heldout_episodes), which="final", env=task
            )
        except Exception as exc:  # e.g. another lattice's action count: recorded, not scored
            out[Path(task).stem] = {"error": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}
            continue
        out[result.env_name] = {"env": result.env_name, "metrics": result.summary}
    return out


def _episodes(task: str, wanted: int | None) -> int | None:
    """``wanted`` cases, at most the task's own count."""
    if wanted is None:
        return None
    from tubeclimb.experiments.envs import resolve_env

    resolved = resolve_env(task).resolved_task()
    if resolved is None or resolved.evaluation.episodes is not None:
        return wanted
    return min(wanted, resolved.evaluation.count)


def _execute_planner(spec: RunSpec, run_dir: Path) -> str:
    """A planner entry: its evaluation on the training task and the held-out tasks."""
    from tubeclimb.experiments.metrics import METRICS

    run_dir.mkdir(parents=True, exist_ok=True)
    assert spec.planner is not None
    evaluations: dict[str, Any] = {}
    for key, task, count in [("train_task", spec.task, spec.eval_episodes)] + [
        (Path(t).stem, t, _episodes(t, spec.heldout_episodes)) for t in spec.heldout
    ]:
        result = evaluate_planner(spec.planner, task, count)
        summary = {"env": result.env_name, "metrics": result.summary}
        evaluations[key if key == "train_task" else result.env_name] = summary
        stem = "evaluation" if key == "train_task" else f"evaluation_{result.env_name}"
        _write_json(
            run_dir / f"{stem}.json", {**summary, "planner": spec.planner, "definitions": METRICS}
        )
    _write_json(
        run_dir / MARKER,
        {**asdict(spec), "action": "plan", "train_seconds": 0.0, "evaluations": evaluations},
    )
    return "plan"


def _write_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(data, indent=2, default=str), encoding="utf-8")
    os.replace(tmp, path)


# ----------------------------------------------------------------------------- engines


Runner = Callable[[RunSpec], RunOutcome]


def _worker_init() -> None:
    """One BLAS/torch thread per worker: with more, runs on a shared machine slow 5-9x."""
    os.environ["OMP_NUM_THREADS"] = "1"
    os.environ["MKL_NUM_THREADS"] = "1"
    import torch as th

    th.set_num_threads(1)


def run_local(
    specs: list[RunSpec], workers: int, on_event: Callable[..., None], runner: Runner = execute_run
) -> list[RunOutcome]:
    """The runs in a process pool of ``workers`` (spawned: no forked torch state)."""
    import multiprocessing

    outcomes: list[RunOutcome] = []
    if workers <= 1:  # in this process: what the tests count and what a debugger steps into
        for spec in specs:
            on_event("start", spec)
            outcome = runner(spec)
            outcomes.append(outcome)
            on_event("end", spec, outcome)
            if outcome.status == "interrupted":
                break
        return outcomes
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_worker_init) as pool:
        pending: dict[Future[RunOutcome], RunSpec] = {}
        queue = list(specs)
        while queue or pending:
            while queue and len(pending) < workers:
                spec = queue.pop(0)
                pending[pool.submit(runner, spec)] = spec
                on_event("start", spec)
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                spec = pending.pop(future)
                outcome = future.result()
                outcomes.append(outcome)
                on_event("end", spec, outcome)
                if outcome.status == "interrupted":
                    queue.clear()  # let the running ones save and stop; start no new run
    return outcomes


def run_ray(
    specs: list[RunSpec],
    workers: int,
    address: str | None,
    on_event: Callable[..., None],
    runner: Runner = execute_run,
) -> list[RunOutcome]:
    """The same runs as Ray tasks (one CPU each) on a local Ray or the cluster at ``address``.

    A Ray already initialised by the caller (a test, a notebook) is used as it is.
    """
    if not specs:
        return []  # nothing to run: no Ray to start
    try:
        import ray
    except ImportError:
        raise ConfigError("--backend ray: ray is not installed (pip install -e .)") from None
    started_here = not ray.is_initialized()
    if started_here:
        if address:
            ray.init(address=address, include_dashboard=False, log_to_driver=False)
        else:
            ray.init(num_cpus=max(workers, 1), include_dashboard=False, log_to_driver=False)
    remote = ray.remote(num_cpus=1, max_retries=0)(runner)
    outcomes: list[RunOutcome] = []
    try:
        pending = {}
        for spec in specs:
            pending[
                remote.options(
                    runtime_env={"env_vars": {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}}
                ).remote(spec)
            ] = spec
            on_event("start", spec)
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                spec = pending.pop(ref)
                try:
                    outcome = ray.get(ref)
                except Exception as exc:  # the worker died (OOM, node lost)
                    outcome = RunOutcome(spec.label, "failed", error=_first_line(exc))
                outcomes.append(outcome)
                on_event("end", spec, outcome)
    finally:
        if started_here:
            ray.shutdown()
    return outcomes


def _first_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}"


class Progress:
    """n of N runs and the ones running now, on stderr (tqdm)."""

    def __init__(self, total: int, skipped: int, enabled: bool = True) -> None:
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            initial=skipped,
            unit="run",
            disable=not enabled,
            file=sys.stderr,
            dynamic_ncols=True,
        )
        self.current: list[str] = []

    def __call__(self, event: str, spec: RunSpec, outcome: RunOutcome | None = None) -> None:
        if event == "start":
            self.current.append(spec.label)
        else:
            self.current.remove(spec.label)
            self.bar.update(1)
            if outcome is not None and outcome.status == "failed":
                self.bar.write(f"failed: {spec.label}: {outcome.error}")
        self.bar.set_postfix_str(", ".join(self.current) or "-")

    def close(self) -> None:
        self.bar.close()


@dataclass
class StudyResult:
    """The study folder and what happened to each run."""

    folder: Path
    outcomes: list[RunOutcome]
    skipped: list[str]

    @property
    def failed(self) -> list[RunOutcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    @property
    def interrupted(self) -> bool:
        return any(o.status == "interrupted" for o in self.outcomes)


def run_study(
    path: str | Path,
    folder: Path | None = None,
    workers: int = 1,
    backend: Literal["local", "ray"] = "local",
    address: str | None = None,
    progress: bool = True,
    runner: Runner = execute_run,
) -> StudyResult:
    """Plan the study and run what is not finished (see the module docstring)."""
    if workers < 1:
        raise ConfigError(f"--workers {workers}: must be at least 1")
    plan = plan_study(path, folder)
    todo = [s for s in plan.runs if run_state(Path(s.run_dir)) != "finished"]
    skipped = [s.label for s in plan.runs if s not in todo]
    bar = Progress(len(plan.runs), len(skipped), progress)
    load_start = os.getloadavg()[0]  # the machine is shared: timings mean little without it
    if todo:
        _write_attempt_files(plan.folder)
    try:
        if backend == "ray":
            outcomes = run_ray(todo, workers, address, bar, runner)
        elif backend == "local":
            outcomes = run_local(todo, workers, bar, runner)
        else:
            raise ConfigError(f"--backend {backend}: must be local or ray")
    finally:
        bar.close()
    if not todo:
        return StudyResult(plan.folder, outcomes, skipped)
    _write_json(
        plan.folder / "outcomes.json",
        {
            "backend": backend,
            "workers": workers,
            "skipped": skipped,
            "outcomes": [asdict(o) for o in outcomes],
            "load_average_1min": [load_start, os.getloadavg()[0]],
            "cpus": os.cpu_count(),
        },
    )
    return StudyResult(plan.folder, outcomes, skipped)


def finished_runs(folder: Path) -> Iterable[Path]:
    """Run folders of a study that hold the completed marker."""
    return sorted(p.parent for p in (Path(folder) / "runs").rglob(MARKER))
