"""Turn a validated plate config into a TubePlate, and load plate YAML files by path or name.

The schema (tubeclimb.config.plate) has already checked every value; what remains here are the
checks that need the built plate, such as a plugging map naming holes that do not exist.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tubeclimb.config.base import PROJECT_ROOT, ConfigError, load_model, resolve_path
from tubeclimb.config.plate import (
    DiskOutlineConfig,
    MapPlugging,
    PlateConfig,
    RandomPlugging,
)
from tubeclimb.plate.keepouts import KeepOuts
from tubeclimb.plate.lattice import Lattice
from tubeclimb.plate.outline import DiskOutline, Outline, PatchOutline
from tubeclimb.plate.plate import TubePlate
from tubeclimb.plate.plugging import plugging_map_holes, random_plugging

#: Where plate files live; ``load_plate("cpr1000_patch")`` looks here.
PLATES_DIR = PROJECT_ROOT / "envs" / "plates"


def _outline(cfg: PlateConfig) -> Outline:
    o = cfg.outline
    if isinstance(o, DiskOutlineConfig):
        return DiskOutline(
            radius=o.radius, lane_width=o.lane_width, half=o.half, rim_width=o.rim_width
        )
    return PatchOutline(rows=o.rows, columns=o.columns, width=o.width, height=o.height)


def _keepouts(cfg: PlateConfig) -> KeepOuts:
    circles = [(*k.center, k.radius) for k in cfg.keepouts if k.kind == "circle"]
    rects = [(k.xmin, k.ymin, k.xmax, k.ymax) for k in cfg.keepouts if k.kind == "rect"]
    return KeepOuts.from_shapes(circles=circles, rects=rects)


def build_plate(cfg: PlateConfig, base_dir: Path | None = None, source: str = "") -> TubePlate:
    """Build the plate a config describes; ``base_dir`` anchors a plugging-map path.

    ``source`` (the YAML file) only prefixes error messages about the config itself.
    """
    lattice = Lattice(cfg.lattice.kind, cfg.lattice.pitch)
    plate = TubePlate(cfg.name, lattice, cfg.hole_diameter, _outline(cfg), _keepouts(cfg))
    where = f"{source}: " if source else ""
    if plate.n_holes == 0:
        raise ConfigError(f"{where}outline: the outline holds no hole of the lattice")
    plug = cfg.plugging
    if isinstance(plug, MapPlugging):
        csv = resolve_path(plug.csv, base_dir)
        if not csv.is_file():
            raise ConfigError(f"{where}plugging.csv: file not found: {plug.csv}")
        plate = plate.with_plugged(plugging_map_holes(plate, csv))
    elif isinstance(plug, RandomPlugging):
        rng = np.random.default_rng(plug.seed)
        plate = plate.with_plugged(
            random_plugging(
                plate,
                plug.fraction,
                plug.mode,
                rng,
                n_clusters=plug.n_clusters,
                cluster_radius=plug.cluster_radius,
                edge_scale=plug.edge_scale,
            )
        )
    return plate


def plate_path(path_or_name: str | Path) -> Path:
    """A plate file path; a bare name such as ``cpr1000_hot`` means envs/plates/<name>.yaml."""
    path = Path(path_or_name)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    return PLATES_DIR / f"{path}.yaml"


def load_plate(path: str | Path) -> TubePlate:
    """Load and build a plate YAML file (or a plate name); mistakes raise a one-line ConfigError."""
    file = plate_path(path)
    cfg = load_model(PlateConfig, file)
    return build_plate(cfg, file.parent, source=str(file))
