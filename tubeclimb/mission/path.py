"""Inspection paths: parse a polyline (mm or tube addresses) and split it into legs.

A path is given as waypoints, either in the plate frame (mm) or as tube (row, column) pairs
(the hole centres), on the command line or in a file:

- ``--path "100,250;500,250"``: x,y pairs in mm separated by ``;``;
- ``--path "rc:9,3;9,20"``: (row, column) pairs;
- ``--path FILE``: one pair per line, after an optional header ``x,y`` (mm, the default) or
  ``row,column``; blank lines and ``#`` comments are skipped.

Split rule: a straight stretch of length L becomes ``ceil(L / d)`` legs of equal length, where
``d`` is the longest start-to-goal distance of the task the gait policy was trained on, so that
every leg is a distance the policy has seen (the scripted greedy policy, trained on nothing,
walks a straight path as one leg: ``d`` infinite). Corners need the turning planner, which is not
joined yet: a path that changes direction is refused ("turns not supported yet").
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from tubeclimb.config.base import ConfigError
from tubeclimb.plate.plate import TubePlate

FloatArray = NDArray[np.float64]

#: Direction change (rad) above which consecutive segments form a corner.
CORNER_TOL_RAD = 1e-6


def _pairs(items: list[tuple[int, str]], where: str, integers: bool) -> list[tuple[float, float]]:
    out = []
    for number, text in items:
        cells = [c.strip() for c in text.split(",")]
        try:
            if len(cells) != 2:
                raise ValueError
            first, second = (int(c) if integers else float(c) for c in cells)
            pair = (first, second)
        except ValueError:
            kind = "two integers (row, column)" if integers else "two numbers x,y (mm)"
            raise ConfigError(f"{where}{number}: expected {kind}, got {text!r}") from None
        if not all(math.isfinite(v) for v in pair):
            raise ConfigError(f"{where}{number}: not a finite point: {text!r}")
        out.append(pair)
    return out


def parse_path(spec: str, plate: TubePlate) -> FloatArray:
    """Waypoints (K, 2) in mm from a ``--path`` value (see the module docstring)."""
    file = Path(spec)
    if file.is_file():
        lines = [
            (n, ln.strip())
            for n, ln in enumerate(file.read_text(encoding="utf-8").splitlines(), start=1)
        ]
        lines = [(n, ln) for n, ln in lines if ln and not ln.startswith("#")]
        rowcol = False
        if lines and lines[0][1].replace(" ", "").lower() in ("x,y", "row,column"):
            rowcol = lines[0][1].replace(" ", "").lower() == "row,column"
            lines = lines[1:]
        where = f"{spec}: line "
    else:
        rowcol = spec.startswith("rc:")
        body = spec[3:] if rowcol else spec
        lines = [(n, part.strip()) for n, part in enumerate(body.split(";"), start=1)]
        where = f"--path {spec!r}: waypoint "
    pairs = _pairs(lines, where, rowcol)
    if rowcol:
        ij = plate.lattice.rowcol_to_ij(np.array(pairs, dtype=np.int64).reshape(-1, 2))
        for k, (hole, pair) in enumerate(zip(ij, pairs, strict=True), start=1):
            if not plate.has_hole(hole):
                raise ConfigError(
                    f"{where}{k}: (row {pair[0]}, column {pair[1]}) is not a hole "
                    f"of plate {plate.name!r}"
                )
        points = plate.lattice.to_xy(ij)
    else:
        points = np.array(pairs, dtype=np.float64).reshape(-1, 2)
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(points, axis=0)) > 1e-9, axis=1)
    points = points[keep]
    if len(points) < 2:
        raise ConfigError(f"--path {spec}: needs at least two distinct waypoints")
    return points


def check_straight(points: FloatArray) -> None:
    """Refuse a polyline with a corner: turning is not joined to the planner yet."""
    d = np.diff(points, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    for k in range(1, len(heading)):
        turn = (heading[k] - heading[k - 1] + math.pi) % (2 * math.pi) - math.pi
        if abs(turn) > CORNER_TOL_RAD:
            x, y = points[k]
            raise ConfigError(
                f"turns not supported yet: the path turns by "
                f"{math.degrees(turn):+.1f} deg at waypoint {k + 1} ({x:.1f}, "
                f"{y:.1f}) mm"
            )


def split_legs(points: FloatArray, max_leg_mm: float) -> FloatArray:
    """Leg end points (L, 2) of a straight path: equal legs no longer than ``max_leg_mm``."""
    start, end = points[0], points[-1]
    length = float(np.hypot(*(end - start)))
    n = 1 if math.isinf(max_leg_mm) else max(1, math.ceil(length / max_leg_mm - 1e-9))
    t = np.arange(1, n + 1, dtype=np.float64)[:, None] / n
    return start + t * (end - start)
