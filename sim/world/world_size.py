"""A world's size from its spec alone, before anything is built: the trail is laid (milliseconds) and its tile
grid counted, then checked against ``sim/world/limits.py``. ``World`` runs this first; validators of inputs
(scenarios, the environment) run it to refuse a world before work starts."""

from __future__ import annotations

import hashlib
from functools import lru_cache

import numpy as np

from sim.world.limits import (
    check_biome_count,
    check_grid,
    check_objects,
    check_renderable,
    check_route_length,
    check_tufts,
)
from sim.world.route import RouteSpec, Trail, build_trail
from sim.world.terrain_spec import TerrainSpec
from sim.world.tiles import TileGrid, tile_grid


def world_seeds(seed: int) -> list[np.random.SeedSequence]:
    """The independent streams of a world: trail, terrain, objects, textures."""
    return np.random.SeedSequence(seed).spawn(4)


def route_world_seed(seed: int, pairs: list[tuple[str, int]]) -> int:
    """A world's seed from a scenario seed and its route's (biome, sequence) pairs: stable in both, so sequence 2
    of a biome is another stretch of country than sequence 1."""
    key = f"{seed}|" + "|".join(f"{b}:{s}" for b, s in pairs)
    return int(hashlib.sha256(key.encode()).hexdigest()[:8], 16)


def world_trail(route: RouteSpec, seed: int) -> Trail:
    """The trail a world of this route and seed lays."""
    return build_trail(route, np.random.default_rng(world_seeds(seed)[0]))


@lru_cache(maxsize=64)
def _shared_trail_and_grid(route: RouteSpec, terrain: TerrainSpec, seed: int) -> tuple[Trail, TileGrid]:
    """The trail and grid of a route, kept for checks that only read them (a sweep validates every run of one
    route: 0.1 s each)."""
    trail = world_trail(route, seed)
    return trail, tile_grid(trail.xy, terrain)


def check_world_size(route: RouteSpec, terrain: TerrainSpec, seed: int, biomes: dict, rendered: bool = True,
                     what: str = "route", shared: bool = False) -> tuple[Trail, TileGrid]:
    """The world's trail and tile grid, after checking that the world fits every limit (``biomes``: name ->
    Biome of each segment; ``rendered``: a camera will draw it, so MuJoCo's material limit applies too);
    raises WorldSizeError naming ``what`` otherwise. ``shared``: the trail and grid may be ones returned before
    (the caller only checks, and must not change them)."""
    length = check_route_length((seg.length_m for seg in route.segments), what)
    check_biome_count(len(biomes), what)
    if shared:
        trail, grid = _shared_trail_and_grid(route, terrain, seed)
    else:
        trail = world_trail(route, seed)
        grid = tile_grid(trail.xy, terrain)
    check_grid(grid.cells, what)
    if rendered:
        check_renderable(len(grid.tiles), len(biomes), length, what)
    tile_m = terrain.cell_m * terrain.tile_cells
    on_route = [biomes[s.biome] for s in route.segments]
    check_objects(len(grid.tiles) * tile_m**2, on_route, what)
    check_tufts(length, on_route, what)
    return trail, grid
