"""Season and wetness of one recorded sequence of a biome: its grass and foliage palettes moved towards the
biome's dry colours and its soil darkened by wetness, by amounts drawn from the biome's ``sequences`` ranges.

Only colours change: geometry, and so LiDAR and truth, stay those of the biome. The draw is seeded from the
biome's name and the sequence (a stream of its own, apart from the sky's), so a (biome, sequence) wears the
same season in every route that drives it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from sim.world.biome import RGB, Biome

WET_DARKENING = 0.45
"""How much darker soaked soil is than dry soil (share of its brightness): wet loam reflects about half as much."""
WET_GRASS_DARKENING = 0.1
"""The same for grass, whose blades shed most of the water."""


@dataclass(frozen=True)
class Season:
    """What one (biome, sequence) draws: grass and foliage dryness and soil wetness, each 0..1."""

    grass_dryness: float
    foliage_dryness: float
    wetness: float


def draw_season(biome: Biome, sequence: int) -> Season:
    """The season of sequence ``sequence`` of ``biome``, drawn from its ranges."""
    ranges = biome.sequences
    digest = hashlib.sha256(f"{biome.name}:{sequence}:season".encode()).hexdigest()
    rng = np.random.default_rng(int(digest[:8], 16))
    return Season(float(rng.uniform(*ranges.grass_dryness)), float(rng.uniform(*ranges.foliage_dryness)),
                  float(rng.uniform(*ranges.wetness)))


def _towards(colours: list[RGB] | tuple[RGB, ...], target: RGB, share: float, scale: float = 1.0) -> list[RGB]:
    """Each colour moved ``share`` of the way to ``target``, then scaled by ``scale`` (clipped to [0, 1])."""
    c = np.asarray(colours, float)
    out = np.clip((c * (1 - share) + np.asarray(target) * share) * scale, 0, 1)
    return [tuple(float(v) for v in row) for row in out]


def sequence_biome(biome: Biome, sequence: int) -> Biome:
    """The biome as sequence ``sequence`` wears it (``draw_season``); the biome itself when nothing is drawn."""
    s = draw_season(biome, sequence)
    if s == Season(0.0, 0.0, 0.0):
        return biome
    dry_g, dry_f = biome.sequences.dry_grass_color, biome.sequences.dry_foliage_color
    soil, blades = 1 - WET_DARKENING * s.wetness, 1 - WET_GRASS_DARKENING * s.wetness
    grass = biome.grass.model_copy(update={
        "short_colors": _towards(biome.grass.short_colors, dry_g, s.grass_dryness, blades),
        "tall_colors": _towards(biome.grass.tall_colors, dry_g, s.grass_dryness, blades),
        "dirt_color": _towards([biome.grass.dirt_color], dry_g, 0.0, soil)[0]})
    trail = biome.trail.model_copy(update={
        "colors": _towards(biome.trail.colors, dry_g, 0.0, soil),
        "rut_color": _towards([biome.trail.rut_color], dry_g, 0.0, soil)[0]})
    trees = biome.trees.model_copy(update={"crown_colors": _towards(biome.trees.crown_colors, dry_f,
                                                                    s.foliage_dryness)})
    bushes = biome.bushes.model_copy(update={"colors": _towards(biome.bushes.colors, dry_f, s.foliage_dryness)})
    return biome.model_copy(update={"grass": grass, "trail": trail, "trees": trees, "bushes": bushes})
