"""Schema of an agent config (``agents/*.yaml``) and its mapping to stable-baselines3 arguments.

One file per agent variant, RL-Zoo style. A file may extend a base config with ``base: NAME``
(``agents/base/NAME.yaml``, or a path relative to the file): the base's keys come first, the
file's own keys replace them, and a base may have a base of its own. The five DQN-family
variants extend ``agents/base/dqn_family.yaml`` and name only their three flags, so the shared
hyperparameters live in one place; :func:`resolve_agent_data` does the merge, and a run
folder's ``config.yml`` records the merged, validated result (never the ``base:`` key). A base
is not an agent: ``--agent`` rejects it, since the schema's flag defaults would run it as some
variant under the base's name.

The DQN family (``algo: md3qn``) uses Algorithm 2's
hyperparameters under the paper's names; :meth:`DQNFamilyConfig.sb3_kwargs` is the one place
where they become SB3 / :class:`tubeclimb.agents.MD3QN` arguments:

=========================  ==================================  ================================
paper (Algorithm 2)        config key                          SB3 / MD3QN argument
=========================  ==================================  ================================
learning rate lr           ``learning_rate``                   ``learning_rate``
batch size bs              ``batch_size``                      ``batch_size``
discount gamma             ``discount``                        ``gamma``
attenuation start          ``epsilon_start``                   ``exploration_initial_eps``
attenuation rate           ``epsilon_decay``                   ``exploration_decay`` (MD3QN)
(per step or per episode)  ``epsilon_decay_unit``              ``exploration_decay_unit``
minimum attenuation        ``epsilon_min``                     ``exploration_final_eps``
target update freq         ``target_update_freq``              ``target_update_interval``
soft update tau            ``tau``                             ``tau``
experience pool size       ``replay_size``                     ``buffer_size``
"if len(M) >= bs" (start)  ``learning_starts`` (None = bs)     ``learning_starts``
max steps per episode      ``max_steps_per_episode``           the training env's step limit
max episodes               ``max_episodes``                    ``StopTrainingOnMaxEpisodes``
=========================  ==================================  ================================

Epsilon: the paper multiplies epsilon by its decay rate, ``eps = max(eps_min, eps_start *
rate ** count)``. SB3's DQN only has a linear ramp over ``exploration_fraction`` of the run, so
MD3QN implements the multiplicative rule itself (``exploration_decay``); ``count`` is the number
of environment steps (``epsilon_decay_unit: step``, one decay per foot move as in Algorithm 2's
inner loop) or of finished episodes (``episode``). Set ``epsilon_decay: null`` to use SB3's
linear schedule with ``exploration_fraction`` instead.

Algorithm 2 trains after every step (``train_freq: 1``, ``gradient_steps: 1``) and updates the
target network with Polyak averaging every ``target_update_freq`` steps.

Command-line overrides (``--set key=value``) go through :func:`apply_overrides`: the key must be
a field of the file's schema, the value is parsed as YAML and the whole config is validated
again, so a typo or a bad value is a one-line :class:`ConfigError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import yaml
from pydantic import Field, field_validator, model_validator

from tubeclimb.config.base import (
    PROJECT_ROOT,
    ConfigError,
    StrictModel,
    load_yaml,
    safe_load,
    validate,
)

#: Folder of the agent YAML files.
AGENTS_DIR = PROJECT_ROOT / "agents"
#: Folder of the base configs that agent files extend (``base: NAME``); not agents themselves.
BASES_DIR = AGENTS_DIR / "base"
#: The key of an agent file that names its base config (removed by the merge).
BASE_KEY = "base"

# Upper bounds of the sizes that allocate memory up front: beyond them torch or numpy fail
# with a traceback (or the machine swaps) before the first step, so they are config errors.
#: Replay capacity: 10 million transitions of a few hundred floats are already tens of GB.
MAX_REPLAY = 10_000_000
#: Minibatch size.
MAX_BATCH = 65_536
#: Width of one hidden layer.
MAX_LAYER_WIDTH = 16_384
#: Parallel training environments (each holds its own task state).
MAX_ENVS = 1024

Activation = Literal["relu", "tanh", "elu", "leaky_relu"]


class CommonAgentConfig(StrictModel):
    """Settings every agent shares: run length, network size, evaluation and checkpoints."""

    description: str = Field("", description="One line for humans.")
    total_timesteps: int = Field(
        gt=0, description="Training budget in environment steps (foot moves)."
    )
    max_episodes: int | None = Field(
        None, gt=0, description="Stop after this many training episodes (None: no limit)."
    )
    max_steps_per_episode: int | None = Field(
        None,
        gt=0,
        description="Step limit of training episodes (None: the task's termination.max_steps). "
        "Evaluation always uses the task's own limit.",
    )
    n_envs: int = Field(
        1, gt=0, le=MAX_ENVS, description="Parallel training environments (DummyVecEnv)."
    )
    net_arch: list[Annotated[int, Field(gt=0, le=MAX_LAYER_WIDTH)]] = Field(
        default_factory=lambda: [64, 64],
        description="Hidden layer widths (the paper: two layers of 64).",
    )
    activation: Activation = Field("relu", description="Activation after each hidden layer.")
    eval_freq: int = Field(
        5000, gt=0, description="Evaluate on the task's fixed episodes every this many env steps."
    )
    checkpoint_freq: int = Field(
        25000,
        gt=0,
        description="Save the model and replay buffer (for --resume) every this many env steps.",
    )
    device: str = Field(
        "cpu",
        description="torch device (cpu, auto, cuda, cuda:N); cpu is fastest for these small nets. "
        "A device this machine lacks is an error, not a silent fall-back to the CPU.",
    )

    #: Config key -> algorithm argument, where the two names differ (set by each schema).
    _sb3_names: ClassVar[dict[str, str]] = {}

    @field_validator("device")
    @classmethod
    def _device_exists(cls, value: str) -> str:
        """torch would raise a traceback for an unknown name, and SB3 quietly runs ``cuda`` on
        the CPU when there is no GPU while ``config.yml`` says cuda: both are checked here."""
        return check_device(value)

    @property
    def uses_masking(self) -> bool:
        """Whether the agent acts on valid actions only (so evaluation passes it the masks)."""
        return True

    def sb3_kwargs(self) -> dict[str, Any]:
        """The schema's own fields (not the shared run settings, except ``device``) under
        their algorithm argument names: a new schema field reaches the algorithm, renamed
        through ``_sb3_names`` if needed, or fails loudly as an unknown argument."""
        shared = set(CommonAgentConfig.model_fields) - {"device"}
        own = self.model_dump(exclude=shared | {"algo"})
        return {self._sb3_names.get(key, key): value for key, value in own.items()}


class DQNFamilyConfig(CommonAgentConfig):
    """DQN, Double DQN, Dueling DQN, D3QN and MD3QN: :class:`tubeclimb.agents.MD3QN` flags."""

    algo: Literal["md3qn"] = "md3qn"
    dueling: bool = Field(True, description="Dueling head V + A - mean(A).")
    double_q: bool = Field(True, description="Double-Q targets.")
    use_masking: bool = Field(True, description="Masked greedy, random and target choices.")
    per_leg: bool = Field(True, description="One network per leg (the paper's four networks).")
    share_trunk: bool = Field(
        False, description="With per_leg: shared hidden layers, per-leg output layers."
    )
    leg_batches: bool | None = Field(
        None,
        description="With per_leg: each gradient step trains the leg that just moved, on a "
        "batch of that leg's transitions (false: mixed batches). null: the value of per_leg.",
    )
    learning_rate: float = Field(gt=0.0, description="Adam learning rate (paper: lr).")
    batch_size: int = Field(gt=0, le=MAX_BATCH, description="Minibatch size (paper: bs).")
    discount: float = Field(gt=0.0, le=1.0, description="Discount factor gamma.")
    epsilon_start: float = Field(ge=0.0, le=1.0, description="Initial epsilon.")
    epsilon_decay: float | None = Field(
        gt=0.0,
        le=1.0,
        description="Multiplicative epsilon decay rate (paper); null: SB3's linear schedule.",
    )
    epsilon_decay_unit: Literal["step", "episode"] = Field(
        "step", description="What one decay factor is applied per: env step or episode."
    )
    epsilon_min: float = Field(ge=0.0, le=1.0, description="Minimum epsilon.")
    exploration_fraction: float = Field(
        0.1,
        gt=0.0,
        le=1.0,
        description="Only when epsilon_decay is null: share of the run of SB3's linear ramp.",
    )
    target_update_freq: int = Field(
        gt=0, description="Polyak target update every this many env steps (paper: freq)."
    )
    tau: float = Field(gt=0.0, le=1.0, description="Polyak coefficient (1 = hard copy).")
    replay_size: int = Field(
        gt=0, le=MAX_REPLAY, description="Replay memory capacity, transitions."
    )
    learning_starts: int | None = Field(
        None, ge=0, description="Random (masked) warm-up steps before training; None: batch_size."
    )
    train_freq: int = Field(1, gt=0, description="Env steps between gradient updates.")
    gradient_steps: int = Field(1, gt=0, description="Gradient steps per update.")
    max_grad_norm: float = Field(10.0, gt=0.0, description="Gradient-norm clip.")

    @model_validator(mode="before")
    @classmethod
    def _leg_batches_follow_per_leg(cls, data: Any) -> Any:
        """``leg_batches: null`` (the default) becomes the value of ``per_leg``, as MD3QN
        resolves it: ``--set per_leg=false`` alone is then a consistent config (a fixed
        ``true`` made it an error), and ``config.yml`` records the value training used."""
        if isinstance(data, dict) and data.get("leg_batches") is None:
            per_leg = data.get("per_leg", cls.model_fields["per_leg"].default)
            if isinstance(per_leg, bool):  # anything else fails per_leg's own validation
                data = {**data, "leg_batches": per_leg}
        return data

    @property
    def uses_masking(self) -> bool:
        """The ``use_masking`` flag (only MD3QN and masked variants act on valid actions)."""
        return self.use_masking

    #: Paper name -> MD3QN argument (the module table); the other fields keep their names.
    _sb3_names: ClassVar[dict[str, str]] = {
        "discount": "gamma",
        "epsilon_start": "exploration_initial_eps",
        "epsilon_decay": "exploration_decay",
        "epsilon_decay_unit": "exploration_decay_unit",
        "epsilon_min": "exploration_final_eps",
        "target_update_freq": "target_update_interval",
        "replay_size": "buffer_size",
    }

    def sb3_kwargs(self) -> dict[str, Any]:
        """Constructor arguments of :class:`tubeclimb.agents.MD3QN` (see the module table)."""
        kwargs = super().sb3_kwargs()
        if self.learning_starts is None:
            kwargs["learning_starts"] = self.batch_size
        return kwargs


class MaskablePPOConfig(CommonAgentConfig):
    """sb3-contrib's MaskablePPO, the on-policy masked baseline (its own argument names)."""

    algo: Literal["maskable_ppo"] = "maskable_ppo"
    learning_rate: float = Field(3e-4, gt=0.0, description="Adam learning rate.")
    n_steps: int = Field(1024, gt=1, description="Rollout length per env before an update.")
    batch_size: int = Field(64, gt=1, description="Minibatch size.")
    n_epochs: int = Field(10, gt=0, description="Passes over each rollout.")
    discount: float = Field(0.99, gt=0.0, le=1.0, description="Discount factor gamma.")
    gae_lambda: float = Field(0.95, gt=0.0, le=1.0, description="GAE lambda.")
    clip_range: float = Field(0.2, gt=0.0, description="PPO clip range.")
    ent_coef: float = Field(0.0, ge=0.0, description="Entropy bonus coefficient.")
    vf_coef: float = Field(0.5, ge=0.0, description="Value-loss coefficient.")
    max_grad_norm: float = Field(0.5, gt=0.0, description="Gradient-norm clip.")

    #: The rest are ``sb3_contrib.MaskablePPO`` arguments under their own names.
    _sb3_names: ClassVar[dict[str, str]] = {"discount": "gamma"}


