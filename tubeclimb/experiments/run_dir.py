"""Run folders ``runs/<agent>/<env>_<seed>/`` and the files that make a run reproducible.

A run folder holds (RL-Zoo style):

- ``config.yml``: the resolved agent config (after ``--set``), the environment and the task;
- ``inputs.yml``: the sha256 of every file the task reads (plate YAML, plugging map, robot
  YAML): the stored task still names them by path, so ``evaluate`` and ``--resume`` refuse
  when one changed (:meth:`RunDir.check_inputs`) instead of scoring on another plate;
- ``args.yml``: the command-line arguments; ``command.txt``: the command as typed;
- ``meta.yml``: seed, git commit (and whether the tree had changes), package versions;
- ``0.monitor.csv``: training episodes; ``evaluations.npz``: the periodic evaluations;
- ``best_model.zip``, ``final_model.zip``, ``checkpoints/``
  (:mod:`tubeclimb.experiments.checkpoint`);
- ``<agent>_1/``: TensorBoard events; ``evaluation.json`` / ``.csv`` from ``tubeclimb evaluate``
  (``evaluation_<env>.json`` / ``.csv`` for ``evaluate --env <env>``).

A new folder is prepared by :func:`prepare_run_folder`: ``--overwrite`` first moves the previous
run aside (nothing of it stays in the folder), and until training actually starts the
preparation can be undone, so a command that fails leaves the folder as it was.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shlex
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import yaml

from tubeclimb.config.agent import AgentConfig, apply_overrides
from tubeclimb.config.base import PROJECT_ROOT, ConfigError, load_model, load_yaml, resolve_path
from tubeclimb.config.plate import MapPlugging, PlateConfig
from tubeclimb.config.task import TaskConfig, robot_path
from tubeclimb.experiments.envs import EnvTarget

CONFIG_FILE = "config.yml"
#: The sha256 of the files the run's task reads (see the module docstring).
INPUTS_FILE = "inputs.yml"


@dataclass(frozen=True)
class RunDir:
    """A run folder and the settings stored in it."""

    path: Path

    @property
    def checkpoints(self) -> Path:
        return self.path / "checkpoints"

    @property
    def config_file(self) -> Path:
        return self.path / CONFIG_FILE

    @classmethod
    def open(cls, path: Path) -> RunDir:
        """An existing run folder (one-line error when it is not one)."""
        run = cls(Path(path))
        if not run.config_file.is_file():
            raise ConfigError(f"{path}: not a run folder (no {CONFIG_FILE})")
        return run

    def write_settings(
        self,
        agent_name: str,
        cfg: AgentConfig,
        target: EnvTarget,
        seed: int,
        args: dict[str, Any],
    ) -> None:
        """``config.yml``, ``args.yml``, ``command.txt`` and ``meta.yml``."""
        config: dict[str, Any] = {
            "agent_name": agent_name,
            "agent": cfg.model_dump(mode="json"),
            "env": target.as_dict(),
            "seed": seed,
        }
        task = target.resolved_task()
        if task is not None:
            config["task"] = task.model_dump(mode="json")
        _write_yaml(self.config_file, config)
        if task is not None:
            base_dir = PROJECT_ROOT if target.task_path is None else target.task_path.parent
            digests = {str(f): _sha256(f) for f in task_input_files(task, base_dir)}
            _write_yaml(self.path / INPUTS_FILE, {"sha256": digests})
        _write_yaml(self.path / "args.yml", {k: _plain(v) for k, v in args.items()})
        command = " ".join(shlex.quote(part) for part in ["tubeclimb", *sys.argv[1:]])
        (self.path / "command.txt").write_text(command + "\n", encoding="utf-8")
        _write_yaml(self.path / "meta.yml", run_metadata(seed))

    def settings(self) -> tuple[str, AgentConfig, EnvTarget, int]:
        """Agent name, agent config, environment (with its stored task) and seed of
        ``config.yml``: what resume and evaluate use, whatever the files say today."""
        data = load_yaml(self.config_file)
        source = str(self.config_file)
        try:
            agent = apply_overrides(data["agent"], {}, f"{source}: agent")
            return (
                str(data["agent_name"]),
                agent,
                EnvTarget.from_dict(data["env"], data.get("task"), source),
                int(data["seed"]),
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise ConfigError(f"{source}: not a run config ({type(exc).__name__}: {exc})") from None

    def check_inputs(self) -> None:
        """A one-line :class:`ConfigError` when a file the run's task reads by path (plate,
        plugging map, robot) changed or vanished since training started: the stored task
        would then build another environment than the one the model was trained on. Run
        folders written before ``inputs.yml`` existed are not checked."""
        file = self.path / INPUTS_FILE
        if not file.is_file():
            return
        digests = load_yaml(file).get("sha256") or {}
        for name, digest in digests.items():
            path = Path(name)
            if not path.is_file():
                raise ConfigError(
                    f"{path}: read by the task of run {self.path}, now missing; "
                    "restore it or start a new run"
                )
            if _sha256(path) != digest:
                raise ConfigError(
                    f"{path}: changed since run {self.path} started (sha256 "
                    f"differs from its {INPUTS_FILE}); restore it or start a new run"
                )

    def update_total_timesteps(self, total: int) -> None:
        """Record a new training budget (``--resume --timesteps T``) in ``config.yml``."""
        data = load_yaml(self.config_file)
        data["agent"]["total_timesteps"] = int(total)
        _write_yaml(self.config_file, data)


@dataclass
class PreparedRun:
    """A run folder set up for a command, with how to keep or undo that set-up."""

    run: RunDir
    commit: Callable[[], None] = lambda: None
    abort: Callable[[], None] = lambda: None
    extra: dict[str, Any] = field(default_factory=dict)


def prepare_run_folder(path: Path, overwrite: bool) -> PreparedRun:
    """An empty folder at ``path`` for a new run.

    An existing non-empty folder is an error unless ``overwrite``; then it is renamed to a
    hidden sibling, deleted by ``commit()`` (training started) or put back by ``abort()``.
    ``abort()`` also removes the new folder and the parents this call created.
    """
    if path.exists() and any(path.iterdir()) and not overwrite:
        raise ConfigError(
            f"{path}: run folder exists; continue it with --resume {path} or pass --overwrite"
        )
    missing = [p for p in [path, *path.parents] if not p.exists()]
    backup: Path | None = None
    if path.exists():
        backup = path.with_name(f".{path.name}.previous")
        shutil.rmtree(backup, ignore_errors=True)
        os.replace(path, backup)
    path.mkdir(parents=True)

    def commit() -> None:
        if backup is not None:
            shutil.rmtree(backup, ignore_errors=True)

    def abort() -> None:
        shutil.rmtree(path, ignore_errors=True)
        if backup is not None:
            os.replace(backup, path)
        for folder in missing[1:]:
            if folder.exists() and not any(folder.iterdir()):
                folder.rmdir()

    return PreparedRun(RunDir(path), commit, abort)


def task_input_files(task: TaskConfig, base_dir: Path) -> list[Path]:
    """The files building ``task``'s environment reads, resolved as the world builder does:
    the robot YAML, the plate YAML (a path or a bare plate name) and a plugging-map CSV
    (relative to the plate YAML, or to ``base_dir`` for an inline plate)."""
    from tubeclimb.plate.build import plate_path

    files = [robot_path(task, base_dir)]
    if isinstance(task.plate, PlateConfig):
        plate, plate_dir = task.plate, base_dir
    else:
        plate_file = plate_path(resolve_path(task.plate, base_dir))
        plate, plate_dir = load_model(PlateConfig, plate_file), plate_file.parent
        files.append(plate_file)
    if isinstance(plate.plugging, MapPlugging):
        files.append(resolve_path(plate.plugging.csv, plate_dir))
    return [f.resolve() for f in files]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def run_metadata(seed: int) -> dict[str, Any]:
    """Seed, git commit and dirty flag, versions, time: what reproducing the run needs."""
    import gymnasium
    import sb3_contrib
    import stable_baselines3
    import torch

    return {
        "seed": seed,
        "git_commit": _git(["rev-parse", "HEAD"]) or "unknown (no commit)",
        "git_dirty": bool(_git(["status", "--porcelain"])),
        "started": datetime.now(UTC).isoformat(timespec="seconds"),
        "python": platform.python_version(),
        "torch": str(torch.__version__),
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
        "gymnasium": gymnasium.__version__,
        "machine": platform.platform(),
    }


def _git(args: list[str]) -> str:
    try:
        out = subprocess.run(
            ["git", *args], cwd=PROJECT_ROOT, capture_output=True, text=True, timeout=10, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    return out.stdout.strip()


def _plain(value: Any) -> Any:
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _write_yaml(path: Path, data: dict[str, Any]) -> None:
    """Write through a temporary file and a rename: never a half-written file."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    os.replace(tmp, path)
