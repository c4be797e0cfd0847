"""The DQN family as flag sets of one class, :class:`tubeclimb.agents.MD3QN`.

Every variant keeps the same network layout (per-leg networks unless told otherwise), so each
comparison isolates the component in its name: double targets, the dueling head, masks.
"""

from __future__ import annotations

from typing import TypedDict


class VariantFlags(TypedDict):
    """The three switches that tell the variants apart."""

    dueling: bool
    double_q: bool
    use_masking: bool


VARIANTS: dict[str, VariantFlags] = {
    "dqn": {"dueling": False, "double_q": False, "use_masking": False},
    "double_dqn": {"dueling": False, "double_q": True, "use_masking": False},
    "dueling_dqn": {"dueling": True, "double_q": False, "use_masking": False},
    "d3qn": {"dueling": True, "double_q": True, "use_masking": False},
    "md3qn": {"dueling": True, "double_q": True, "use_masking": True},
}


def variant_name(dueling: bool, double_q: bool, use_masking: bool) -> str:
    """The name of a flag set: one of :data:`VARIANTS`, or ``masked_<name>`` for the others."""
    for name, flags in VARIANTS.items():
        if flags == {"dueling": dueling, "double_q": double_q, "use_masking": use_masking}:
            return name
    unmasked = variant_name(dueling, double_q, use_masking=False)
    return f"masked_{unmasked}"
