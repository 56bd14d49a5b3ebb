"""Which terrain tiles a trail's world has: a grid of square tiles over the trail's bounding box (plus the
corridor), of which only those whose centre lies within ``corridor_m`` of a trail sample are built. Numpy
alone, so that a world's size can be known (and refused) before any of it is built."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.world.terrain_spec import TerrainSpec


@dataclass(frozen=True)
class TileGrid:
    """The terrain grid: its origin (m), tile counts along y (rows) and x (columns), and the built tiles."""

    lo: np.ndarray
    """(2,) world xy (m) of the grid's lower corner."""
    rows: int
    cols: int
    tiles: np.ndarray
    """(T, 2) (row, col) of each built tile, row-major order."""
    tile_cells: int

    @property
    def cells(self) -> int:
        """Vertices of the dense heightmap grid the terrain allocates (every array of it has this many)."""
        return (self.rows * self.tile_cells + 1) * (self.cols * self.tile_cells + 1)


def tile_grid(trail_xy: np.ndarray, spec: TerrainSpec, chunk: int = 4096) -> TileGrid:
    """The grid and its built tiles for trail samples ``trail_xy`` (N, 2) m. A tile is built when some sample
    lies closer than ``corridor_m`` to its centre (checked over the tiles around each sample, in chunks)."""
    tile_m = spec.cell_m * spec.tile_cells
    # tile edges are offset from the start line so the straight lead-in does not run along a texture seam
    lo = np.floor((trail_xy.min(0) - spec.corridor_m) / tile_m) * tile_m - 0.37 * tile_m
    hi = np.ceil((trail_xy.max(0) + spec.corridor_m) / tile_m) * tile_m
    cols, rows = ((hi - lo) / tile_m).astype(int)
    reach = int(np.ceil(spec.corridor_m / tile_m)) + 1
    offsets = np.stack(np.meshgrid(np.arange(-reach, reach + 1), np.arange(-reach, reach + 1)), -1).reshape(-1, 2)
    built = np.zeros(rows * cols, bool)
    for start in range(0, len(trail_xy), chunk):
        xy = trail_xy[start:start + chunk]
        home = np.floor((xy - lo) / tile_m).astype(np.int64)  # (n, 2) col, row
        cand = home[:, None, :] + offsets[None]  # (n, K, 2)
        ok = (cand[..., 0] >= 0) & (cand[..., 0] < cols) & (cand[..., 1] >= 0) & (cand[..., 1] < rows)
        centre = lo + (cand + 0.5) * tile_m
        near = ok & (np.hypot(*(centre - xy[:, None, :]).transpose(2, 0, 1)) < spec.corridor_m)
        built[cand[..., 1][near] * cols + cand[..., 0][near]] = True
    flat = np.flatnonzero(built)
    return TileGrid(lo, int(rows), int(cols), np.stack([flat // cols, flat % cols], 1), spec.tile_cells)
