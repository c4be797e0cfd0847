"""A checkpoint is one unit: model, replay buffer, step count, and the run files tied to them.

Layout in ``<run>/checkpoints/``::

    manifest.json           which step folder is current, its step count and file hashes
    step_000002500/         model.zip, replay_buffer.npz + .json (off-policy agents),
                            evaluations.npz and best_model.zip as they were at that step

Writing goes to a hidden temporary folder that is renamed into place once complete; only then
is ``manifest.json`` replaced (``os.replace``, atomic) and the previous step folder removed.
An interrupt or a kill at any moment therefore leaves the previous checkpoint or the new one,
never a mix (a model of step 2,000 with a buffer of step 999). Reading checks that every file
listed is there with its hash, that the model and the buffer both say the manifest's step,
and refuses with a one-line error otherwise. The manifest also keeps the byte length of every
monitor CSV, so a resume can cut the episodes logged after the checkpoint.

With a :class:`~tubeclimb.experiments.rng_state.ResumeState` the step folder also holds
``resume_state.json`` + ``.npz`` (random generators, episode replays; see
:mod:`tubeclimb.experiments.rng_state`), hashed like the rest. The model is then saved
without flushing MD3QN's pending target updates, which that state records: a save changes no
number of the run.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from tubeclimb.config.base import ConfigError
from tubeclimb.experiments.buffer_io import read_buffer_meta, save_buffer
from tubeclimb.experiments.model_io import read_model_data
from tubeclimb.experiments.rng_state import STATE_JSON, ResumeState, save_state, unflushed

MANIFEST = "manifest.json"
MODEL_FILE = "model.zip"
#: Run files copied into each checkpoint: what the run knew at its step.
RUN_FILES = ("evaluations.npz", "best_model.zip")
FORMAT = 1


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint that passed :func:`read_checkpoint`'s checks."""

    folder: Path
    num_timesteps: int
    episodes: int
    files: dict[str, str]
    monitor_bytes: dict[str, int]

    @property
    def model_file(self) -> Path:
        return self.folder / MODEL_FILE

    @property
    def has_buffer(self) -> bool:
        return "replay_buffer.npz" in self.files

    @property
    def has_resume_state(self) -> bool:
        return STATE_JSON in self.files

    def run_file(self, name: str) -> Path | None:
        """The checkpoint's copy of run file ``name`` (None when the run had none yet)."""
        return self.folder / name if name in self.files else None


def save_checkpoint(
    model: BaseAlgorithm,
    checkpoints: Path,
    run_path: Path,
    monitor_bytes: dict[str, int],
    state: ResumeState | None = None,
) -> Path:
    """Write the checkpoint of ``model`` at ``model.num_timesteps`` (see the module);
    ``monitor_bytes``: the monitor CSVs' lengths at that step; ``state``: what an exact resume
    needs besides (saved with it, the model's target networks are saved unflushed)."""
    step = int(model.num_timesteps)
    checkpoints.mkdir(parents=True, exist_ok=True)
    name = f"step_{step:09d}"
    staging = checkpoints / f".{name}.tmp"
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    if state is None:
        model.save(staging / MODEL_FILE)
    else:
        with unflushed(model):
            model.save(staging / MODEL_FILE)
        save_state(state, staging)
    if isinstance(model, OffPolicyAlgorithm) and model.replay_buffer is not None:
        save_buffer(model.replay_buffer, staging, step)
    for run_file in RUN_FILES:
        if (run_path / run_file).is_file():
            shutil.copyfile(run_path / run_file, staging / run_file)
    files = {p.name: _sha256(p) for p in sorted(staging.iterdir())}
    final = checkpoints / name
    if final.exists():
        shutil.rmtree(final)
    os.replace(staging, final)
    manifest = {
        "format": FORMAT,
        "folder": name,
        "num_timesteps": step,
        "episodes": int(getattr(model, "_episode_num", 0)),
        "exact": bool(state is not None and state.exact),
        "files": files,
        "monitor_bytes": dict(monitor_bytes),
    }
    tmp = checkpoints / f".{MANIFEST}.tmp"
    tmp.write_text(json.dumps(manifest, indent=1), encoding="utf-8")
    os.replace(tmp, checkpoints / MANIFEST)
    for other in checkpoints.iterdir():
        if other.name not in (name, MANIFEST) and other.is_dir():
            shutil.rmtree(other, ignore_errors=True)
    return final


def read_checkpoint(checkpoints: Path) -> Checkpoint:
    """The current checkpoint, verified (one-line :class:`ConfigError` otherwise)."""
    path = checkpoints / MANIFEST
    if not path.is_file():
        legacy = checkpoints / "last_model.zip"
        hint = " (saved by an older version: restart the run)" if legacy.exists() else ""
        raise ConfigError(f"{checkpoints}: no checkpoint to resume from ({MANIFEST} missing){hint}")
    try:
        manifest: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        folder = checkpoints / str(manifest["folder"])
        step = int(manifest["num_timesteps"])
        files = {str(k): str(v) for k, v in dict(manifest["files"]).items()}
        monitors = {str(k): int(v) for k, v in dict(manifest.get("monitor_bytes", {})).items()}
        episodes = int(manifest.get("episodes", 0))
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ConfigError(f"{path}: unreadable checkpoint manifest ({exc})") from None
    if MODEL_FILE not in files:
        raise ConfigError(f"{path}: the checkpoint lists no {MODEL_FILE}")
    for name, digest in files.items():
        file = folder / name
        if not file.is_file():
            raise ConfigError(f"{file}: missing; the checkpoint of step {step} is incomplete")
        if _sha256(file) != digest:
            raise ConfigError(f"{file}: does not match the checkpoint of step {step} (hash)")
    model_step = read_model_data(folder / MODEL_FILE).get("num_timesteps")
    if model_step != step:
        raise ConfigError(f"{folder / MODEL_FILE}: model of step {model_step}, checkpoint {step}")
    if "replay_buffer.json" in files:
        buffer_step = read_buffer_meta(folder).get("step")
        if buffer_step != step:
            raise ConfigError(f"{folder}: replay buffer of step {buffer_step}, checkpoint {step}")
    return Checkpoint(folder, step, episodes, files, monitors)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
