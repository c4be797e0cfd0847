"""What a checkpoint needs, besides model and replay buffer, for a bit-exact resume.

The future of a training run, once a step is stored and trained on, is determined by:

- the random generators: numpy's global one (DQN's epsilon coins, replay sampling, PPO's
  minibatch permutation), torch's (PPO's action sampling), Python's ``random``, the action
  space's own generator (MD3QN's masked random moves);
- each training environment's state. Rather than serialise an environment's internals, the
  :class:`EpisodeRecorder` wrapper keeps how its current episode began (the reset seed, or the
  state of the environment's ``np_random`` right before the reset) and the actions taken since;
  on resume the same reset and the same actions rebuild the episode, wrappers (``Monitor``,
  ``TimeLimit``) included. This holds for any environment that is a function of its generator
  and its actions, as TubeClimbEnv is (its episodes are drawn from ``self.np_random`` at reset);
- what SB3 keeps between steps and does not save: ``_last_episode_starts`` (PPO's value
  bootstrapping), and MD3QN's pending per-leg Polyak steps (:mod:`tubeclimb.agents.targets`).
  The checkpoint stores the target networks as they are, with the pending counts, so saving
  never flushes them: a save then changes no arithmetic of the run.

Counters, epsilon, schedules' progress and the optimizer state are in ``model.zip`` already.

Everything is JSON (bit-generator states are plain dicts) plus an ``.npz`` read with
``allow_pickle=False`` (torch's state as ``uint8``, the last observation to check the replay);
nothing executes code when loaded. A state is ``exact`` when it was captured where model,
buffer and environments agree (a rollout boundary, after the training of its last step);
error-path checkpoints are not, and resume from them starts fresh episodes instead.
"""

from __future__ import annotations

import json
import random
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from tubeclimb.config.base import ConfigError

STATE_JSON = "resume_state.json"
STATE_ARRAYS = "resume_state.npz"
FORMAT = 1


