"""The Q-value head: optional dueling aggregation, optionally one network per leg.

The paper trains "four separate MD3QN network models", one per leg, each with two hidden layers
of 64 and a linear output of N Q-values. The four networks here are four independent sets of
weights stored side by side (:class:`StackedLinear`: one (4, in, out) tensor per layer), so a
whole batch goes through all four in one batched matmul per layer:

- the rows of a batch are grouped by swing leg and packed into a (4, M, F) tensor, M being the
  largest group (:class:`LegGroups`); each group meets only its own leg's weights, so a batch
  costs about the FLOPs of one network, not four, and a leg's weights get gradients from its own
  rows only;
- a single observation (acting) is multiplied by its leg's weights directly.

With one network the layers are ordinary ``nn.Linear`` built in SB3's ``create_mlp`` order, so a
non-dueling single network is SB3's ``QNetwork`` exactly (same initialisation, same outputs).
"""

from __future__ import annotations

import math

import torch as th
from torch import nn


def dueling_q_values(value: th.Tensor, advantage: th.Tensor) -> th.Tensor:
    """``Q = V + A - mean(A)`` with the mean over all actions; value (B, 1), advantage (B, N)."""
    return value + advantage - advantage.mean(dim=1, keepdim=True)


class StackedLinear(nn.Module):
    """K independent affine maps: copy k sends (M, in) rows to ``x @ weight[k] + bias[k]``.

    Input (K, M, in), output (K, M, out). Each copy is initialised like ``nn.Linear``
    (uniform in +-1/sqrt(in) for weights and biases).
    """

    def __init__(self, n_copies: int, in_features: int, out_features: int) -> None:
        super().__init__()
        self.n_copies = n_copies
        self.in_features = in_features
        self.out_features = out_features
        bound = 1.0 / math.sqrt(in_features)
        weight = th.empty(n_copies, in_features, out_features).uniform_(-bound, bound)
        self.weight = nn.Parameter(weight)
        self.bias = nn.Parameter(th.empty(n_copies, 1, out_features).uniform_(-bound, bound))

    def forward(self, x: th.Tensor) -> th.Tensor:
        return th.baddbmm(self.bias, x, self.weight)

    def copy_forward(self, copy: int, x: th.Tensor) -> th.Tensor:
        """Copy ``copy`` alone on rows (M, in) -> (M, out)."""
        return th.addmm(self.bias[copy, 0], x, self.weight[copy])

    def extra_repr(self) -> str:
        return f"n_copies={self.n_copies}, in={self.in_features}, out={self.out_features}"


class LegGroups:
    """Rows of a batch grouped by leg: ``pack`` (B, F) -> (K, M, F), ``unpack`` back to (B, n).

    Row b goes to slot ``pos[b] = leg[b] * M + rank of b among its leg's rows``, M being the
    largest group. Both directions are then a single ``index_copy_`` / ``index_select`` on that
    one index, built once per batch and shared by every network that sees the same rows (the
    online and target networks on the next states). Padding rows are zeros; they pass through
    the networks but are never read back, so they get no gradient.
    """

    def __init__(self, leg: th.Tensor, n_legs: int) -> None:
        # Rank of every row among the rows of its leg, in batch order, from a one-hot cumsum
        # (a comparison, not F.one_hot, which validates its input with a device sync).
        legs = th.arange(n_legs, device=leg.device)
        ranks = (leg.reshape(-1, 1) == legs).cumsum(0)
        slot = ranks.gather(1, leg.reshape(-1, 1)).reshape(-1) - 1
        self.n_legs = n_legs
        self.width = int(ranks[-1].max()) if leg.numel() else 0
        self.pos = leg * self.width + slot

    def pack(self, x: th.Tensor) -> th.Tensor:
        packed = x.new_zeros(self.n_legs * self.width, x.shape[1])
        return packed.index_copy_(0, self.pos, x).reshape(self.n_legs, self.width, x.shape[1])

    def unpack(self, packed: th.Tensor) -> th.Tensor:
        return packed.reshape(self.n_legs * self.width, packed.shape[2]).index_select(0, self.pos)


class LegQHead(nn.Module):
    """Features (B, F) and swing leg (B,) to Q-values (B, N).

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
        stacked = n_legs > 1 and not self.share_trunk
        layers: list[nn.Module] = []
        last = features_dim
        for width in net_arch:
            layers.append(StackedLinear(n_legs, last, width) if stacked else nn.Linear(last, width))
            layers.append(activation_fn())
            last = width
        self.trunk = nn.Sequential(*layers)
        n_out = n_actions + 1 if dueling else n_actions
        self.out = StackedLinear(n_legs, last, n_out) if n_legs > 1 else nn.Linear(last, n_out)

    def forward(
        self, features: th.Tensor, leg: th.Tensor | None, groups: LegGroups | None = None
    ) -> th.Tensor:
        """Q-values (B, N). ``groups`` (built from ``leg``) may be passed in when several
        networks see the same rows, so the grouping is computed once for all of them."""
        out = self._raw(features, leg, groups)
        if self.dueling:
            return dueling_q_values(out[:, :1], out[:, 1:])
        return out

    def _raw(
        self, features: th.Tensor, leg: th.Tensor | None, groups: LegGroups | None
    ) -> th.Tensor:
        """Outputs (B, n_out) before aggregation, every row through its own leg's network."""
        if self.n_legs == 1:
            return self.out(self.trunk(features))
        hidden = self.trunk(features) if self.share_trunk else features
        if groups is None:
            assert leg is not None, "per-leg networks need the swing leg of every sample"
            if hidden.shape[0] == 1:
                return self._one_leg(int(leg[0]), hidden)
            groups = LegGroups(leg, self.n_legs)
        packed = groups.pack(hidden)
        if not self.share_trunk:
            packed = self.trunk(packed)
        return groups.unpack(self.out(packed))

    def _one_leg(self, leg: int, x: th.Tensor) -> th.Tensor:
        """Rows that all belong to ``leg``, through that leg's weights only."""
        if not self.share_trunk:
            for layer in self.trunk:
                x = layer.copy_forward(leg, x) if isinstance(layer, StackedLinear) else layer(x)
        assert isinstance(self.out, StackedLinear)
        return self.out.copy_forward(leg, x)
