"""Headings of the base on a lattice: symmetry angles, exact integer rotations, per-heading
action sets.

The action set of the gait planner (:class:`~tubeclimb.robot.workspace.Workspace`) depends on
the base yaw, because the reach regions live in the base frame and the holes in the plate frame.
At a symmetry angle of the lattice (a multiple of 90 deg on square pitch, of 60 deg on
triangular pitch) the lattice maps onto itself, so the action set of yaw ``k * step + r`` is the
action set of yaw ``r`` with every lattice offset rotated by the integer matrix ``M**k``: no
floating point and no new PyBullet sampling, and action index ``i`` keeps its meaning in the
base frame. That is what lets one trained policy (whose observation is in the base frame) serve
every symmetric heading. A heading ``r`` strictly between symmetry angles gets its own offsets,
computed and cached like yaw 0's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tubeclimb.robot.workspace import DEFAULT_SPACING, Workspace, compute_or_load_workspace

#: Integer generator of the rotation group of each lattice kind, in lattice coordinates ij:
#: ``R(step) (i a1 + j a2) = i' a1 + j' a2`` with ``(i', j') = M @ (i, j)``.
#: square: R(90) a1 = a2, R(90) a2 = -a1; triangular: R(60) a1 = a2, R(60) a2 = a2 - a1.
_GENERATORS: dict[str, tuple[float, NDArray[np.int64]]] = {
    "square": (math.pi / 2, np.array([[0, -1], [1, 0]], dtype=np.int64)),
    "triangular": (math.pi / 3, np.array([[0, -1], [1, 1]], dtype=np.int64)),
}

#: Angles closer than this to a symmetry angle (rad) are taken as that angle.
SNAP_TOL = 1e-9


def symmetry_step(kind: str) -> float:
    """The lattice's rotation symmetry angle, rad (pi/2 square, pi/3 triangular)."""
    return _GENERATORS[str(kind)][0]


def split_heading(kind: str, yaw: float) -> tuple[int, float]:
    """``yaw = k * step + r`` with ``k`` in ``[0, order)`` and ``r`` in ``[0, step)``.

    ``r`` is snapped to exactly 0.0 within :data:`SNAP_TOL` of a symmetry angle, so that a
    symmetric heading reuses yaw 0's action set and observation entries bit for bit.
    """
    step = symmetry_step(kind)
    order = round(2 * math.pi / step)
    q = float(yaw) / step
    k = math.floor(q + SNAP_TOL / step)
    r = (q - k) * step
    if abs(r) < SNAP_TOL or abs(r - step) < SNAP_TOL:
        r = 0.0
    return int(k % order), r


def rotation_matrix_ij(kind: str, k: int) -> NDArray[np.int64]:
    """The integer matrix of the rotation by ``k`` symmetry steps, in lattice coordinates."""
    gen = _GENERATORS[str(kind)][1]
    order = round(2 * math.pi / symmetry_step(kind))
    m = np.eye(2, dtype=np.int64)
    for _ in range(int(k) % order):
        m = gen @ m
    return m


def rotate_workspace(ws: Workspace, lattice: Any, k: int) -> Workspace:
    """The action set ``ws`` with the base turned ``k`` symmetry steps further.

    Offsets rotate exactly (integers); the base-frame data (leg validity, witnesses, reach) do
    not change, since the base turned with the offsets. Action order is kept.
    """
    if int(k) % round(2 * math.pi / symmetry_step(ws.lattice_kind)) == 0:
        return ws
    m = rotation_matrix_ij(ws.lattice_kind, k)
    offsets = ws.offsets @ m.T
    basis = np.column_stack([np.asarray(lattice.a1, float), np.asarray(lattice.a2, float)])
    turn = k * symmetry_step(ws.lattice_kind)
    return replace(
        ws,
        offsets=offsets,
        offsets_xy=offsets @ basis.T,
        witness_yaw=ws.witness_yaw + turn,
        yaws=tuple(float(y) + turn for y in ws.yaws),
        key=f"{ws.key}-rot{int(k)}",
    )


def heading_workspace(
    robot: Any,
    lattice: Any,
    yaw: float,
    spacing: float = DEFAULT_SPACING,
    cache_dir: Path | None = None,
) -> Workspace:
    """The action set at base yaw ``yaw``: that of its residual ``r``, rotated ``k`` steps.

    At ``yaw == 0`` this is exactly ``compute_or_load_workspace(robot, lattice, (0.0,))``.
    """
    k, r = split_heading(lattice.kind, yaw)
    base = compute_or_load_workspace(
        robot, lattice, yaws=(r,), spacing=spacing, cache_dir=cache_dir
    )
    return rotate_workspace(base, lattice, k)


def heading_entries(kind: str, yaw: float) -> tuple[float, float]:
    """The observation's heading entries: cos and sin of the residual ``r``.

    The observation is in the base frame; the residual is the only part of the yaw that changes
    what the robot sees relative to the lattice, so it is all the policy is told. At every
    symmetric heading this is ``(1.0, 0.0)``, yaw 0's values.
    """
    _, r = split_heading(kind, yaw)
    return math.cos(r), math.sin(r)


def same_offset_set(a: NDArray[np.int64], b: NDArray[np.int64]) -> bool:
    """Whether two (N, 2) integer offset arrays hold the same vectors (order ignored)."""
    return {tuple(v) for v in np.asarray(a).tolist()} == {tuple(v) for v in np.asarray(b).tolist()}


def permutation_between(a: NDArray[np.int64], b: NDArray[np.int64]) -> NDArray[np.int64] | None:
    """``p`` with ``b[p[i]] == a[i]`` for every ``i``, or None when the sets differ."""
    index = {tuple(v): n for n, v in enumerate(np.asarray(b).tolist())}
    out = [index.get(tuple(v)) for v in np.asarray(a).tolist()]
    if len(out) != len(index) or any(p is None for p in out):
        return None
    return np.array(out, dtype=np.int64)


__all__: Sequence[str] = (
    "SNAP_TOL",
    "heading_entries",
    "heading_workspace",
    "permutation_between",
    "rotate_workspace",
    "rotation_matrix_ij",
    "same_offset_set",
    "split_heading",
    "symmetry_step",
)
