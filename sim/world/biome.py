"""Biomes as data: palettes, texture noise, terrain roughness, object densities, sky, haze and sun.

A biome is a YAML file (``sim/biomes/forest.yaml``); a scenario may name one of the bundled biomes or any
file path, so a new biome needs no code. Loading is strict: an unknown key or a wrong type is an error that
names the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from sim.world.limits import MAX_DENSITY_PER_HA, MAX_TUFTS_PER_M2, MAX_VERGE_M
from sim.yaml_file import read_model_cached

BIOME_DIR = Path(__file__).resolve().parent.parent / "biomes"


def _as_tuple(v: object) -> object:
    """YAML gives lists; the strict models take the fixed-length fields as tuples."""
    return tuple(v) if isinstance(v, list) else v


Unit = Annotated[float, Field(ge=0, le=1)]
RGB = Annotated[tuple[Unit, Unit, Unit], BeforeValidator(_as_tuple)]
"""A colour: red, green, blue in [0, 1]."""
Metres = Annotated[float, Field(ge=0, le=100)]
Range = Annotated[tuple[Metres, Metres], BeforeValidator(_as_tuple)]
"""A (low, high) range of metres, low <= high."""
Size = Annotated[float, Field(ge=0.05, le=100)]
Sizes = Annotated[tuple[Size, Size], BeforeValidator(_as_tuple)]
"""An object's (low, high) height range: at least 5 cm (a smaller mesh has no volume for MuJoCo)."""
Wavelength = Annotated[float, Field(ge=1, le=10_000)]
Density = Annotated[float, Field(ge=0, le=MAX_DENSITY_PER_HA)]
Palette = Annotated[list[RGB], Field(min_length=1, max_length=64)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    @model_validator(mode="after")
    def _ranges_ordered(self) -> _Strict:
        for name in type(self).model_fields:
            v = getattr(self, name)
            if name.endswith("height_m") and isinstance(v, tuple) and v[0] > v[1]:
                raise ValueError(f"{name}: low {v[0]} is above high {v[1]}")
        return self


class TerrainSpec(_Strict):
    """Heightmap shape: rolling ground plus long hills plus occasional steep banks (metres)."""

    roll_amplitude_m: float = Field(gt=0, le=50)
    roll_wavelength_m: Wavelength
    hill_amplitude_m: float = Field(ge=0, le=200)
    hill_wavelength_m: Wavelength
    bumps_amplitude_m: float = Field(ge=0, le=5, description="small-scale roughness off the trail")
    banks_per_km: float = Field(ge=0, le=100)
    bank_height_m: Range


class TrailSpec(_Strict):
    """The trail's look; its width is set by the route (2.5-4 m)."""

    colors: Annotated[list[RGB], Field(min_length=2, max_length=64)]
    rut_color: RGB
    edge_softness_m: float = Field(gt=0, le=10)


class GrassSpec(_Strict):
    """Ground cover: short and tall grass patches, with their colours and blade heights (metres)."""

    short_colors: Annotated[list[RGB], Field(min_length=2, max_length=64)]
    tall_colors: Annotated[list[RGB], Field(min_length=2, max_length=64)]
    dirt_color: RGB
    tall_fraction: float = Field(ge=0, le=1)
    patch_wavelength_m: Wavelength
    short_height_m: float = Field(gt=0, lt=1)
    tall_height_m: float = Field(gt=0, lt=1)
    tufts_per_m2: float = Field(ge=0, le=MAX_TUFTS_PER_M2, description=(
        "3-D grass tufts per square metre of the trail's verge (twice as many in tall grass); 0: flat grass"))
    verge_m: float = Field(ge=0, le=MAX_VERGE_M, description="how far beyond the trail's edge tufts grow (m)")

    @model_validator(mode="after")
    def _short_below_tall(self) -> GrassSpec:
        if self.short_height_m > self.tall_height_m:
            raise ValueError(f"short_height_m ({self.short_height_m}) is above tall_height_m ({self.tall_height_m})")
        return self


class TreeSpec(_Strict):
    """Trees: density per hectare, total height, trunk and crown palettes, share of conifers."""

    density_per_ha: Density
    height_m: Sizes
    trunk_color: RGB
    crown_colors: Palette
    conifer_fraction: float = Field(ge=0, le=1)
    cluster_wavelength_m: Wavelength
    crown_clusters: int = Field(ge=1, le=8, description=(
        "foliage clusters of a round crown and tiers of a conifer; 1: one sphere or cone"))


class ObjectSpec(_Strict):
    """A scattered object kind (bush, rock, log): density per hectare, height range (m), palette."""

    density_per_ha: Density
    height_m: Sizes
    colors: Palette


class BushSpec(ObjectSpec):
    """Bushes: a scattered kind whose each one is ``clusters`` overlapping foliage blobs."""

    clusters: int = Field(ge=1, le=8, description="foliage blobs per bush; 1: one ellipsoid")


class SkySpec(_Strict):
    """Sky gradient, distance haze (fog from start to end, metres) and the sun."""

    zenith: RGB
    horizon: RGB
    haze_color: RGB
    haze_start_m: float = Field(gt=0, le=100_000)
    haze_end_m: float = Field(gt=0, le=100_000)
    sun_azimuth_deg: float = Field(ge=-360, le=360)
    sun_elevation_deg: float = Field(gt=0, le=90)
    sun_color: RGB
    ambient: RGB

    @model_validator(mode="after")
    def _haze_order(self) -> SkySpec:
        if self.haze_end_m <= self.haze_start_m:
            raise ValueError("haze_end_m must exceed haze_start_m")
        return self


class TextureSpec(_Strict):
    """Texture noise (how much texel-scale grain and patch-scale colour variation each surface gets) and how far
    the colours of what cannot be driven overlap with those of what can."""

    grain_contrast: float = Field(ge=0, le=1)
    patch_contrast: float = Field(ge=0, le=1)
    texels_per_m: int = Field(ge=2, le=32)
    colour_overlap: float = Field(ge=0, le=1, description=(
        "share of each object kind's colour patches painted from the ground it is mistaken for: bushes from the "
        "grass, crowns from the tall grass, rocks, logs and bark from the trail"))


Degrees = Annotated[float, Field(ge=-180, le=180)]
DegreeRange = Annotated[tuple[Degrees, Degrees], BeforeValidator(_as_tuple)]
UnitRange = Annotated[tuple[Unit, Unit], BeforeValidator(_as_tuple)]


class SequenceSpec(_Strict):
    """How a recorded sequence of the biome differs from another: each (biome, sequence) draws its own sun
    (offsets from the sky's, degrees), cloud cover (0 clear .. 1 overcast), season and wetness from these
    (low, high) ranges."""

    sun_azimuth_offset_deg: DegreeRange
    sun_elevation_offset_deg: DegreeRange
    cloud_cover: UnitRange
    grass_dryness: UnitRange = Field(description="0 the grass palettes as written .. 1 all dry_grass_color")
    foliage_dryness: UnitRange = Field(description="0 crowns and bushes as written .. 1 all dry_foliage_color")
    wetness: UnitRange = Field(description="0 dry soil .. 1 soaked: trail, ruts and dirt darkened by WET_DARKENING")
    dry_grass_color: RGB
    dry_foliage_color: RGB

    @model_validator(mode="after")
    def _ordered(self) -> SequenceSpec:
        for name in type(self).model_fields:
            if name.endswith("_color"):
                continue
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name}: low {lo} is above high {hi}")
        return self