AgentConfig = DQNFamilyConfig | MaskablePPOConfig


def check_device(value: str) -> str:
    """``value`` when it names a torch device this machine has (``auto`` always does)."""
    name = value.strip()
    if name in ("cpu", "auto"):
        return name
    import torch

    here = ["cpu", "auto"]
    n_cuda = torch.cuda.device_count() if torch.cuda.is_available() else 0
    here += ["cuda"] + [f"cuda:{k}" for k in range(n_cuda)] if n_cuda else []
    mps = getattr(torch.backends, "mps", None)
    if mps is not None and mps.is_available():
        here.append("mps")
    allowed = f"(allowed on this machine: {', '.join(here)})"
    try:
        device = torch.device(name)
    except (RuntimeError, ValueError, TypeError):
        raise ValueError(f"not a torch device {allowed}") from None
    if device.type == "cuda":
        if n_cuda == 0:
            raise ValueError(f"CUDA is not available on this machine {allowed}")
        if device.index is not None and device.index >= n_cuda:
            raise ValueError(f"this machine has {n_cuda} CUDA device(s) {allowed}")
    elif device.type == "mps" and "mps" not in here:
        raise ValueError(f"MPS is not available on this machine {allowed}")
    elif device.type not in ("cpu", "cuda", "mps"):
        raise ValueError(f"device type {device.type!r} is not supported {allowed}")
    return name


