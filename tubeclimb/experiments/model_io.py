"""Loading SB3 model files without executing anything they contain.

An SB3 ``.zip`` holds its tensors as ``.pth`` files, which SB3 reads with
``torch.load(weights_only=True)`` (safe), and a JSON ``data`` part in which every value that
is not plain JSON (spaces, policy class, schedules, ``policy_kwargs`` with its activation
class, the last observation...) is a base64 cloudpickle that ``load`` would unpickle: a crafted
file runs code. :func:`load_model_file` reads the JSON itself and hands SB3 a replacement for
every pickled entry (``custom_objects``), taken from a model freshly built from the run's
config on the given environment, so nothing is unpickled; the network layout
(``policy_kwargs``) always comes from the config. What the file may still set is
plain JSON (counters, flags, hyperparameters) and tensors. A file that is truncated, not a zip,
or a model of another config or action set is a one-line :class:`ConfigError`.
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv

from tubeclimb.config.agent import AgentConfig, DQNFamilyConfig
from tubeclimb.config.base import ConfigError

#: Pickled entries of the ``data`` part that must not come from the reference model: SB3
#: resets them anyway (``force_reset``) or rebuilds them on the first ``learn``.
RESET_ON_LOAD = (
    "_last_obs",
    "_last_episode_starts",
    "_last_original_obs",
    "ep_info_buffer",
    "ep_success_buffer",
)


def read_model_data(path: Path) -> dict[str, Any]:
    """The JSON ``data`` part of an SB3 model file (nothing unpickled)."""
    try:
        with zipfile.ZipFile(path) as archive:
            raw = archive.read("data")
            names = archive.namelist()
        data = json.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except (OSError, KeyError, ValueError, UnicodeDecodeError, zipfile.BadZipFile) as exc:
        raise ConfigError(f"{path}: not a model file ({_why(exc)})") from None
    if not isinstance(data, dict) or "policy.pth" not in names or "num_timesteps" not in data:
        raise ConfigError(f"{path}: not a model file (no policy or step count)")
    return data


def saved_shapes(data: dict[str, Any]) -> tuple[int | None, list[int] | None]:
    """Action count and observation shape, from the readable text SB3 stores beside each
    pickled space (None where the file does not say)."""
    action = data.get("action_space") or {}
    obs = data.get("observation_space") or {}
    n = action.get("n") if isinstance(action, dict) else None
    shape = obs.get("_shape") if isinstance(obs, dict) else None
    try:
        n_actions = None if n is None else int(n)
    except (TypeError, ValueError):
        n_actions = None
    return n_actions, (list(shape) if isinstance(shape, list) else None)


def check_fits(data: dict[str, Any], env: VecEnv, path: Path, env_name: str) -> None:
    """One-line error when ``env``'s actions or observations are not the model's."""
    n_actions, shape = saved_shapes(data)
    env_n = getattr(env.action_space, "n", None)
    env_shape = list(env.observation_space.shape or ())
    if n_actions is not None and env_n != n_actions:
        raise ConfigError(
            f"--env {env_name}: {env_n if env_n is not None else 'non-discrete'} actions, the "
            f"model in {path.name} has {n_actions}"
        )
    if shape is not None and env_shape != shape:
        raise ConfigError(
            f"--env {env_name}: observation shape {env_shape}, the model in {path.name} "
            f"expects {shape}"
        )


def load_model_file(cfg: AgentConfig, path: Path, env: VecEnv, env_name: str) -> BaseAlgorithm:
    """The model in ``path``, of the run config ``cfg``, attached to ``env`` (see module)."""
    from tubeclimb.experiments.factory import algorithm_class, build_model

    data = read_model_data(path)
    check_fits(data, env, path, env_name)
    pickled = [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]
    reference = _reference_model(cfg, env, build_model)
    custom: dict[str, Any] = {}
    for key in pickled:
        custom[key] = None if key in RESET_ON_LOAD else getattr(reference, key, None)
    custom["observation_space"] = env.observation_space
    custom["action_space"] = env.action_space
    # The network layout always comes from the run's config (a file of another layout then
    # fails on its tensor shapes), even where the file stores it as plain JSON.
    custom["policy_kwargs"] = reference.policy_kwargs
    try:
        return algorithm_class(cfg).load(path, env=env, device=cfg.device, custom_objects=custom)
    except (
        RuntimeError,
        ValueError,
        KeyError,
        TypeError,
        EOFError,
        OSError,
        pickle.UnpicklingError,
        zipfile.BadZipFile,
    ) as exc:
        raise ConfigError(f"{path}: not a model of this run ({_why(exc)})") from None


def _reference_model(cfg: AgentConfig, env: VecEnv, build: Any) -> BaseAlgorithm:
    """A model of ``cfg`` whose objects replace the file's pickles; built without touching the
    global random states (a tiny replay buffer: only its class matters)."""
    small = cfg.model_copy(update={"replay_size": 1}) if isinstance(cfg, DQNFamilyConfig) else cfg
    np_state = np.random.get_state()
    with th.random.fork_rng(devices=[]):
        try:
            return build(small, env, seed=None)
        except (ValueError, TypeError, KeyError) as exc:
            raise ConfigError(f"the agent cannot use this environment ({_why(exc)})") from None
        finally:
            np.random.set_state(np_state)


def _why(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0][:200] if text else type(exc).__name__
