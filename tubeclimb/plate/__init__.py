"""Tube plates: lattices, outlines, plugged holes and keep-out zones, with local queries (mm).

Everything the robot, planners and environments need about the plate they stand on::

    from tubeclimb.plate import load_plate
    plate = load_plate("cpr1000_patch")          # or a path to a YAML file
    plate.is_free([[3, 4]]), plate.holes_within((100.0, 80.0), 4 * plate.lattice.pitch)
"""

from tubeclimb.plate.build import build_plate, load_plate, plate_path
from tubeclimb.plate.keepouts import KeepOuts
from tubeclimb.plate.lattice import Lattice, LatticeKind
from tubeclimb.plate.outline import DiskOutline, Outline, PatchOutline
from tubeclimb.plate.plate import TubePlate
from tubeclimb.plate.plugging import (
    plugging_map_holes,
    random_plugging,
    read_plugging_csv,
    write_plugging_csv,
)

__all__ = [
    "DiskOutline",
    "KeepOuts",
    "Lattice",
    "LatticeKind",
    "Outline",
    "PatchOutline",
    "TubePlate",
    "build_plate",
    "load_plate",
    "plate_path",
    "plugging_map_holes",
    "random_plugging",
    "read_plugging_csv",
    "write_plugging_csv",
]