class Biome(_Strict):
    """Everything that makes one environment look and feel different from another."""

    name: str = Field(min_length=1, max_length=100)
    terrain: TerrainSpec
    trail: TrailSpec
    grass: GrassSpec
    trees: TreeSpec
    bushes: BushSpec
    rocks: ObjectSpec
    logs: ObjectSpec
    sky: SkySpec
    texture: TextureSpec
    sequences: SequenceSpec


class BiomeError(ValueError):
    """A biome file that cannot be used; the message names the file and the field."""


def bundled_biomes() -> list[str]:
    """Names of the biomes shipped in ``sim/biomes``."""
    return sorted(p.stem for p in BIOME_DIR.glob("*.yaml"))


def resolve_biome_path(name_or_path: str | Path) -> Path:
    """A bundled biome name ("forest") or a path to a YAML file, as a path that exists."""
    text = str(name_or_path)
    if text in bundled_biomes():
        return BIOME_DIR / f"{text}.yaml"
    path = Path(text)
    try:
        exists = "\0" not in text and path.is_file()
    except OSError:  # a name too long for the file system
        exists = False
    if not exists:
        shown = text if len(text) <= 120 else text[:120] + "..."
        where = "" if path.is_absolute() else f"; a relative path is taken from the working directory, {Path.cwd()}"
        raise BiomeError(f"biome {shown!r}: neither a bundled biome ({', '.join(bundled_biomes())}) nor a file"
                         f"{where}")
    return path


def load_biome(name_or_path: str | Path) -> Biome:
    """Load and validate a biome by bundled name or file path (cached while the file is unchanged)."""
    return read_model_cached(resolve_biome_path(name_or_path), Biome, "biome", BiomeError)
