"""Vegetation with shape: crowns of foliage clusters or tiers, bushes of blobs, grass tufts on the trail's verges;
truth judges tufts as the grass they stand in and LiDAR returns from them stand above the ground."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from sim.cost_rules import classes_from_cost, cost_from_attributes
from sim.world.biome import resolve_biome_path
from sim.world.classes import Surface, Traversability
from sim.world.limits import WorldSizeError
from sim.world.objects import TUFT_GAP_M
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec


def _biome(tmp_path, name: str, clusters: int, tufts: float, verge: float = 3.0):
    raw = yaml.safe_load(resolve_biome_path("forest").read_text())
    raw["name"] = name
    raw["trees"]["crown_clusters"] = clusters
    raw["bushes"]["clusters"] = clusters
    raw["grass"].update(tufts_per_m2=tufts, verge_m=verge)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


def _world(path, length_m: float = 120.0) -> World:
    route = RouteSpec(segments=(Segment(str(path), length_m),))
    return World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=70.0), texture_px=32, seed=4))


@pytest.fixture(scope="module")
def worlds(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("vegetation")
    return _world(_biome(tmp, "plain", 1, 0.0)), _world(_biome(tmp, "shaped", 4, 2.0))


def _parts(world: World, material: str) -> list:
    return [p for p in world.parts if p.material == material]


def test_one_cluster_and_no_tufts_keep_one_crown_per_tree(worlds):
    plain, _ = worlds
    trunks = _parts(plain, "trunk")[0]
    assert sum(len(p.vertices) for p in _parts(plain, "crown")) == len(trunks.vertices)
    assert not _parts(plain, "tufts")


def test_crowns_and_bushes_are_clusters_within_their_height(worlds):
    plain, shaped = worlds
    trees = len(_parts(shaped, "trunk")[0].vertices)
    assert sum(len(p.vertices) for p in _parts(shaped, "crown")) == 4 * trees
    bushes = _parts(shaped, "bushes")[0]
    assert len(bushes.vertices) % 4 == 0
    # every blob of a bush carries the bush's height: its highest blob's top above the ground
    heights = bushes.height.reshape(-1, 4)
    assert np.all(heights == heights[:, :1])
    top = bushes.vertices[..., 2].max(1).reshape(-1, 4).max(1)
    ground = shaped.terrain.height_at(*bushes.vertices[::4, :, :2].mean(1).T)
    assert np.allclose(heights[:, 0], top - ground, atol=0.6)
    crown_top = max(p.vertices[..., 2].max() - shaped.terrain.height.min() for p in _parts(shaped, "crown"))
    tallest = max(b.trees.height_m[1] for b in shaped.biomes)
    assert crown_top < tallest * 1.3 + (shaped.terrain.height.max() - shaped.terrain.height.min())


def test_tufts_grow_on_the_verge_only_as_the_grass_they_stand_in(worlds):
    _, shaped = worlds
    tufts = _parts(shaped, "tufts")
    assert {p.surface for p in tufts} == {Surface.GRASS, Surface.TALL_GRASS}
    t = shaped.terrain
    for p in tufts:
        base = p.vertices[:, -2, :2]  # the template's base centre
        gap = t.sample(t.trail_dist, *base.T) - t.sample(t.trail_half, *base.T)
        assert gap.min() > TUFT_GAP_M and gap.max() < 3.0
        tall = t.sample(t.tall_mask, *base.T) > 0.5
        assert np.all(tall == (p.surface == Surface.TALL_GRASS))
    tri = shaped.triangles
    faces = np.isin(tri.surface[tri.n_terrain:], (Surface.GRASS, Surface.TALL_GRASS))
    idx = tri.n_terrain + np.flatnonzero(faces)
    # the blades stand steep, yet truth judges them by the ground under them: never the steep-ground high class
    steep_sides = np.degrees(np.arccos(np.abs(tri.normals[idx, 2]))) > 35
    assert steep_sides.any() and tri.slope_deg[idx].max() < 35
    cls = classes_from_cost(cost_from_attributes(tri.surface[idx], tri.object_height[idx], tri.slope_deg[idx]))
    assert np.all(cls == Traversability.MEDIUM)


def test_lidar_rays_stop_on_tufts_above_the_ground(worlds):
    _, shaped = worlds
    tall = [p for p in _parts(shaped, "tufts") if p.surface == Surface.TALL_GRASS][0]
    base = tall.vertices[:, -2]
    top = tall.vertices[..., 2].max(1)
    origins = np.column_stack([base[:, :2], top + 2.0]).astype(np.float32)
    t, face = shaped.cast(origins, np.tile(np.float32([0, 0, -1]), (len(origins), 1)))
    hit_z = origins[:, 2] - t
    on_tuft = face >= shaped.triangles.n_terrain
    assert on_tuft.mean() > 0.9
    assert np.all(hit_z[on_tuft] > base[on_tuft, 2] + 0.1)


def test_too_many_tufts_for_the_route_are_refused_before_building(tmp_path):
    path = _biome(tmp_path, "dense", 1, 8.0, verge=10.0)
    with pytest.raises(WorldSizeError, match="tufts_per_m2.*limit of 60,000"):
        _world(path, length_m=5000.0)
