"""Inspection paths: parse a polyline (mm or tube addresses) and split it into legs.

A path is given as waypoints, either in the plate frame (mm) or as tube (row, column) pairs
(the hole centres), on the command line or in a file:

- ``--path "100,250;500,250"``: x,y pairs in mm separated by ``;``;
- ``--path "rc:9,3;9,20"``: (row, column) pairs;
- ``--path FILE``: one pair per line, after an optional header ``x,y`` (mm, the default) or
  ``row,column``; blank lines and ``#`` comments are skipped.

Split rule (see :mod:`tubeclimb.mission.route`): the path is cut at its corners into straight
segments; a segment of length L becomes ``ceil(L / d)`` legs of equal length, ``d`` the longest
leg of the gait planner (for a learned policy, the longest start-to-goal distance of the task it
was trained on, a distance it has seen).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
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


@dataclass(frozen=True)
class Segment:
    """A straight stretch of the path between two corners (mm); ``waypoint`` (1-based) is the
    waypoint it starts at, so that errors and the plan's route name the user's own numbering."""

    waypoint: int
    start: FloatArray
    end: FloatArray

    @property
    def length(self) -> float:
        """Length, mm."""
        return float(np.hypot(*(self.end - self.start)))

    @property
    def heading(self) -> float:
        """Direction of travel in the plate frame, rad."""
        d = self.end - self.start
        return float(math.atan2(d[1], d[0]))


def segments(points: FloatArray) -> list[Segment]:
    """The straight segments of a polyline; collinear waypoints (direction change at most
    ``CORNER_TOL_RAD``) do not make a corner."""
    d = np.diff(points, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    starts = [0]
    for k in range(1, len(heading)):
        if abs(math.remainder(float(heading[k] - heading[k - 1]), 2 * math.pi)) > CORNER_TOL_RAD:
            starts.append(k)
    ends = [*starts[1:], len(points) - 1]
    return [Segment(a + 1, points[a], points[b]) for a, b in zip(starts, ends, strict=True)]


def split_legs(start: FloatArray, end: FloatArray, max_leg_mm: float) -> FloatArray:
    """Leg end points (L, 2) of the straight stretch ``start`` to ``end``: ``ceil(length /
    max_leg_mm)`` equal legs (one when ``max_leg_mm`` is infinite)."""
    start, end = np.asarray(start, np.float64), np.asarray(end, np.float64)
    length = float(np.hypot(*(end - start)))
    n = 1 if math.isinf(max_leg_mm) else max(1, math.ceil(length / max_leg_mm - 1e-9))
    t = np.arange(1, n + 1, dtype=np.float64)[:, None] / n
    return start + t * (end - start)
