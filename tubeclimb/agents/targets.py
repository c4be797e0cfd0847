"""Soft target updates of the per-leg networks, applied when they matter.

Algorithm 2 moves every target network toward its online network after every step:
``target <- tau * online + (1 - tau) * target``. With per-leg training (``leg_batches``) only
the network of the leg that just moved changes at a gradient step; the other online networks
stay constant. Toward a constant online network, ``m`` such steps have a closed form,

    target_m = online + (1 - tau)^m (target_0 - online),

one ``lerp`` with weight ``1 - (1 - tau)^m``. So each leg only counts its pending steps, and
they are applied (:meth:`LazyLegTargets.flush`) just before the leg's target is read (the
next-state values) or its online network changes (its gradient step), and before the
parameters are saved. The targets take the same values as with the step-by-step update, up
to float rounding (~1e-7 relative in float32; tests compare both), while a step touches two of
the eight networks instead of all of them: four networks' weights no longer fit the 1 MB cache
that one network's do, and the full update cost a fifth of MD3QN's per-step time over DQN's.
"""

from __future__ import annotations

from collections.abc import Iterable

import torch as th


class LazyLegTargets:
    """Pending Polyak steps of K (online, target) parameter lists, one pair per leg."""

    def __init__(
        self, online: list[list[th.Tensor]], target: list[list[th.Tensor]], tau: float
    ) -> None:
        if len(online) != len(target):
            raise ValueError("one online and one target parameter list per leg")
        self.online = online
        self.target = target
        self.tau = float(tau)
        self.pending = [0] * len(online)

    def step(self) -> None:
        """One Polyak step of every leg (counted, not yet applied)."""
        self.pending = [m + 1 for m in self.pending]

    def flush(self, legs: Iterable[int]) -> None:
        """Apply the pending steps of ``legs``: their targets become what step-by-step updates
        would have made of them."""
        with th.no_grad():
            for leg in set(int(k) for k in legs):
                m = self.pending[leg]
                if m:
                    weight = 1.0 - (1.0 - self.tau) ** m
                    th._foreach_lerp_(self.target[leg], self.online[leg], weight)
                    self.pending[leg] = 0

    def flush_all(self) -> None:
        """Apply every pending step (before saving, or reading the targets from outside)."""
        self.flush(range(len(self.pending)))
