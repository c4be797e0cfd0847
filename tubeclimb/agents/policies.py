"""Q-network and policy of MD3QN: dueling, per-leg, masked greedy choice.

Design decision, dueling mean: ``Q(s, a) = V(s) + A(s, a) - mean_a' A(s, a')`` with the mean over
**all** N actions, and the mask applied **after** this aggregation. Why:

- it is the paper's network: the mask layer sits "behind the output layer", so the network,
  aggregation included, never sees the mask, and D3QN and MD3QN have the same network;
- the offset ``mean A`` is one number per state, so the masked argmax (acting and the double-Q
  choice) is the same as with a mean over valid actions; both parametrise the same functions on
  the valid actions, and only how Q splits into V and A differs;
- it is defined in a dead end (no valid action), where a mean over valid actions is 0/0.

Per-leg routing reads the swing-leg one-hot from the raw observation at ``swing_slice``
(``tubeclimb.env.SWING_ONEHOT``, 12:16 by default), so the network does not depend on N; it
needs a flat ``Box`` observation. The three policies are SB3's three DQN policies (features
extractors ``FlattenExtractor``, ``NatureCNN``, ``CombinedExtractor``) with these networks:
``MlpPolicy`` (:class:`MD3QNPolicy`), ``CnnPolicy`` (:class:`MD3QNCnnPolicy`) and
``MultiInputPolicy`` (:class:`MD3QNMultiInputPolicy`).
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np
import torch as th
from gymnasium import spaces
from numpy.typing import NDArray
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import PyTorchObs, Schedule
from stable_baselines3.dqn.policies import CnnPolicy, DQNPolicy, MultiInputPolicy, QNetwork
from torch import nn

from tubeclimb.agents.masking import as_mask_tensor, masked_argmax, masked_argmax_from_host
from tubeclimb.agents.networks import LegQHead
from tubeclimb.agents.torch_speed import first_parameter_device, set_training_flags

#: Where the swing-leg one-hot sits in TubeClimb observations (``tubeclimb.env.SWING_ONEHOT``).
DEFAULT_SWING_SLICE = (12, 16)
N_LEGS = 4


class MaskedQNetwork(QNetwork):
    """SB3 ``QNetwork`` with a :class:`LegQHead` and a masked greedy ``_predict``.

    :param dueling: V + A - mean(A) head instead of a plain linear Q output.
    :param per_leg: one network per leg, chosen by the swing-leg one-hot (the paper's four
        networks); False uses one network for every leg.
    :param share_trunk: with ``per_leg``, share the hidden layers and keep per-leg output layers.
    :param swing_slice: ``(start, stop)`` of the swing-leg one-hot in the observation.
    """

    q_net: LegQHead  # type: ignore[assignment]

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        net_arch: list[int] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        dueling: bool = True,
        per_leg: bool = True,
        share_trunk: bool = False,
        swing_slice: tuple[int, int] = DEFAULT_SWING_SLICE,
    ) -> None:
        # QNetwork.__init__ would build (and randomly initialise) a plain MLP we replace anyway;
        # skipping it keeps the parameter list and the torch random stream free of it.
        BasePolicy.__init__(
            self,
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
        )
        self.net_arch = [64, 64] if net_arch is None else list(net_arch)
        self.activation_fn = activation_fn
        self.features_dim = features_dim
        self.dueling = dueling
        self.per_leg = per_leg
        self.share_trunk = share_trunk
        self.swing_slice = (int(swing_slice[0]), int(swing_slice[1]))
        if per_leg:
            check_swing_slice(self.swing_slice, observation_space)
        self.q_net = LegQHead(
            features_dim,
            int(action_space.n),
            self.net_arch,
            activation_fn,
            dueling=dueling,
            n_legs=N_LEGS if per_leg else 1,
            share_trunk=share_trunk,
        )

    def swing_legs_on_host(self, obs: th.Tensor) -> NDArray[np.int64] | None:
        """Index 0..3 of the swing leg of every observation (B,), from its one-hot, as a host
        array: what :class:`LegQHead` routes on (None with a single network: nothing to route)."""
        if not self.per_leg:
            return None
        start, stop = self.swing_slice
        return obs[:, start:stop].detach().cpu().numpy().argmax(axis=1)

    def forward(self, obs: PyTorchObs, legs: NDArray[np.int64] | None = None) -> th.Tensor:
        """Q-values (B, N); invalid actions are not masked here (only in the argmax).

        ``legs``: :meth:`swing_legs_on_host` of these same observations, when already known.
        """
        return self.q_net.aggregate(self.raw(obs, legs))

    def raw(self, obs: PyTorchObs, legs: NDArray[np.int64] | None = None) -> th.Tensor:
        """The head's outputs (B, n_out) before the dueling aggregation (see :class:`LegQHead`)."""
        features = self.extract_features(obs, self.features_extractor)
        if legs is None and self.per_leg:
            assert isinstance(obs, th.Tensor)  # per-leg networks take flat observations only
            legs = self.swing_legs_on_host(obs)
        return self.q_net.raw(features, legs)

    def action_values(
        self, obs: PyTorchObs, actions: th.Tensor, legs: NDArray[np.int64] | None = None
    ) -> th.Tensor:
        """``self(obs).gather(1, actions)`` (B, 1), the same floats without the (B, N) table."""
        return self.q_net.aggregate_at(self.raw(obs, legs), actions)

    def _predict(
        self,
        observation: PyTorchObs,
        deterministic: bool = True,
        action_masks: np.ndarray | th.Tensor | None = None,
    ) -> th.Tensor:
        q_values = self(observation)
        if action_masks is None:
            return q_values.argmax(dim=1)
        if isinstance(action_masks, np.ndarray):
            rows = action_masks.astype(bool, copy=False).reshape(-1, q_values.shape[1])
            return masked_argmax_from_host(q_values, rows)
        masks = as_mask_tensor(action_masks, q_values.shape[1], q_values.device)
        return masked_argmax(q_values, masks).reshape(-1)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            dueling=self.dueling,
            per_leg=self.per_leg,
            share_trunk=self.share_trunk,
            swing_slice=self.swing_slice,
        )
        return data


