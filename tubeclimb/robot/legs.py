"""Leg names and their fixed order.

The order ``lf, rf, rb, lb`` is both the index order of every per-leg array in the package
(hips, link lengths, limits, feet) and the paper's swing order along the motion direction, so a
leg index is also its position in the gait cycle.
"""

from __future__ import annotations

#: Leg names, index 0..3: left-front, right-front, right-back, left-back.
LEGS: tuple[str, str, str, str] = ("lf", "rf", "rb", "lb")

#: Leg name -> index into per-leg arrays.
LEG_INDEX: dict[str, int] = {name: i for i, name in enumerate(LEGS)}
