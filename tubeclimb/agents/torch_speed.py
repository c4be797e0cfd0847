"""The torch shortcuts MD3QN's training step takes, in one place: what each equals, and why.

A step of MD3QN on these small networks is dominated by per-call overhead, not arithmetic:
four per-leg networks have four times the tensors and modules of one, and SB3 touches each of
them several times per environment step. Each function here does what a library call does,
with fewer calls; tests compare every one with the call it replaces
(``tests/agents/test_agent_fastpaths.py``, ``test_agent_md3qn.py``, ``test_agent_leg_batches``).

- :func:`soft_update`: SB3's ``polyak_update`` (one ``mul_`` and one ``add_`` per tensor) as
  two multi-tensor ``_foreach`` calls; the same arithmetic in the same order.
- :func:`clip_grad_norm_`: ``torch.nn.utils.clip_grad_norm_`` without its multiplication of
  every gradient by exactly 1 when the norm is within bounds (done there to spare
  accelerators a host sync; on the CPU a pass over every gradient).
- :func:`set_training_flags`: ``nn.Module.train(mode)`` of a known module list, without the
  recursive walk and ``nn.Module.__setattr__``'s checks; SB3 switches modes twice per step.
- :func:`first_parameter_device`: SB3's ``BaseModel.device`` (the device of the first
  parameter) without building the parameter generator of the whole policy, read by every
  ``obs_to_tensor`` when acting.

Elsewhere, for the same reason: the fused Adam kernel by default (``MD3QNPolicy``, same update
rule), the closed-form lazy per-leg target updates (:mod:`tubeclimb.agents.targets`), the
gathered Q-value per row (``LegQHead.aggregate_at``) and the host-side masked argmax
(:func:`tubeclimb.agents.masking.masked_argmax_from_host`).
"""

from __future__ import annotations

from collections.abc import Iterable

import torch as th
from torch import nn


def soft_update(online: list[th.Tensor], target: list[th.Tensor], tau: float) -> None:
    """``target <- (1 - tau) * target + tau * online``, SB3's ``polyak_update`` arithmetic in
    two multi-tensor calls instead of two calls per tensor."""
    with th.no_grad():
        th._foreach_mul_(target, 1.0 - tau)
        th._foreach_add_(target, online, alpha=tau)


def clip_grad_norm_(parameters: list[th.Tensor], max_norm: float) -> th.Tensor:
    """``torch.nn.utils.clip_grad_norm_`` (same total norm, same scaling), without its
    multiplication of every gradient by exactly 1 when the norm is within bounds."""
    grads = [p.grad for p in parameters if p.grad is not None]
    if not grads:
        return th.tensor(0.0)
    total_norm = th.nn.utils.get_total_norm(grads, 2.0)
    # torch scales by clamp(max_norm / (total + 1e-6), max=1): skip only when that is exactly 1.
    if not bool(max_norm / (total_norm + 1e-6) >= 1.0):
        th.nn.utils.clip_grads_with_norm_(parameters, max_norm, total_norm)
    return total_norm


def set_training_flags(modules: Iterable[nn.Module], mode: bool) -> None:
    """``module.training = mode`` for each of ``modules`` (``root.train(mode)`` when they are
    ``list(root.modules())``), stored directly: a bool is no parameter, buffer or submodule,
    so ``nn.Module.__setattr__``'s checks would find nothing to do."""
    for module in modules:
        module.__dict__["training"] = mode


def first_parameter_device(module: nn.Module) -> th.device:
    """The device of ``module``'s first parameter (what SB3's ``BaseModel.device`` reads)."""
    return next(module.parameters()).device