class MD3QNPolicy(DQNPolicy):
    """DQN policy whose online and target networks are :class:`MaskedQNetwork`.

    The extra kwargs go into ``net_args`` (so both networks get them) and into
    ``_get_constructor_parameters`` (so a saved policy is rebuilt identically).
    ``predict`` accepts ``action_masks`` like sb3-contrib's maskable policies.
    """

    q_net: MaskedQNetwork
    q_net_target: MaskedQNetwork

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Discrete,
        lr_schedule: Schedule,
        *,
        dueling: bool = True,
        per_leg: bool = True,
        share_trunk: bool = False,
        swing_slice: tuple[int, int] = DEFAULT_SWING_SLICE,
        **kwargs: Any,
    ) -> None:
        """The head options, then the arguments of the SB3 policy class this one extends
        (``DQNPolicy``, ``CnnPolicy`` or ``MultiInputPolicy``: net_arch, features extractor,
        optimizer, ...)."""
        # Four networks mean four times the parameters; the fused Adam kernel (same update
        # rule) halves the optimizer's share of a training step on CPU.
        optimizer_class = kwargs.get("optimizer_class", th.optim.Adam)
        if kwargs.get("optimizer_kwargs") is None and optimizer_class in (
            th.optim.Adam,
            th.optim.AdamW,
        ):
            kwargs["optimizer_kwargs"] = {"fused": True}
        self._online_modules: list[nn.Module] | None = None  # filled on first mode switch
        # DQNPolicy.__init__ builds the networks, so the head options must exist before it runs.
        self.head_kwargs = {
            "dueling": dueling,
            "per_leg": per_leg,
            "share_trunk": share_trunk,
            "swing_slice": (int(swing_slice[0]), int(swing_slice[1])),
        }
        super().__init__(observation_space, action_space, lr_schedule, **kwargs)

    def _build(self, lr_schedule: Schedule) -> None:
        self.net_args.update(self.head_kwargs)
        super()._build(lr_schedule)

    def make_q_net(self) -> MaskedQNetwork:
        net_args = self._update_features_extractor(self.net_args, features_extractor=None)
        return MaskedQNetwork(**net_args).to(self.device)

    def _predict(
        self,
        obs: PyTorchObs,
        deterministic: bool = True,
        action_masks: np.ndarray | th.Tensor | None = None,
    ) -> th.Tensor:
        return self.q_net._predict(obs, deterministic=deterministic, action_masks=action_masks)

    def predict(
        self,
        observation: np.ndarray | dict[str, np.ndarray],
        state: tuple[np.ndarray, ...] | None = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = False,
        action_masks: np.ndarray | None = None,
    ) -> tuple[np.ndarray, tuple[np.ndarray, ...] | None]:
        """Greedy action per observation, among valid ones when ``action_masks`` is given."""
        self.set_training_mode(False)
        obs_tensor, vectorized_env = self.obs_to_tensor(observation)
        with th.no_grad():
            actions = self._predict(
                obs_tensor, deterministic=deterministic, action_masks=action_masks
            )
        shape = cast(tuple[int, ...], self.action_space.shape)  # set for every Box/Discrete
        actions_np = actions.cpu().numpy().reshape((-1, *shape))
        if not vectorized_env:
            actions_np = actions_np.squeeze(axis=0)
        return actions_np, state

    @property
    def device(self) -> th.device:
        """SB3's ``BaseModel.device``, read every acting step by ``obs_to_tensor``
        (:func:`~tubeclimb.agents.torch_speed.first_parameter_device`)."""
        q_net = self._modules.get("q_net")
        if not isinstance(q_net, MaskedQNetwork):  # while the networks are being built
            return super().device
        return first_parameter_device(q_net.q_net)

    def set_training_mode(self, mode: bool) -> None:
        """DQNPolicy's (train/eval mode of the online network), through
        :func:`~tubeclimb.agents.torch_speed.set_training_flags`: SB3 switches modes twice per
        step, and four networks have many modules."""
        if self.training == mode and self.q_net.training == mode:
            return
        if self._online_modules is None:
            self._online_modules = list(self.q_net.modules())
        set_training_flags(self._online_modules, mode)
        self.training = mode

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(self.head_kwargs)
        return data


class MD3QNCnnPolicy(MD3QNPolicy, CnnPolicy):
    """SB3's DQN ``CnnPolicy`` (``NatureCNN`` features) with MD3QN's networks (no per-leg
    networks: they need a flat observation)."""


class MD3QNMultiInputPolicy(MD3QNPolicy, MultiInputPolicy):
    """SB3's DQN ``MultiInputPolicy`` (``Dict`` observations, ``CombinedExtractor``) with
    MD3QN's networks (no per-leg networks: they need a flat observation)."""


def check_swing_slice(swing_slice: tuple[int, int], observation_space: spaces.Space) -> None:
    """Per-leg routing needs a 4-wide slice inside a flat observation."""
    start, stop = swing_slice
    shape = getattr(observation_space, "shape", None)
    if not shape or len(shape) != 1:
        raise ValueError(
            "per_leg networks need a flat Box observation holding the swing one-hot "
            f"(observation space: {type(observation_space).__name__} of shape {shape})"
        )
    if stop - start != N_LEGS or start < 0 or stop > shape[0]:
        raise ValueError(
            f"per_leg networks route on the swing one-hot: swing_slice {swing_slice} must "
            f"span {N_LEGS} entries of the observation (size {shape[0]})"
        )
