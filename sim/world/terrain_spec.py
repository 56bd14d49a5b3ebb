"""The terrain grid's settings, apart from the terrain builder so that validating an input (a scenario's
route size) needs none of the builder's libraries."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TerrainSpec:
    """Grid resolution and extent (metres)."""

    cell_m: float = 1.0
    """Grid spacing of the heightmap. Every 1 m cell is two world triangles: the same ones are drawn by
    MuJoCo, ray cast by Open3D and, as a heightfield, collided with; texture carries the finer detail."""
    tile_cells: int = 25
    corridor_m: float = 130.0
    """Tiles whose centre is farther than this from the trail are not built."""
    trail_smoothing_m: float = 12.0
    """Standard deviation of the along-trail smoothing of the trail's height profile."""
    grading_m: float = 5.0
    """Width of the blend from the trail's edge into the natural ground."""
