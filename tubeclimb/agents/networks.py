"""The Q-value head: optional dueling aggregation, optionally one network per leg.

The paper trains "four separate MD3QN network models", one per leg, each with two hidden layers
of 64 and a linear output of N Q-values. Here they are four separate ``nn.Sequential`` MLPs
(:attr:`LegQHead.legs`), each built by SB3's ``create_mlp``, with their own parameters, so
an optimizer step that only one leg's loss reached leaves the other three exactly where they
were (no Adam momentum leaking into networks that got no gradient).

- Rows of one leg (a single observation when acting, a batch of one leg's transitions when
  training with ``leg_batches``) go through that leg's network alone: the cost of one network.
- Rows of several legs are split by leg and each part goes through its own network (a loop
  over the legs present); a leg's weights get gradients from its own rows only.

With one network the layers are ordinary ``nn.Linear`` built by SB3's ``create_mlp``, so a
non-dueling single network is SB3's ``QNetwork`` exactly (same initialisation, same outputs).
"""

from __future__ import annotations

import numpy as np
import torch as th
from numpy.typing import NDArray
from stable_baselines3.common.torch_layers import create_mlp
from torch import nn


def dueling_q_values(value: th.Tensor, advantage: th.Tensor) -> th.Tensor:
    """``Q = V + A - mean(A)`` with the mean over all actions; value (B, 1), advantage (B, N)."""
    # (V + A) - mean(A), the subtraction in place on the fresh sum: same floats, one table less.
    return (value + advantage).sub_(advantage.mean(dim=1, keepdim=True))


def dueling_action_values(value: th.Tensor, advantage: th.Tensor, actions: th.Tensor) -> th.Tensor:
    """``Q(s, a)`` (B, 1) of one action per row: ``dueling_q_values(value, advantage)
    .gather(1, actions)`` to the bit (same operations on the same numbers, in the same order),
    without building the (B, N) table and its gradient."""
    return (value + advantage.gather(1, actions)) - advantage.mean(dim=1, keepdim=True)


class LegQHead(nn.Module):
    """Features (B, F) and swing legs (B,) to Q-values (B, N).

    :param n_legs: number of networks (4: one per leg; 1: one network for every leg).
    :param share_trunk: with several networks, one shared hidden trunk and per-leg output layers.
    :param dueling: ``Q = V + A - mean(A)``, the mean over all N actions (the mask is applied
        after this aggregation; see :class:`tubeclimb.agents.policies.MaskedQNetwork`). V and A
        share one output layer (column 0 is V, 1..N is A): the same maps as two linear heads.
    """

    def __init__(
        self,
        features_dim: int,
        n_actions: int,
        net_arch: list[int],
        activation_fn: type[nn.Module],
        dueling: bool,
        n_legs: int,
        share_trunk: bool,
    ) -> None:
        super().__init__()
        self.n_legs = n_legs
        self.dueling = dueling
        self.share_trunk = share_trunk and n_legs > 1
        n_out = n_actions + 1 if dueling else n_actions
        last = net_arch[-1] if net_arch else features_dim
        if n_legs == 1 or self.share_trunk:  # hidden layers only (output_dim -1: none)
            self.trunk = nn.Sequential(*create_mlp(features_dim, -1, net_arch, activation_fn))
        if n_legs == 1:
            self.out = nn.Linear(last, n_out)
            return
        #: leg k's network: its hidden layers unless shared, and its output layer
        self.legs = nn.ModuleList(
            nn.Sequential(nn.Linear(last, n_out))
            if self.share_trunk
            else nn.Sequential(*create_mlp(features_dim, n_out, net_arch, activation_fn))
            for _ in range(n_legs)
        )

    def forward(self, features: th.Tensor, legs: NDArray[np.int64] | None) -> th.Tensor:
        """Q-values (B, N); ``legs`` (B,) the swing leg of every row (None: one network)."""
        return self.aggregate(self.raw(features, legs))

    def aggregate_at(self, out: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Q-values (B, 1) of ``actions`` from raw outputs (B, n_out) of :meth:`raw`."""
        if not self.dueling:
            return out.gather(1, actions)
        return dueling_action_values(out[:, :1], out[:, 1:], actions)

    def aggregate(self, out: th.Tensor) -> th.Tensor:
        """Q-values (B, N) from raw outputs (B, n_out) of :meth:`raw`."""
        return dueling_q_values(out[:, :1], out[:, 1:]) if self.dueling else out

    def raw(self, features: th.Tensor, legs: NDArray[np.int64] | None) -> th.Tensor:
        """Outputs (B, n_out) before aggregation, every row through its own leg's network."""
        if self.n_legs == 1:
            return self.out(self.trunk(features))
        assert legs is not None, "per-leg networks need the swing leg of every sample"
        hidden = self.trunk(features) if self.share_trunk else features
        first = int(legs[0])
        if bool((legs == first).all()):  # one leg: acting, or a batch of one leg's rows
            return self.legs[first](hidden)
        order = np.argsort(legs, kind="stable")
        bounds = np.searchsorted(legs[order], np.arange(self.n_legs + 1))
        parts = [
            self.legs[k](hidden[th.from_numpy(order[bounds[k] : bounds[k + 1]]).to(hidden.device)])
            for k in range(self.n_legs)
            if bounds[k + 1] > bounds[k]
        ]
        back = th.from_numpy(np.argsort(order, kind="stable")).to(hidden.device)
        return th.cat(parts).index_select(0, back)
