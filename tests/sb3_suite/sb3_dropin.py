"""pytest plugin: stable-baselines3's own test files with MD3QN in ``DQN``'s place.

Loaded with ``-p sb3_dropin`` into a pytest run of the test files of SB3's sdist (see
``run.py``). ``TUBECLIMB_SB3_DROPIN`` selects what ``stable_baselines3.DQN`` is:

- ``dqn``: SB3's own ``DQN`` (the baseline: which cases pass at all here);
- ``md3qn``: :class:`DropInDQN`, MD3QN with every flag off;
- ``md3qn-dueling-double``: :class:`DropInDQN` with the dueling head and double targets.

The name is replaced before the test modules import it, so ``from stable_baselines3 import
DQN`` in them, and every ``model_class is DQN`` test inside, sees the drop-in.
"""

from __future__ import annotations

import inspect
import os
from typing import Any

import stable_baselines3
import torch as th
from stable_baselines3 import DQN

from tubeclimb.agents import MD3QN

th.set_num_threads(1)

#: Flag sets of the drop-in per mode (masking and per-leg networks off: SB3's envs have no
#: ``action_masks()`` and no swing one-hot).
MODES: dict[str, dict[str, bool] | None] = {
    "dqn": None,
    "md3qn": {"dueling": False, "double_q": False, "use_masking": False, "per_leg": False},
    "md3qn-dueling-double": {
        "dueling": True,
        "double_q": True,
        "use_masking": False,
        "per_leg": False,
    },
}

#: Every default of ``DQN.__init__``, read from DQN itself (tau=1.0, train_freq=4,
#: target_update_interval=10000, learning_starts=100, ...): MD3QN's own defaults are the
#: project's (tau 0.005, train_freq 1, target_update_interval 1).
DQN_DEFAULTS: dict[str, Any] = {
    name: param.default
    for name, param in inspect.signature(DQN.__init__).parameters.items()
    if param.default is not inspect.Parameter.empty and not name.startswith("_")
}

_MODE = os.environ.get("TUBECLIMB_SB3_DROPIN", "md3qn")
if _MODE not in MODES:
    raise ValueError(f"TUBECLIMB_SB3_DROPIN must be one of {sorted(MODES)}, got {_MODE!r}")


class DropInDQN(MD3QN):
    """MD3QN with DQN's constructor defaults and the flags of the selected mode."""

    def __init__(self, policy: Any, env: Any, **kwargs: Any) -> None:
        flags = MODES[_MODE] or {}
        for name, value in {**DQN_DEFAULTS, **flags}.items():
            kwargs.setdefault(name, value)
        super().__init__(policy, env, **kwargs)


def pytest_configure(config: Any) -> None:
    """Put the drop-in in ``DQN``'s place (before the test modules are imported)."""
    if MODES[_MODE] is not None:
        stable_baselines3.DQN = DropInDQN  # type: ignore[misc]
        stable_baselines3.dqn.DQN = DropInDQN  # type: ignore[attr-defined]


def pytest_report_header(config: Any) -> str:
    return f"sb3_dropin: DQN is {'SB3 DQN' if MODES[_MODE] is None else 'DropInDQN'} ({_MODE})"