_SCHEMAS: dict[str, type[DQNFamilyConfig] | type[MaskablePPOConfig]] = {
    "md3qn": DQNFamilyConfig,
    "maskable_ppo": MaskablePPOConfig,
}


def known_agents() -> list[str]:
    """Names of the agent configs in ``agents/`` (the bases in ``agents/base/`` are not)."""
    return sorted(p.stem for p in AGENTS_DIR.glob("*.yaml"))


def known_bases() -> list[str]:
    """Names of the base configs in ``agents/base/``."""
    return sorted(p.stem for p in BASES_DIR.glob("*.yaml"))


def base_path(name: str, child: Path) -> Path:
    """The file a ``base: NAME`` in ``child`` names: ``agents/base/NAME.yaml`` for a bare
    name, else a path relative to ``child``'s folder (one-line error when it is missing)."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml") or len(candidate.parts) > 1:
        path = candidate if candidate.is_absolute() else child.parent / candidate
    else:
        path = BASES_DIR / f"{name}.yaml"
    if not path.is_file():
        raise ConfigError(
            f"{child}: {BASE_KEY}: {name!r} not found (no {path}; known bases: "
            f"{', '.join(known_bases()) or 'none'})"
        )
    return path


def resolve_agent_data(path: str | Path) -> dict[str, Any]:
    """The mapping an agent file stands for: its base's keys (recursively), then its own.

    The merge is shallow (every agent key holds a scalar or a list), so a file replaces a base
    value whole. A ``base:`` cycle or a missing base is a one-line :class:`ConfigError` naming
    the file that refers to it.
    """
    chain: list[Path] = []
    file = Path(path)
    layers: list[dict[str, Any]] = []
    while True:
        key = file.resolve()
        if key in chain:
            loop = " -> ".join(p.name for p in [*chain[chain.index(key) :], key])
            raise ConfigError(f"{file}: {BASE_KEY}: cycle of base configs ({loop})")
        chain.append(key)
        data = load_yaml(file)
        if BASE_KEY not in data:
            layers.append(data)
            break
        name = data.pop(BASE_KEY)
        layers.append(data)
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(
                f"{file}: {BASE_KEY}: must name a base config (a file of {BASES_DIR} or a "
                f"path), got {name!r}"
            )
        file = base_path(name.strip(), file)
    merged: dict[str, Any] = {}
    for layer in reversed(layers):
        merged.update(layer)
    return merged


def agent_path(name_or_path: str | Path) -> Path:
    """``agents/<name>.yaml`` for a bare name, else the path itself."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    candidate = AGENTS_DIR / f"{name_or_path}.yaml"
    if not candidate.is_file():
        raise ConfigError(
            f"agent {str(name_or_path)!r}: not found; known agents: {', '.join(known_agents())}"
        )
    return candidate


