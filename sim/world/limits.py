"""How big a world may be: every input that sizes one (a scenario's route, a biome's densities, the
environment's ``reset`` options, ``--seconds`` of a command) is checked against these limits before anything
is built, so that no input asks MuJoCo for more than it takes or a machine of this project for more memory
than it has (docs/inputs.md). The route length is checked first (free); the rest from the trail and its tile
grid, which cost milliseconds."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

MAX_ROUTE_M = 10_000.0
"""Longest route (metres, all segments together), before the trail is even laid. A camera's world meets
MuJoCo's material limit first (~2 km at the default corridor)."""
MAX_DENSITY_PER_HA = 1000.0
"""Densest object kind a biome may ask for (per hectare): a dense young forest."""
MAX_BIOMES = 16
"""Most distinct biomes on one route."""
MAX_MATERIALS = 999
"""MuJoCo's renderer's limit on materials with a skybox (a world a camera draws): one per terrain tile plus
MATERIALS_PER_BIOME."""
MATERIALS_PER_BIOME = 6
"""Object materials per biome: trunk, crown, bushes, rocks, logs, grass tufts."""
MAX_GRID_CELLS = 12_000_000
"""Most heightmap vertices (the trail's bounding box plus the corridor at 1 m): ~150 bytes each."""
MAX_OBJECTS = 50_000
"""Most trees, bushes, rocks and logs a world may expect over its built tiles (~30 kB each)."""
OBJECT_KINDS = ("trees", "bushes", "rocks", "logs")
MAX_TUFTS_PER_M2 = 8.0
"""Densest grass tufts a biome may ask for on the trail's verge (per square metre)."""
MAX_VERGE_M = 10.0
"""Widest verge (metres beyond the trail's edge) a biome may grow tufts on."""
MAX_TUFTS = 60_000
"""Most grass tufts a world may expect along its trail (~5 kB each, triangles, render mesh and BVH)."""


class WorldSizeError(ValueError):
    """A world that would not fit the limits; the message says which limit and by how much."""


def check_route_length(lengths_m: Iterable[float], what: str = "route") -> float:
    """The route's total length (m); raises WorldSizeError unless every length is finite, positive and the
    total within MAX_ROUTE_M."""
    lengths = np.asarray(list(lengths_m), float)
    if not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
        raise WorldSizeError(f"{what}: every segment's length_m must be a positive finite number of metres")
    total = float(lengths.sum())
    if total > MAX_ROUTE_M:
        raise WorldSizeError(f"{what}: {total:.0f} m of route, more than the limit of {MAX_ROUTE_M:.0f} m")
    return total


def check_biome_count(n_biomes: int, what: str = "route") -> None:
    if n_biomes > MAX_BIOMES:
        raise WorldSizeError(f"{what}: {n_biomes} distinct biomes, more than the limit of {MAX_BIOMES}")


def total_density(biome) -> float:
    """Objects per hectare a biome (``sim.world.biome.Biome``) scatters, every kind together."""
    return float(sum(getattr(biome, kind).density_per_ha for kind in OBJECT_KINDS))


def check_grid(n_cells: int, what: str = "route") -> None:
    """Raise WorldSizeError when the heightmap would exceed MAX_GRID_CELLS (the trail winds: the box it
    spans, not its length, sets the grid)."""
    if n_cells > MAX_GRID_CELLS:
        raise WorldSizeError(f"{what}: the trail winds over a {n_cells:,}-vertex terrain grid, more than the "
                             f"limit of {MAX_GRID_CELLS:,}; shorten the route")


def check_renderable(n_tiles: int, n_biomes: int, length_m: float, what: str = "route") -> None:
    """Raise WorldSizeError when a world a camera draws would need more materials than MuJoCo's renderer
    takes (one per terrain tile plus MATERIALS_PER_BIOME per biome)."""
    materials = n_tiles + MATERIALS_PER_BIOME * n_biomes
    if materials > MAX_MATERIALS:
        raise WorldSizeError(f"{what}: {length_m:.0f} m of trail needs {n_tiles} terrain tiles ({materials} "
                             f"materials), more than MuJoCo's renderer takes ({MAX_MATERIALS}); shorten the route")


def check_tufts(trail_m: float, biomes: list, what: str = "route") -> None:
    """Raise WorldSizeError when the densest biome's tufts along both verges of the trail (twice as dense in tall
    grass: an upper bound) would exceed MAX_TUFTS."""
    n = max(2 * b.grass.tufts_per_m2 * 2 * b.grass.verge_m for b in biomes) * trail_m
    if n > MAX_TUFTS:
        raise WorldSizeError(f"{what}: its biomes' grass tufts_per_m2 and verge_m ask for up to ~{n:,.0f} tufts along "
                             f"{trail_m:.0f} m of trail, more than the limit of {MAX_TUFTS:,}; shorten the route or "
                             f"lower tufts_per_m2")


def check_objects(area_m2: float, biomes: list, what: str = "route") -> None:
    """Raise WorldSizeError when the biomes' densest kinds over the built area would scatter more than
    MAX_OBJECTS objects (an upper bound: each kind at its densest biome's density everywhere)."""
    per_ha = sum(max(getattr(b, kind).density_per_ha for b in biomes) for kind in OBJECT_KINDS)
    n = per_ha * area_m2 / 1e4
    if n > MAX_OBJECTS:
        raise WorldSizeError(f"{what}: its biomes' densities ask for up to ~{n:,.0f} objects over "
                             f"{area_m2 / 1e4:.0f} ha of terrain, more than the limit of {MAX_OBJECTS:,}; "
                             f"shorten the route or lower density_per_ha")
