"""The procedural world: route, trail, terrain, objects, biomes and determinism."""

from __future__ import annotations

import numpy as np
import pytest

from sim.world.biome import BiomeError, load_biome
from sim.world.classes import Surface
from sim.world.objects import TUFT_GAP_M
from sim.world.route import RouteSpec, Segment, build_trail
from sim.world.world import World, WorldSpec


def test_default_route_is_long_and_smooth():
    route = RouteSpec()
    trail = build_trail(route, np.random.default_rng(0))
    assert route.length_m >= 1500
    assert trail.s[-1] >= route.length_m
    assert np.abs(trail.curvature).max() <= route.max_curvature_per_m + 1e-9
    assert 2.5 <= trail.width.min() and trail.width.max() <= 4.0
    step = np.linalg.norm(np.diff(trail.xy, axis=0), axis=1)
    assert np.allclose(step, trail.ds, rtol=1e-3)


def test_biome_blend_follows_route():
    route = RouteSpec(segments=(Segment("forest", 200.0), Segment("hill", 200.0)))
    trail = build_trail(route, np.random.default_rng(0))
    w = trail.biome_weights
    assert trail.biome_names == ("forest", "hill")
    assert w[trail.index_at(50.0), 0] == pytest.approx(1.0)
    assert w[trail.index_at(350.0), 1] == pytest.approx(1.0)
    assert 0.2 < w[trail.index_at(200.0), 0] < 0.8
    assert np.allclose(w.sum(1), 1.0)


def test_world_has_every_surface_and_objects_straddle_one_metre(small_world):
    tri = small_world.triangles
    present = set(np.unique(tri.surface))
    for s in (Surface.TRAIL, Surface.GRASS, Surface.TALL_GRASS, Surface.BUSH, Surface.TREE, Surface.ROCK):
        assert s in present, s
    for kind in (Surface.BUSH, Surface.ROCK):
        h = tri.object_height[tri.surface == kind]
        assert (h < 1.0).any() and (h >= 1.0).any(), kind
    assert (tri.object_height[tri.surface == Surface.TREE] > 3.0).all()


def test_trail_is_graded_and_objects_keep_off_it(small_world):
    t, trail = small_world.terrain, small_world.trail
    on = (t.trail_dist < 1.0)
    gy, gx = np.gradient(t.height, t.cell_m)
    assert np.degrees(np.arctan(np.hypot(gx, gy)[on])).max() < 15.0
    for part in small_world.parts:
        base = part.vertices[:, :, :2].mean(1)
        d = t.sample(t.trail_dist, base[:, 0], base[:, 1])
        if part.material == "tufts":  # ground cover grows up to the trail's edge, never on it
            root = part.vertices[:, -2, :2]  # the template's base centre
            gap = t.sample(t.trail_dist, *root.T) - t.sample(t.trail_half, *root.T)
            assert gap.min() > TUFT_GAP_M
        elif part.material != "crown":  # crowns may overhang the trail; their trunks stand off it
            assert d.min() > 2.0, part.material
    assert trail.xy.shape[0] > 100


def test_forest_and_hill_biomes_differ():
    forest, hill = load_biome("forest"), load_biome("hill")
    assert forest.trees.density_per_ha > 5 * hill.trees.density_per_ha
    g_f, g_h = np.mean(forest.grass.short_colors, 0), np.mean(hill.grass.short_colors, 0)
    assert g_f[1] > g_f[0] and g_h[0] > g_h[2] + 0.2  # green vs dry yellow
    assert hill.terrain.hill_amplitude_m > 2 * forest.terrain.hill_amplitude_m
    assert np.mean(hill.trail.colors) > np.mean(forest.trail.colors) + 0.2  # lighter trail


def test_bad_biome_files_name_the_field(tmp_path):
    with pytest.raises(BiomeError, match="neither a bundled biome"):
        load_biome("moonscape")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nterrain: {roll_amplitude_m: -1}\n")
    with pytest.raises(BiomeError, match="terrain"):
        load_biome(bad)
    bad.write_text("name: [unclosed\n")
    with pytest.raises(BiomeError, match="not valid YAML"):
        load_biome(bad)


def test_same_seed_same_world_other_seed_other_world(small_world):
    spec = small_world.spec
    again = World(spec)
    assert np.array_equal(again.triangles.vertices, small_world.triangles.vertices)
    assert np.array_equal(again.triangles.surface, small_world.triangles.surface)
    other = World(WorldSpec(route=spec.route, terrain=spec.terrain, texture_px=spec.texture_px, seed=spec.seed + 1))
    assert not np.array_equal(other.trail.xy, small_world.trail.xy)
