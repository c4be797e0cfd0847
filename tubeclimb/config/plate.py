"""Schema of plate YAML files (envs/plates/*.yaml). All lengths are millimetres.

Example::

    name: cpr1000_patch
    lattice: {kind: square, pitch: 27.43}
    hole_diameter: 16.87
    tube_od: 19.05
    outline: {kind: patch, rows: 16, columns: 16}
    plugging: {kind: random, fraction: 0.05, mode: clustered, seed: 3}
    keepouts:
      - {kind: circle, center: [200.0, 200.0], radius: 60.0}
      - {kind: rect, xmin: 0.0, ymin: 0.0, xmax: 50.0, ymax: 30.0}
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, ValidationInfo, field_validator, model_validator

from tubeclimb.config.base import StrictModel


class LatticeConfig(StrictModel):
    """The drilling pattern."""

    kind: Literal["square", "triangular"] = Field(
        description="square (a2 = (0, p)) or triangular 60 deg (a2 = (p/2, p*sqrt(3)/2))"
    )
    pitch: float = Field(gt=0, description="centre distance of neighbouring holes, mm")


class PatchOutlineConfig(StrictModel):
    """A rectangular training patch: rows x columns of holes, or width x height in mm."""

    kind: Literal["patch"]
    rows: int | None = Field(None, ge=1, description="number of hole rows (with columns)")
    columns: int | None = Field(None, ge=1, description="number of holes per row (with rows)")
    width: float | None = Field(None, gt=0, description="patch width along x, mm (with height)")
    height: float | None = Field(None, gt=0, description="patch height along y, mm (with width)")

    @model_validator(mode="after")
    def _one_form(self) -> PatchOutlineConfig:
        by_count = self.rows is not None and self.columns is not None
        by_size = self.width is not None and self.height is not None
        given = [k for k in ("rows", "columns", "width", "height") if getattr(self, k) is not None]
        if by_count == by_size or len(given) != 2:
            raise ValueError(
                "give either rows and columns, or width and height (mm); "
                f"got {', '.join(given) or 'none of them'}"
            )
        return self


class DiskOutlineConfig(StrictModel):
    """A full SG tube sheet: a disk of holes cut by the divider lane (along x, through 0)."""

    kind: Literal["sg_disk"]
    radius: float = Field(
        gt=0,
        description="tube-field radius: largest hole-centre distance from the sheet centre, mm",
    )
    lane_width: float = Field(
        0.0,
        ge=0,
        description="width of the tube-free divider lane, mm "
        "(no hole centre with |y| <= lane_width/2)",
    )
    half: Literal["hot", "cold", "both"] = Field(
        "hot", description="hot half (y > 0), cold half (y < 0) or both"
    )
    rim_width: float = Field(0.0, ge=0, description="tube-free ring outside the tube field, mm")

    @field_validator("lane_width")
    @classmethod
    def _lane_fits(cls, value: float, info: ValidationInfo) -> float:
        radius = info.data.get("radius")
        if radius is not None and value / 2 >= radius:
            raise ValueError(
                f"lane_width must be smaller than the tube-field diameter {2 * radius} mm"
            )
        return value


OutlineConfig = Annotated[PatchOutlineConfig | DiskOutlineConfig, Field(discriminator="kind")]


class NoPlugging(StrictModel):
    """No plugged holes."""

    kind: Literal["none"]


class MapPlugging(StrictModel):
    """Plugged holes from a utility plugging map."""

    kind: Literal["map"]
    csv: str = Field(description="CSV with header 'row,column', path relative to the YAML file")


class RandomPlugging(StrictModel):
    """Seeded random plugged holes (see tubeclimb.plate.plugging.random_plugging)."""

    kind: Literal["random"]
    fraction: float = Field(ge=0, le=1, description="share of holes plugged (0..1)")
    mode: Literal["uniform", "clustered", "periphery"] = Field(
        "uniform", description="uniform, clustered around random centres, or near edge/lane"
    )
    seed: int = Field(
        0, ge=0, description="seed of numpy's default_rng (>= 0): same seed, same plate"
    )
    n_clusters: int | None = Field(
        None, ge=1, description="clustered: number of centres (default one per 15 plugged holes)"
    )
    cluster_radius: float | None = Field(
        None, gt=0, description="clustered: Gaussian spread around a centre, mm"
    )
    edge_scale: float | None = Field(
        None, gt=0, description="periphery: decay length of the weight from edge and lane, mm"
    )


PluggingConfig = Annotated[NoPlugging | MapPlugging | RandomPlugging, Field(discriminator="kind")]


class CircleKeepOut(StrictModel):
    """A circular keep-out zone."""

    kind: Literal["circle"]
    center: tuple[float, float] = Field(description="centre [x, y] in the plate frame, mm")
    radius: float = Field(gt=0, description="radius, mm")


class RectKeepOut(StrictModel):
    """An axis-aligned rectangular keep-out zone."""

    kind: Literal["rect"]
    xmin: float = Field(description="left edge, mm")
    ymin: float = Field(description="bottom edge, mm")
    xmax: float = Field(description="right edge, mm (> xmin)")
    ymax: float = Field(description="top edge, mm (> ymin)")

    @field_validator("xmax", "ymax")
    @classmethod
    def _ordered(cls, value: float, info: ValidationInfo) -> float:
        low_key = "xmin" if info.field_name == "xmax" else "ymin"
        low = info.data.get(low_key)
        if low is not None and value <= low:
            raise ValueError(f"{info.field_name} must be greater than {low_key} = {low} mm")
        return value


KeepOutConfig = Annotated[CircleKeepOut | RectKeepOut, Field(discriminator="kind")]


class PlateConfig(StrictModel):
    """One tube plate: lattice, hole size, outline, plugged holes, keep-out zones (mm)."""

    name: str = Field(min_length=1, description="plate name used in messages and run folders")
    description: str = Field("", description="free text: source of the figures")
    lattice: LatticeConfig
    hole_diameter: float = Field(
        gt=0, description="hole diameter (= tube inner diameter), mm; smaller than the pitch"
    )
    tube_od: float | None = Field(
        None, gt=0, description="tube outer diameter, mm (information; hole < tube_od < pitch)"
    )
    outline: OutlineConfig
    plugging: PluggingConfig = Field(default_factory=lambda: NoPlugging(kind="none"))
    keepouts: tuple[KeepOutConfig, ...] = Field((), description="zones no foot or leg may enter")

    @field_validator("hole_diameter")
    @classmethod
    def _hole_fits_pitch(cls, value: float, info: ValidationInfo) -> float:
        lattice = info.data.get("lattice")
        if lattice is not None and value >= lattice.pitch:
            raise ValueError(
                f"hole_diameter must be smaller than lattice.pitch = {lattice.pitch} mm"
            )
        return value

    @field_validator("tube_od")
    @classmethod
    def _od_exceeds_hole(cls, value: float | None, info: ValidationInfo) -> float | None:
        hole = info.data.get("hole_diameter")
        if value is not None and hole is not None and value <= hole:
            raise ValueError(
                f"tube_od must be greater than hole_diameter = {hole} mm "
                "(the hole is the tube's bore)"
            )
        lattice = info.data.get("lattice")
        if value is not None and lattice is not None and value >= lattice.pitch:
            raise ValueError(
                f"tube_od must be smaller than lattice.pitch = {lattice.pitch} mm "
                "(neighbouring tubes cannot overlap)"
            )
        return value