# ------------------------------------------------------------------ JSON for generator states
def _to_json(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return {"__ndarray__": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, dict):
        return {str(k): _to_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_to_json(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _from_json(value: Any) -> Any:
    if isinstance(value, dict):
        if "__ndarray__" in value:
            return np.asarray(value["__ndarray__"], dtype=value["dtype"])
        return {k: _from_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_from_json(v) for v in value]
    return value


def generator_from_state(state: dict[str, Any]) -> np.random.Generator:
    """A numpy ``Generator`` whose bit generator is in ``state`` (as ``bit_generator.state``)."""
    name = str(state["bit_generator"])
    bit_class = getattr(np.random, name, None)
    if not (isinstance(bit_class, type) and issubclass(bit_class, np.random.BitGenerator)):
        raise ConfigError(f"unknown bit generator {name!r} in the resume state")
    bits = bit_class()
    bits.state = state
    return np.random.Generator(bits)


# ------------------------------------------------------------------ episodes
class EpisodeRecorder(gym.Wrapper):
    """Keeps how the current episode began and its actions; replays them once armed.

    Placed outermost (the VecEnv calls it), so a replay goes through every inner wrapper.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.episode_start: dict[str, Any] = {"seed": None, "rng": None, "options": None}
        self.actions: list[Any] = []
        self._armed: dict[str, Any] | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        if self._armed is not None:
            return self._replay(self._armed)
        generator = getattr(self.env.unwrapped, "_np_random", None)
        self.episode_start = {
            "seed": None if seed is None else int(seed),
            "rng": None if generator is None else generator.bit_generator.state,
            "options": options,
        }
        self.actions = []
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> Any:
        self.actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def arm(self, start: dict[str, Any], actions: list[Any]) -> None:
        """The next ``reset`` begins the episode ``start`` describes and replays ``actions``."""
        self._armed = {"start": start, "actions": actions}

    def _replay(self, armed: dict[str, Any]) -> Any:
        self._armed = None
        start = armed["start"]
        if start["seed"] is None and start["rng"] is not None:
            self.env.unwrapped.np_random = generator_from_state(start["rng"])
        obs, info = self.reset(seed=start["seed"], options=start["options"])
        if start["seed"] is None:  # what reset recorded is the restored state: keep it
            self.episode_start = start
        for action in armed["actions"]:
            obs, _, terminated, truncated, _ = self.step(action)
            if terminated or truncated:
                raise ConfigError("the environment did not replay its episode (it ended early)")
        return obs, info

    def state(self) -> dict[str, Any]:
        """JSON: the episode's start and actions."""
        return {
            "start": _to_json(self.episode_start),
            "actions": [{"value": a.tolist(), "dtype": str(a.dtype)} for a in self.actions],
        }

    def generator_state(self) -> dict[str, Any] | None:
        generator = getattr(self.env.unwrapped, "_np_random", None)
        return None if generator is None else _to_json(generator.bit_generator.state)


def install_recorders(venv: VecEnv) -> list[EpisodeRecorder] | None:
    """Wrap each environment of a ``DummyVecEnv`` (None for other VecEnvs: no exact resume)."""
    if not isinstance(venv, DummyVecEnv):
        return None
    venv.envs = [EpisodeRecorder(env) for env in venv.envs]
    return list(venv.envs)  # type: ignore[arg-type]


# ------------------------------------------------------------------ the whole state
@dataclass
class ResumeState:
    """What :func:`capture` records; :func:`save_state` / :func:`load_state` on disk."""

    data: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def exact(self) -> bool:
        return bool(self.data.get("exact"))


def capture(
    model: BaseAlgorithm, recorders: list[EpisodeRecorder] | None, exact: bool
) -> ResumeState:
    """The state of the run now (see the module); ``exact``: at a consistent boundary."""
    exact = exact and recorders is not None
    version, internal, gauss = random.getstate()
    data: dict[str, Any] = {
        "format": FORMAT,
        "exact": exact,
        "numpy": _to_json(np.random.get_state(legacy=False)),
        "python": {"version": version, "state": list(internal), "gauss": gauss},
        "action_space": _to_json(model.action_space.np_random.bit_generator.state),
        "pending_targets": _pending(model),
    }
    if recorders is not None:
        data["envs"] = [
            {**(r.state() if exact else {}), "generator": r.generator_state()} for r in recorders
        ]
    arrays = {"torch_rng": th.get_rng_state().numpy().copy()}
    starts = getattr(model, "_last_episode_starts", None)
    if starts is not None:
        arrays["last_episode_starts"] = np.asarray(starts)
    last_obs = getattr(model, "_last_obs", None)
    if isinstance(last_obs, np.ndarray):
        arrays["last_obs"] = last_obs
    return ResumeState(data, arrays)


def _pending(model: BaseAlgorithm) -> list[int] | None:
    lazy = getattr(model, "_lazy_targets", None)
    return None if lazy is None else [int(m) for m in lazy.pending]


@contextmanager
def unflushed(model: BaseAlgorithm) -> Iterator[None]:
    """``model.save`` inside stores MD3QN's target networks as they are (no flush: the
    pending counts go to the resume state), so saving changes nothing of the run."""
    lazy = getattr(model, "_lazy_targets", None)
    if lazy is None:
        yield
        return
    model._lazy_targets = None  # type: ignore[attr-defined]
    try:
        yield
    finally:
        model._lazy_targets = lazy  # type: ignore[attr-defined]


def save_state(state: ResumeState, folder: Path) -> None:
    (folder / STATE_JSON).write_text(json.dumps(state.data), encoding="utf-8")
    with (folder / STATE_ARRAYS).open("wb") as handle:
        np.savez(handle, **state.arrays)  # type: ignore[arg-type]


def load_state(folder: Path) -> ResumeState:
    """The resume state saved in ``folder`` (one-line error when unreadable)."""
    try:
        data = json.loads((folder / STATE_JSON).read_text(encoding="utf-8"))
        with np.load(folder / STATE_ARRAYS, allow_pickle=False) as npz:
            arrays = {name: npz[name] for name in npz.files}
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError("unknown format")
    except (OSError, ValueError, KeyError) as exc:
        raise ConfigError(f"{folder / STATE_JSON}: unreadable resume state ({exc})") from None
    return ResumeState(data, arrays)


# ------------------------------------------------------------------ restoring
def arm_environments(
    venv: VecEnv, recorders: list[EpisodeRecorder] | None, state: ResumeState
) -> None:
    """Before ``learn``: the reset SB3 makes at its start rebuilds the checkpoint's episodes
    (exact state), or starts fresh ones from each environment's generator, not from the seed."""
    if isinstance(venv, DummyVecEnv):
        venv._reset_seeds()  # load() seeded them again: the first reset would replay the start
    envs = state.data.get("envs")
    if recorders is None or envs is None or len(envs) != len(recorders):
        return
    for recorder, saved in zip(recorders, envs, strict=True):
        if state.exact:
            actions = [np.asarray(a["value"], dtype=a["dtype"])[()] for a in saved["actions"]]
            recorder.arm(_from_json(saved["start"]), actions)
        elif saved.get("generator") is not None:
            recorder.arm({"seed": None, "rng": _from_json(saved["generator"]), "options": None}, [])


def restore_generators(model: BaseAlgorithm, state: ResumeState) -> None:
    """At ``on_training_start`` (after SB3's first reset, before the first action): the random
    generators, the pending target steps and the episode starts of the checkpoint."""
    data = state.data
    np.random.set_state(_from_json(data["numpy"]))
    python = data["python"]
    random.setstate((python["version"], tuple(python["state"]), python["gauss"]))
    th.set_rng_state(th.from_numpy(np.array(state.arrays["torch_rng"], dtype=np.uint8)))
    model.action_space.np_random.bit_generator.state = _from_json(data["action_space"])
    pending = data.get("pending_targets")
    lazy = getattr(model, "_lazy_targets", None)
    if lazy is not None and pending is not None and len(pending) == len(lazy.pending):
        lazy.pending = [int(m) for m in pending]
    if not state.exact:
        return
    if "last_episode_starts" in state.arrays:
        model._last_episode_starts = state.arrays["last_episode_starts"].copy()
    saved_obs = state.arrays.get("last_obs")
    last_obs = getattr(model, "_last_obs", None)
    if (
        saved_obs is not None
        and isinstance(last_obs, np.ndarray)
        and not np.array_equal(saved_obs, last_obs)
    ):
        print(
            "tubeclimb: warning: the environments did not rebuild the checkpoint's "
            "observation; the resumed run will not match an uninterrupted one",
            file=sys.stderr,
        )
