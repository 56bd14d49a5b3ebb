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
