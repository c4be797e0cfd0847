"""Run folders ``runs/<agent>/<env>_<seed>/`` and the files that make a run reproducible.

A run folder holds (RL-Zoo style):

- ``config.yml``: the resolved agent config (after ``--set``), the environment and the task;
- ``args.yml``: the command-line arguments; ``command.txt``: the command as typed;
- ``meta.yml``: seed, git commit (and whether the tree had changes), package versions;
- ``0.monitor.csv``: training episodes; ``evaluations.npz``: the periodic evaluations;
- ``best_model.zip``, ``final_model.zip``, ``checkpoints/`` (latest model + replay buffer);
- ``<agent>_1/``: TensorBoard events; ``evaluation.json`` / ``.csv`` from ``tubeclimb evaluate``.
"""

from __future__ import annotations

import platform
import shlex
import subprocess
import sys
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import yaml

from tubeclimb.config.agent import AgentConfig, apply_overrides
from tubeclimb.config.base import PROJECT_ROOT, ConfigError, load_yaml
from tubeclimb.experiments.envs import EnvTarget

CONFIG_FILE = "config.yml"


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
    def create(cls, path: Path, overwrite: bool = False) -> RunDir:
        """A new run folder; an existing non-empty one is an error unless ``overwrite``."""
        if path.exists() and any(path.iterdir()) and not overwrite:
            raise ConfigError(
                f"{path}: run folder exists; continue it with --resume {path} or pass --overwrite"
            )
        path.mkdir(parents=True, exist_ok=True)
        return cls(path)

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
        if target.task_path is not None:
            from tubeclimb.config.task import load_task

            task, _ = load_task(target.task_path)
            config["task"] = task.model_dump(mode="json")
        _write_yaml(self.config_file, config)
        _write_yaml(self.path / "args.yml", {k: _plain(v) for k, v in args.items()})
        command = " ".join(shlex.quote(part) for part in ["tubeclimb", *sys.argv[1:]])
        (self.path / "command.txt").write_text(command + "\n", encoding="utf-8")
        _write_yaml(self.path / "meta.yml", run_metadata(seed))

    def settings(self) -> tuple[str, AgentConfig, EnvTarget, int]:
        """Agent name, agent config, environment and seed stored in ``config.yml``."""
        data = load_yaml(self.config_file)
        try:
            agent = apply_overrides(data["agent"], {}, f"{self.config_file}: agent")
            return (
                str(data["agent_name"]),
                agent,
                EnvTarget.from_dict(data["env"]),
                int(data["seed"]),
            )
        except KeyError as exc:
            raise ConfigError(f"{self.config_file}: missing key {exc.args[0]!r}") from None

    def update_total_timesteps(self, total: int) -> None:
        """Record a new training budget (``--resume --timesteps T``) in ``config.yml``."""
        data = load_yaml(self.config_file)
        data["agent"]["total_timesteps"] = int(total)
        _write_yaml(self.config_file, data)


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
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
