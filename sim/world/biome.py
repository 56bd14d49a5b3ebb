"""Biomes as data: palettes, texture noise, terrain roughness, object densities, sky, haze and sun.

A biome is a YAML file (``sim/biomes/forest.yaml``); a scenario may name one of the bundled biomes or any
file path, so a new biome needs no code. Loading is strict: an unknown key or a wrong type is an error that
names the field.
"""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

BIOME_DIR = Path(__file__).resolve().parent.parent / "biomes"

RGB = tuple[float, float, float]
Range = tuple[float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TerrainSpec(_Strict):
    """Heightmap shape: rolling ground plus long hills plus occasional steep banks (metres)."""

    roll_amplitude_m: float = Field(gt=0)
    roll_wavelength_m: float = Field(gt=0)
    hill_amplitude_m: float = Field(ge=0)
    hill_wavelength_m: float = Field(gt=0)
    bumps_amplitude_m: float = Field(ge=0, description="small-scale roughness off the trail")
    banks_per_km: float = Field(ge=0)
    bank_height_m: Range


class TrailSpec(_Strict):
    """The trail's look; its width is set by the route (2.5-4 m)."""

    colors: list[RGB] = Field(min_length=2)
    rut_color: RGB
    edge_softness_m: float = Field(gt=0)


class GrassSpec(_Strict):
    """Ground cover: short and tall grass patches, with their colours and blade heights (metres)."""

    short_colors: list[RGB] = Field(min_length=2)
    tall_colors: list[RGB] = Field(min_length=2)
    dirt_color: RGB
    tall_fraction: float = Field(ge=0, le=1)
    patch_wavelength_m: float = Field(gt=0)
    short_height_m: float = Field(gt=0, lt=1)
    tall_height_m: float = Field(gt=0, lt=1)


class TreeSpec(_Strict):
    """Trees: density per hectare, total height, trunk and crown palettes, share of conifers."""

    density_per_ha: float = Field(ge=0)
    height_m: Range
    trunk_color: RGB
    crown_colors: list[RGB] = Field(min_length=1)
    conifer_fraction: float = Field(ge=0, le=1)
    cluster_wavelength_m: float = Field(gt=0)


class ObjectSpec(_Strict):
    """A scattered object kind (bush, rock, log): density per hectare, height range (m), palette."""

    density_per_ha: float = Field(ge=0)
    height_m: Range
    colors: list[RGB] = Field(min_length=1)


class SkySpec(_Strict):
    """Sky gradient, distance haze (fog from start to end, metres) and the sun."""

    zenith: RGB
    horizon: RGB
    haze_color: RGB
    haze_start_m: float = Field(gt=0)
    haze_end_m: float = Field(gt=0)
    sun_azimuth_deg: float
    sun_elevation_deg: float = Field(gt=0, le=90)
    sun_color: RGB
    ambient: RGB

    @model_validator(mode="after")
    def _haze_order(self) -> SkySpec:
        if self.haze_end_m <= self.haze_start_m:
            raise ValueError("haze_end_m must exceed haze_start_m")
        return self


class TextureSpec(_Strict):
    """Texture noise: how much texel-scale grain and patch-scale colour variation each surface gets."""

    grain_contrast: float = Field(ge=0, le=1)
    patch_contrast: float = Field(ge=0, le=1)
    texels_per_m: int = Field(ge=2, le=32)


class Biome(_Strict):
    """Everything that makes one environment look and feel different from another."""

    name: str
    terrain: TerrainSpec
    trail: TrailSpec
    grass: GrassSpec
    trees: TreeSpec
    bushes: ObjectSpec
    rocks: ObjectSpec
    logs: ObjectSpec
    sky: SkySpec
    texture: TextureSpec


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
    if not path.is_file():
        raise BiomeError(f"biome '{text}': neither a bundled biome ({', '.join(bundled_biomes())}) nor a file")
    return path


def load_biome(name_or_path: str | Path) -> Biome:
    """Load and validate a biome by bundled name or file path."""
    path = resolve_biome_path(name_or_path)
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise BiomeError(f"{path}: not valid YAML: {exc}") from None
    if not isinstance(raw, dict):
        raise BiomeError(f"{path}: expected a mapping of biome fields")
    try:
        return Biome.model_validate(raw)
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ".".join(str(p) for p in first["loc"])
        raise BiomeError(f"{path}: {loc}: {first['msg']}") from None