def parse_overrides(pairs: list[str] | None) -> dict[str, Any]:
    """``["key=value", ...]`` to a dict; values parsed as YAML (``true``, ``1e-3``, ``[64]``)."""
    result: dict[str, Any] = {}
    for pair in pairs or []:
        key, sep, raw = pair.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {pair!r}: expected key=value")
        try:
            result[key] = safe_load(raw) if raw.strip() else None
        except yaml.YAMLError:
            raise ConfigError(f"--set {key}: value {raw!r} is not valid YAML") from None
    return result


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any], source: str) -> AgentConfig:
    """Validate ``data`` updated with ``overrides``; unknown keys name the allowed ones."""
    schema = _schema_for(data, source)
    allowed = sorted(schema.model_fields)
    for key in overrides:
        if key not in schema.model_fields or key == "algo":
            choices = ", ".join(k for k in allowed if k != "algo")
            raise ConfigError(f"--set {key}: unknown key for {source}; allowed: {choices}")
    merged = {**data, **overrides}
    label = f"{source} (with --set)" if overrides else source
    return validate(schema, merged, label)


def load_agent_config(
    name_or_path: str | Path, overrides: list[str] | dict[str, Any] | None = None
) -> AgentConfig:
    """Load ``agents/<name>.yaml`` (or a path) and apply ``--set`` overrides."""
    path = agent_path(name_or_path)
    if path.resolve().parent == BASES_DIR.resolve():
        raise ConfigError(
            f"{path}: a base config, not an agent (the variants that extend it are; known "
            f"agents: {', '.join(known_agents())})"
        )
    data = resolve_agent_data(path)
    parsed = overrides if isinstance(overrides, dict) else parse_overrides(overrides)
    return apply_overrides(data, parsed, str(path))


def _schema_for(
    data: dict[str, Any], source: str
) -> type[DQNFamilyConfig] | type[MaskablePPOConfig]:
    algo = data.get("algo", "md3qn")
    if algo not in _SCHEMAS:
        raise ConfigError(f"{source}: algo: must be one of {', '.join(_SCHEMAS)} (got {algo!r})")
    return _SCHEMAS[algo]
