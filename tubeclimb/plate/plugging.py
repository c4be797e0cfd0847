"""Plugged holes: utility plugging maps (CSV of row, column) and seeded random generation.

Plugged tubes are the obstacles of the gait problem: a toe cannot enter a plugged hole.
Utilities keep plugging maps as (row, column) lists, so that is the file format:

    # optional comment lines
    row,column
    12,-3
    ...

Random generation gives training and test plates with known statistics: ``uniform`` (every hole
equally likely), ``clustered`` (holes near a few random centres, as after local damage), and
``periphery`` (holes near the tube-field edge and the divider lane, where plugging concentrates
on real sheets). Every generator takes a numpy Generator or a seed, so plates are reproducible.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from tubeclimb.config.base import ConfigError, read_text
from tubeclimb.plate.plate import TubePlate

PluggingMode = Literal["uniform", "clustered", "periphery"]

HEADER = ("row", "column")


def _shown(path: str | Path) -> str:
    """The path as a user would type it (normalised, relative when it was given relative)."""
    return os.path.normpath(str(path))


def read_plugging_csv(path: str | Path) -> list[tuple[int, int, int]]:
    """Parse a plugging map into ``(line number, row, column)`` entries.

    Raises :class:`ConfigError` (one line naming the file and line) for a missing file, a
    binary file, a missing or wrong header, or a line that is not two integers. A UTF-8
    byte-order mark, which spreadsheets put before the header, is accepted.
    """
    shown = _shown(path)
    file = Path(path)
    if not file.is_file():
        raise ConfigError(f"{shown}: plugging map not found")
    text = read_text(file, "plugging map (CSV)")
    entries: list[tuple[int, int, int]] = []
    header_seen = False
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = [cell.strip() for cell in line.split(",")]
        if not header_seen:
            if tuple(cell.lower() for cell in cells) != HEADER:
                raise ConfigError(
                    f"{shown}: line {number}: expected the header 'row,column', got {line!r}"
                )
            header_seen = True
            continue
        try:
            if len(cells) != 2:
                raise ValueError
            row, column = int(cells[0]), int(cells[1])
        except ValueError:
            raise ConfigError(
                f"{shown}: line {number}: expected two integers 'row,column', got {line!r}"
            ) from None
        entries.append((number, row, column))
    if not header_seen:
        raise ConfigError(f"{shown}: empty plugging map: expected the header 'row,column'")
    return entries


def plugging_map_holes(plate: TubePlate, path: str | Path) -> NDArray[np.int64]:
    """Lattice coordinates (K, 2) of the holes a plugging map lists for ``plate``.

    A listed address that is not a hole of the plate is a user mistake (a map for another
    plate, a typo), so it raises a one-line :class:`ConfigError` naming file, line and address.
    Duplicates are tolerated (maps merged from several outages repeat tubes).
    """
    entries = read_plugging_csv(path)
    if not entries:
        return np.zeros((0, 2), dtype=np.int64)
    (r0, r1), (c0, c1) = plate.rowcol_ranges()

    def off_plate(number: int, row: int, column: int) -> ConfigError:
        return ConfigError(
            f"{_shown(path)}: line {number}: hole (row {row}, column {column}) "
            f"is not on plate {plate.name!r} (allowed: rows {r0}..{r1}, "
            f"columns {c0}..{c1})"
        )

    # Range first, on Python integers: an address beyond int64 (a pasted serial number, say)
    # cannot even become a lattice coordinate.
    for number, row, column in entries:
        if not (r0 <= row <= r1 and c0 <= column <= c1):
            raise off_plate(number, row, column)
    rc = np.array([(r, c) for _, r, c in entries], dtype=np.int64)
    ij = plate.lattice.rowcol_to_ij(rc)
    ok = plate.has_hole(ij)
    if not np.all(ok):
        raise off_plate(*entries[int(np.flatnonzero(~ok)[0])])
    return np.unique(ij, axis=0)


def write_plugging_csv(
    path: str | Path, plate: TubePlate, ij: ArrayLike, comment: str = ""
) -> None:
    """Write holes (K, 2) as a plugging map of ``plate``, sorted by row then column."""
    rc = plate.lattice.ij_to_rowcol(np.asarray(ij, dtype=np.int64).reshape(-1, 2))
    rc = rc[np.lexsort((rc[:, 1], rc[:, 0]))]
    lines = [f"# {text}" for text in comment.splitlines()] if comment else []
    lines.append(",".join(HEADER))
    lines += [f"{r},{c}" for r, c in rc]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def random_plugging(
    plate: TubePlate,
    fraction: float,
    mode: PluggingMode = "uniform",
    rng: np.random.Generator | int | None = None,
    *,
    n_clusters: int | None = None,
    cluster_radius: float | None = None,
    edge_scale: float | None = None,
) -> NDArray[np.int64]:
    """Choose ``round(fraction * n_holes)`` distinct holes (K, 2) to plug.

    ``uniform``: all holes equally likely. ``clustered``: ``n_clusters`` centres are drawn
    among the holes (default: one per 15 plugged holes) and each hole's weight is a sum of
    Gaussians of standard deviation ``cluster_radius`` mm (default 2 pitches) around them.
    ``periphery``: weight ``exp(-d / edge_scale)`` with d the hole's distance to the tube-field
    edge or divider lane (default scale 3 pitches). Holes are drawn without replacement by
    weight, so the count is exact. Returned in the order of ``plate.all_holes()``.
    """
    if not 0.0 <= fraction <= 1.0:
        raise ValueError(f"plugging fraction must lie in [0, 1], got {fraction}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    holes = plate.all_holes()
    count = int(round(fraction * len(holes)))
    if count == 0:
        return np.zeros((0, 2), dtype=np.int64)
    xy = plate.lattice.to_xy(holes)
    pitch = plate.lattice.pitch
    if mode == "uniform":
        weight = None
    elif mode == "clustered":
        k = n_clusters if n_clusters is not None else max(1, math.ceil(count / 15))
        sigma = cluster_radius if cluster_radius is not None else 2.0 * pitch
        if k < 1 or sigma <= 0:
            raise ValueError("clustered plugging needs n_clusters >= 1 and cluster_radius > 0 mm")
        centres = xy[gen.choice(len(holes), size=min(k, len(holes)), replace=False)]
        d2 = np.sum((xy[:, None, :] - centres[None, :, :]) ** 2, axis=-1)
        weight = np.exp(-d2 / (2 * sigma * sigma)).sum(axis=1)
    elif mode == "periphery":
        scale = edge_scale if edge_scale is not None else 3.0 * pitch
        if scale <= 0:
            raise ValueError("periphery plugging needs edge_scale > 0 mm")
        d = np.maximum(plate.outline.edge_distance(xy), 0.0)
        weight = np.exp(-(d - d.min()) / scale)
    else:
        raise ValueError(f"plugging mode must be uniform, clustered or periphery, got {mode!r}")
    if weight is not None:
        # A floor keeps every hole drawable, so the exact count is always reachable.
        weight = weight + 1e-9 * weight.max()
        weight = weight / weight.sum()
    chosen = np.sort(gen.choice(len(holes), size=count, replace=False, p=weight))
    return holes[chosen].copy()
