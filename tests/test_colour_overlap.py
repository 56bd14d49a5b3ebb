"""A biome's colour overlap: the share of an object's colour patches painted from the ground it is mistaken for,
exact and spread over the atlas; none leaves the atlas as it was, draw for draw."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from sim.world.biome import BiomeError, load_biome, resolve_biome_path
from sim.world.objects import ATLAS_GRID
from sim.world.textures import borrowed_patches, paint_atlas

OWN = [(0.1, 0.3, 0.1)]
GROUND = [(0.6, 0.4, 0.2)]


def _patch_means(atlas: np.ndarray) -> np.ndarray:
    p = atlas.shape[0] // ATLAS_GRID
    return atlas.reshape(ATLAS_GRID, p, ATLAS_GRID, p, 3).mean((1, 3)).reshape(-1, 3)


def test_no_overlap_paints_the_atlas_as_before():
    plain = paint_atlas(OWN, np.random.default_rng(3))
    assert np.array_equal(paint_atlas(OWN, np.random.default_rng(3), lookalike=GROUND, overlap=0.0), plain)


def test_an_overlap_share_of_patches_wears_the_lookalike_colours():
    atlas = paint_atlas(OWN, np.random.default_rng(3), lookalike=GROUND, overlap=0.5)
    reddish = _patch_means(atlas)[:, 0] > _patch_means(atlas)[:, 1]  # the ground colour is red over green
    assert reddish.sum() == ATLAS_GRID**2 // 2
    assert set(np.flatnonzero(reddish)) == borrowed_patches(0.5)
    assert len(borrowed_patches(1.0)) == ATLAS_GRID**2 and not borrowed_patches(0.0)


def test_the_overlap_is_a_checked_biome_field(tmp_path):
    assert 0.0 < load_biome("forest").texture.colour_overlap <= 1.0
    raw = yaml.safe_load(resolve_biome_path("forest").read_text())
    raw["texture"]["colour_overlap"] = 1.5
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(BiomeError, match="bad.yaml.*texture.colour_overlap"):
        load_biome(path)


def _painted_ground(tmp_path, overlap: float) -> tuple[np.ndarray, np.ndarray]:
    """Mean RGB of the trail's texels and of the grass texels of the tiles the trail crosses, at an overlap."""
    from sim.world.route import RouteSpec, Segment
    from sim.world.terrain import TerrainSpec
    from sim.world.textures import GroundPainter
    from sim.world.world import World, WorldSpec

    raw = yaml.safe_load(resolve_biome_path("forest").read_text())
    raw["texture"]["colour_overlap"] = overlap
    path = tmp_path / f"ov{overlap}.yaml"
    path.write_text(yaml.safe_dump(raw))
    world = World(WorldSpec(route=RouteSpec(segments=(Segment(str(path), 60.0),)),
                            terrain=TerrainSpec(corridor_m=40.0), texture_px=64, seed=5))
    painter = GroundPainter(world.terrain, world.biomes, np.random.default_rng(0), 64)
    trail, grass = [], []
    for r, c in world.terrain.tiles:
        f = painter._fields(int(r), int(c), 64)
        on = f["dist"] < f["half"] - 0.3
        if not on.any():
            continue
        img = painter.paint(int(r), int(c)).astype(np.float64)
        trail.append(img[on])
        grass.append(img[f["dist"] > f["half"] + 1.0])
    return np.concatenate(trail).mean(0), np.concatenate(grass).mean(0)


def test_overlap_paints_grass_onto_the_trail_and_dead_grass_into_the_grass(tmp_path):
    trail0, grass0 = _painted_ground(tmp_path, 0.0)
    trail1, grass1 = _painted_ground(tmp_path, 0.75)
    # the two grounds' mean colours come closer: grass between the ruts, dead (trail-like) patches in the grass
    assert np.linalg.norm(trail1 - grass1) < 0.8 * np.linalg.norm(trail0 - grass0)
    dry = np.asarray(load_biome("forest").sequences.dry_grass_color) * 255
    assert np.linalg.norm(grass1 - dry) < np.linalg.norm(grass0 - dry)
