"""How big a world may be: every input that sizes one (a scenario's route, a biome's densities, the
environment's ``reset`` options, ``--seconds`` of a command) is checked against these limits before anything
is built, so no input can ask for more memory than a machine of this project has (docs/inputs.md)."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

MAX_ROUTE_M = 8000.0
"""Longest route (metres, all segments together): the terrain grid grows with it, ~0.3 GB per km."""
MAX_DENSITY_PER_HA = 1000.0
"""Densest object kind a biome may ask for (per hectare): a dense young forest."""
MAX_OBJECTS = 50_000
"""Most trees, bushes, rocks and logs a world may expect over its route's corridor (~30 kB each)."""
OBJECT_KINDS = ("trees", "bushes", "rocks", "logs")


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


def expected_objects(lengths_m: Iterable[float], densities_per_ha: Iterable[float], corridor_m: float) -> float:
    """How many objects a route is expected to carry: each segment's length (m) times the corridor on both
    sides of the trail, times the sum of its biome's densities (per hectare)."""
    return float(sum(length * 2.0 * corridor_m / 1e4 * density
                     for length, density in zip(lengths_m, densities_per_ha, strict=True)))


def check_objects(lengths_m: list[float], densities_per_ha: list[float], corridor_m: float,
                  what: str = "route") -> None:
    """Raise WorldSizeError when the route's biomes would scatter more than MAX_OBJECTS objects."""
    n = expected_objects(lengths_m, densities_per_ha, corridor_m)
    if n > MAX_OBJECTS:
        raise WorldSizeError(f"{what}: its biomes' densities ask for ~{n:,.0f} objects over {sum(lengths_m):.0f} m "
                             f"of route, more than the limit of {MAX_OBJECTS:,}; shorten the route or lower "
                             f"density_per_ha")


def total_density(biome) -> float:
    """Objects per hectare a biome (``sim.world.biome.Biome``) scatters, every kind together."""
    return float(sum(getattr(biome, kind).density_per_ha for kind in OBJECT_KINDS))


def check_world_size(route, biomes: dict, corridor_m: float) -> None:
    """Raise WorldSizeError unless a route (``RouteSpec``) over these biomes (name -> ``Biome``) fits the
    limits; cheap, so callers run it before any building."""
    lengths = [seg.length_m for seg in route.segments]
    check_route_length(lengths)
    densities = [total_density(biomes[seg.biome]) for seg in route.segments]
    check_objects(lengths, densities, corridor_m)
