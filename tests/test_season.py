"""Season and wetness per (biome, sequence): palettes move towards the biome's dry colours and soil darkens by
drawn amounts, the same in every route; geometry, and so LiDAR and truth, never change."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from sim.world.biome import BiomeError, load_biome, resolve_biome_path
from sim.world.route import RouteSpec, Segment
from sim.world.season import WET_DARKENING, draw_season, sequence_biome
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec


def _seasonal(tmp_path, **ranges) -> str:
    raw = yaml.safe_load(resolve_biome_path("forest").read_text())
    raw["sequences"].update(ranges)
    path = tmp_path / "seasonal.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def test_zero_ranges_leave_the_biome_as_written(tmp_path):
    forest = load_biome(_seasonal(tmp_path, grass_dryness=[0, 0], foliage_dryness=[0, 0], wetness=[0, 0]))
    assert sequence_biome(forest, 1) is forest and sequence_biome(forest, 2) is forest


def test_a_sequence_draws_its_own_season_and_wears_it(tmp_path):
    biome = load_biome(_seasonal(tmp_path, grass_dryness=[0.2, 0.9], foliage_dryness=[0.1, 0.6],
                                 wetness=[0.0, 1.0]))
    one, two = draw_season(biome, 1), draw_season(biome, 2)
    assert one == draw_season(biome, 1) and one != two
    worn = sequence_biome(biome, 1)
    dry = np.asarray(biome.sequences.dry_grass_color)
    before, after = np.asarray(biome.grass.short_colors), np.asarray(worn.grass.short_colors)
    blades = 1 - 0.1 * one.wetness
    assert np.allclose(after, (before * (1 - one.grass_dryness) + dry * one.grass_dryness) * blades)
    soil = 1 - WET_DARKENING * one.wetness
    assert np.allclose(np.asarray(worn.trail.colors), np.asarray(biome.trail.colors) * soil)
    assert np.linalg.norm(np.asarray(worn.trees.crown_colors) - biome.sequences.dry_foliage_color, axis=1).max() < \
        np.linalg.norm(np.asarray(biome.trees.crown_colors) - biome.sequences.dry_foliage_color, axis=1).max()
    assert worn.terrain == biome.terrain and worn.trees.density_per_ha == biome.trees.density_per_ha


def test_a_world_wears_its_sequence_season_with_the_same_geometry(tmp_path):
    path = _seasonal(tmp_path, grass_dryness=[0.5, 0.5], foliage_dryness=[0.0, 0.0], wetness=[0.0, 0.0])

    def world(p: str) -> World:
        route = RouteSpec(segments=(Segment(p, 100.0, sequence=2),))
        return World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=70.0), texture_px=32, seed=2))

    seasonal = world(path)
    plain_path = tmp_path / "plain.yaml"
    plain_path.write_text(resolve_biome_path("forest").read_text())
    plain = world(str(plain_path))
    assert seasonal.biomes[0].grass.short_colors != plain.biomes[0].grass.short_colors
    assert np.array_equal(seasonal.triangles.vertices, plain.triangles.vertices)
    assert np.array_equal(seasonal.triangles.surface, plain.triangles.surface)


def test_an_inverted_range_is_refused_naming_it(tmp_path):
    with pytest.raises(BiomeError, match="sequences.*wetness: low 0.8 is above high 0.2"):
        load_biome(_seasonal(tmp_path, wetness=[0.8, 0.2]))
