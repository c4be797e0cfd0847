"""The plate drawing: one mark per hole at true size, plugged holes and keep-outs shown, mm axes."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import EllipseCollection, PatchCollection

from tubeclimb.plate import KeepOuts, Lattice, PatchOutline, TubePlate
from tubeclimb.plate.plot import draw_plate, save_plate_png


def test_draw_plate_marks_every_hole(tmp_path: Path) -> None:
    keep = KeepOuts.from_shapes(circles=[(50.0, 50.0, 20.0)], rects=[(0.0, 0.0, 10.0, 10.0)])
    plate = TubePlate(
        "d", Lattice("square", 27.43), 16.87, PatchOutline(rows=5, columns=6), keep
    ).with_plugged([[1, 1], [2, 3], [0, 4]])
    fig, ax = plt.subplots()
    draw_plate(ax, plate)
    holes = [c for c in ax.collections if isinstance(c, EllipseCollection)]
    assert sorted(len(c.get_offsets()) for c in holes) == [3, 27]
    plugged = min(holes, key=lambda c: len(c.get_offsets()))
    got = {tuple(np.round(xy, 6)) for xy in plugged.get_offsets()}
    assert got == {tuple(np.round(xy, 6)) for xy in plate.lattice.to_xy(plate.plugged_holes())}
    zones = [c for c in ax.collections if isinstance(c, PatchCollection)]
    assert len(zones) == 1 and len(zones[0].get_paths()) == 2
    assert "mm" in ax.get_xlabel() and "mm" in ax.get_ylabel()
    plt.close(fig)
    out = save_plate_png(plate, tmp_path / "p.png")
    assert out.stat().st_size > 1000
