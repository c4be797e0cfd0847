"""Draw a tube plate into a matplotlib Axes (mm): holes to scale, plugged holes, keep-outs.

Holes are drawn at their true diameter so a picture of the robot standing on the plate shows
real clearances. Drawing goes through collections (one artist for all holes), which keeps a
9,000-hole sheet fast to render.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # plots are written to files; never require a display

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402
from matplotlib.collections import EllipseCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle, Patch, Rectangle  # noqa: E402

from tubeclimb.plate.outline import DiskOutline  # noqa: E402
from tubeclimb.plate.plate import TubePlate  # noqa: E402

HOLE_EDGE = "#4a5a6a"
PLUGGED = "#c0392b"
KEEPOUT = "#f39c12"


def _holes(ax: Axes, xy, diameter: float, **style) -> None:
    if len(xy) == 0:
        return
    ax.add_collection(
        EllipseCollection(
            widths=diameter,
            heights=diameter,
            angles=0.0,
            units="xy",
            offsets=xy,
            offset_transform=ax.transData,
            **style,
        )
    )


def draw_plate(
    ax: Axes, plate: TubePlate, *, show_keepouts: bool = True, title: str | None = None
) -> Axes:
    """Draw ``plate`` into ``ax``: open holes as rings, plugged holes filled, keep-outs shaded."""
    lat = plate.lattice
    holes = plate.all_holes()
    plugged = plate.is_plugged(holes)
    xy = lat.to_xy(holes)
    xmin, ymin, xmax, ymax = plate.bounds
    if isinstance(plate.outline, DiskOutline):
        s = plate.outline.sheet_radius
        ax.add_patch(
            Circle((0.0, 0.0), s, facecolor="#eef1f4", edgecolor="#7f8c8d", lw=1.0, zorder=0)
        )
        half_lane = plate.outline.lane_width / 2
        ax.axhspan(-half_lane, half_lane, color="#dfe6e9", zorder=0.5, lw=0)
    else:
        ax.add_patch(
            Rectangle(
                (xmin, ymin),
                xmax - xmin,
                ymax - ymin,
                facecolor="#eef1f4",
                edgecolor="#7f8c8d",
                lw=1.0,
                zorder=0,
            )
        )
    _holes(
        ax,
        xy[~plugged],
        plate.hole_diameter,
        facecolors="white",
        edgecolors=HOLE_EDGE,
        linewidths=0.6,
        zorder=1,
    )
    _holes(
        ax,
        xy[plugged],
        plate.hole_diameter,
        facecolors=PLUGGED,
        edgecolors=PLUGGED,
        linewidths=0.6,
        zorder=1,
    )
    if show_keepouts and not plate.keepouts.empty:
        zones: list[Patch] = [Circle((c[0], c[1]), c[2]) for c in plate.keepouts.circles]
        zones += [Rectangle((r[0], r[1]), r[2] - r[0], r[3] - r[1]) for r in plate.keepouts.rects]
        ax.add_collection(
            PatchCollection(
                zones, facecolor=KEEPOUT, edgecolor=KEEPOUT, alpha=0.35, hatch="//", zorder=2
            )
        )
    pad = lat.pitch
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(
        title
        if title is not None
        else f"{plate.name}: {plate.n_holes} holes, {plate.n_plugged} plugged"
    )
    return ax


def save_plate_png(
    plate: TubePlate, path: str | Path, size_in: float = 7.0, dpi: int = 120
) -> Path:
    """Render ``plate`` alone to a PNG file (e.g. for the README or a run folder)."""
    xmin, ymin, xmax, ymax = plate.bounds
    aspect = (ymax - ymin + 2 * plate.lattice.pitch) / (xmax - xmin + 2 * plate.lattice.pitch)
    fig, ax = plt.subplots(figsize=(size_in, max(2.0, size_in * aspect + 0.6)))
    draw_plate(ax, plate)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out
