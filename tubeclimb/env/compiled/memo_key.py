"""The memo key of a state and the memo's entries: the compiled twins of
``LandingOracle.destination`` + ``LandingOracle.memo_key`` and of
:func:`tubeclimb.env.masks.memo_entry`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from tubeclimb.env.compiled.jit import no_refcount

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


@no_refcount
def memo_key_nb(
    base: FloatArray,
    goal: FloatArray,
    feet_ij: IntArray,
    swing: int,
    basis: FloatArray,
    inv: FloatArray,
    near_goal: float,
    bins: int,
    sub: float,
    far: float,
    key_scale: float,
    key_shift: float,
    dest: FloatArray,
    ref: FloatArray,
) -> tuple[int, int, int, int, int, int, int, int, int, int, int, int, int, int]:
    """``LandingOracle.destination`` into ``dest`` (2,), the swing foot's centre into ``ref``
    (2,), and ``LandingOracle.memo_key``'s 14 integers (all mm; see those methods)."""
    bx, by = base[0], base[1]
    dx, dy = goal[0] - bx, goal[1] - by
    si, sj = feet_ij[swing, 0], feet_ij[swing, 1]
    if dx * dx + dy * dy > near_goal**2:
        step = 2.0 * np.pi / bins
        q = round(math.atan2(dy, dx) / step) % bins
        ang = q * step
        dest[0], dest[1] = bx + far * math.cos(ang), by + far * math.sin(ang)
        kind, k1, k2 = 0, q, 0
    else:
        g0 = np.int64(np.rint((goal[0] * inv[0, 0] + goal[1] * inv[0, 1]) * sub))
        g1 = np.int64(np.rint((goal[0] * inv[1, 0] + goal[1] * inv[1, 1]) * sub))
        dest[0] = (g0 / sub) * basis[0, 0] + (g1 / sub) * basis[0, 1]
        dest[1] = (g0 / sub) * basis[1, 0] + (g1 / sub) * basis[1, 1]
        kind, k1, k2 = 1, g0 - si * np.int64(sub), g1 - sj * np.int64(sub)
    ref[0] = basis[0, 0] * si + basis[0, 1] * sj
    ref[1] = basis[1, 0] * si + basis[1, 1] * sj
    f = feet_ij
    return (
        swing,
        f[0, 0] - si,
        f[0, 1] - sj,
        f[1, 0] - si,
        f[1, 1] - sj,
        f[2, 0] - si,
        f[2, 1] - sj,
        f[3, 0] - si,
        f[3, 1] - sj,
        round((bx - ref[0]) * key_scale + key_shift),
        round((by - ref[1]) * key_scale + key_shift),
        kind,
        k1,
        k2,
    )


@numba.njit(cache=True)
def memo_entry_nb(
    rel: NDArray[np.int8], target: FloatArray, ref: FloatArray
) -> tuple[IntArray, FloatArray]:
    """The memo's arrays of a relative table: landable actions (``rel == 0``) and their
    targets relative to the swing foot ``ref`` (``LandingOracle._store``'s numpy lines)."""
    landable = np.flatnonzero(rel == 0)
    out = np.empty((landable.shape[0], 2))
    for k in range(landable.shape[0]):
        out[k, 0] = target[landable[k], 0] - ref[0]
        out[k, 1] = target[landable[k], 1] - ref[1]
    return landable, out
