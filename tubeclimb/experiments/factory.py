"""Agent config -> SB3 model (new or loaded), for every algorithm the experiments know."""

from __future__ import annotations

from pathlib import Path

from sb3_contrib import MaskablePPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from tubeclimb.agents import MD3QN
from tubeclimb.config.agent import AgentConfig, DQNFamilyConfig
from tubeclimb.env import SWING_ONEHOT

ACTIVATIONS: dict[str, type[nn.Module]] = {
    "relu": nn.ReLU,
    "tanh": nn.Tanh,
    "elu": nn.ELU,
    "leaky_relu": nn.LeakyReLU,
}


def algorithm_class(cfg: AgentConfig) -> type[BaseAlgorithm]:
    """:class:`MD3QN` for the DQN family, ``MaskablePPO`` otherwise."""
    return MD3QN if isinstance(cfg, DQNFamilyConfig) else MaskablePPO


def build_model(
    cfg: AgentConfig,
    env: VecEnv,
    seed: int | None,
    tensorboard_log: Path | None = None,
    verbose: int = 0,
) -> BaseAlgorithm:
    """A fresh model of ``cfg`` on ``env``; the per-leg routing reads ``tubeclimb.env``'s slice."""
    policy_kwargs = {"net_arch": list(cfg.net_arch), "activation_fn": ACTIVATIONS[cfg.activation]}
    log = None if tensorboard_log is None else str(tensorboard_log)
    if isinstance(cfg, DQNFamilyConfig):
        return MD3QN(
            "MlpPolicy",
            env,
            policy_kwargs=policy_kwargs,
            swing_slice=(SWING_ONEHOT.start, SWING_ONEHOT.stop),
            seed=seed,
            tensorboard_log=log,
            verbose=verbose,
            **cfg.sb3_kwargs(),
        )
    return MaskablePPO(
        "MlpPolicy",
        env,
        policy_kwargs=policy_kwargs,
        seed=seed,
        tensorboard_log=log,
        verbose=verbose,
        **cfg.sb3_kwargs(),
    )


def load_model(cfg: AgentConfig, path: Path, env: VecEnv | None = None) -> BaseAlgorithm:
    """Load a model saved by a run of ``cfg`` (every flag comes back from the file)."""
    return algorithm_class(cfg).load(path, env=env, device=cfg.device)
