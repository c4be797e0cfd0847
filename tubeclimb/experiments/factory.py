"""Agent config -> SB3 model (new or loaded), for every algorithm the experiments know."""

from __future__ import annotations

from pathlib import Path

from sb3_contrib import MaskablePPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import VecEnv
from torch import nn

from tubeclimb.agents import MD3QN
from tubeclimb.config.agent import AgentConfig, DQNFamilyConfig
from tubeclimb.config.base import ConfigError
from tubeclimb.env import MASK_START, SWING_ONEHOT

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
    """A fresh model of ``cfg`` on ``env``; the per-leg routing reads ``tubeclimb.env``'s slice,
    and ``predict`` without masks the observation's landability flags (so SB3's own
    ``evaluate_policy`` and ``EvalCallback`` score a masked MD3QN as it acts)."""
    policy_kwargs = {"net_arch": list(cfg.net_arch), "activation_fn": ACTIVATIONS[cfg.activation]}
    log = None if tensorboard_log is None else str(tensorboard_log)
    if isinstance(cfg, DQNFamilyConfig):
        n_actions = getattr(env.action_space, "n", None)  # TubeClimb: the N flags' count
        mask_slice = None if n_actions is None else (MASK_START, MASK_START + int(n_actions))
        try:
            return MD3QN(
                "MlpPolicy",
                env,
                policy_kwargs=policy_kwargs,
                swing_slice=(SWING_ONEHOT.start, SWING_ONEHOT.stop),
                mask_slice=mask_slice,
                seed=seed,
                tensorboard_log=log,
                verbose=verbose,
                **cfg.sb3_kwargs(),
            )
        except ValueError as exc:  # a flag combination MD3QN rejects, or an env it cannot use
            raise ConfigError(f"agent config: {exc}") from exc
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
