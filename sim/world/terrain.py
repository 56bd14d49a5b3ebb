"""The terrain: a procedural heightmap on a regular grid with the trail graded into it.

Heights are rolling fBm plus long hills plus small bumps, with amplitudes blended between biomes, and
occasional steep banks beside the trail. The trail's profile is the smoothed ground along its centreline,
blended laterally into the surroundings. The grid is cut into square tiles; only tiles within
``corridor_m`` of the trail exist (they become MuJoCo heightfields and Open3D triangles).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.spatial import cKDTree

from sim.noise import fbm
from sim.world.biome import Biome
from sim.world.classes import Surface
from sim.world.route import Trail
from sim.world.terrain_spec import TerrainSpec as TerrainSpec  # re-exported: where it was
from sim.world.tiles import TileGrid, tile_grid


@dataclass
class Terrain:
    """Heights (ny, nx) at grid vertices, per-cell surface classes, and trail-relative coordinates."""

    origin: np.ndarray
    cell_m: float
    tile_cells: int
    height: np.ndarray
    cell_class: np.ndarray
    trail_dist: np.ndarray
    trail_s: np.ndarray
    biome_w: np.ndarray
    tall_mask: np.ndarray
    """1.0 where tall grass grows, else 0.0 (float32 so it can be sampled bilinearly)."""
    trail_lat: np.ndarray
    """Signed lateral offset (m, + left of the direction of travel) from the trail centreline."""
    trail_half: np.ndarray
    """Half-width (m) of the trail at the nearest centreline sample."""
    """Signed lateral offset (m, + left of the direction of travel) from the trail centreline."""
    tiles: np.ndarray
    """(T, 2) integer (tile_row, tile_col) of the tiles that exist."""

    @property
    def shape(self) -> tuple[int, int]:
        return self.height.shape

    @property
    def tile_m(self) -> float:
        return self.cell_m * self.tile_cells

    def tile_of(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N,2) integer (tile_row, tile_col) containing each world point."""
        return np.stack([np.floor((np.asarray(y) - self.origin[1]) / self.tile_m),
                         np.floor((np.asarray(x) - self.origin[0]) / self.tile_m)], -1).astype(np.int64)

    def tile_exists(self, tile_rc: np.ndarray) -> np.ndarray:
        """Whether each (tile_row, tile_col) is one of the built tiles."""
        ntc = self.shape[1] // self.tile_cells + 1
        built = np.zeros((self.shape[0] // self.tile_cells + 1) * ntc, bool)
        built[self.tiles[:, 0] * ntc + self.tiles[:, 1]] = True
        r, c = tile_rc[..., 0], tile_rc[..., 1]
        ok = (r >= 0) & (c >= 0) & (r * ntc + c < len(built)) & (c < ntc)
        return ok & built[np.where(ok, r * ntc + c, 0)]

    def vertex_xy(self, rows: np.ndarray, cols: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World x, y (metres) of grid vertices."""
        return self.origin[0] + cols * self.cell_m, self.origin[1] + rows * self.cell_m

    def height_at(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear terrain height (metres) at world points."""
        return self.sample(self.height, x, y)

    def ground_surface(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface class (trail, grass, tall grass) of ground points, from the continuous trail-distance and
        grass fields: the same edges the ground textures are painted with, finer than the 0.5 m cells."""
        x, y = np.asarray(x), np.asarray(y)
        tall, dist, half = self.sample_many((self.tall_mask, self.trail_dist, self.trail_half), x, y)
        cls = np.full(x.shape, Surface.GRASS, np.uint8)
        cls[tall > 0.5] = Surface.TALL_GRASS
        cls[dist < half] = Surface.TRAIL
        return cls

    def sample(self, grid: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Bilinear sample of a vertex-grid field (height, trail distance, ...) at world points."""
        return self.sample_many((grid,), x, y)[0]

    def sample_many(self, grids: tuple[np.ndarray, ...], x: np.ndarray, y: np.ndarray) -> list[np.ndarray]:
        """``sample`` of several fields at the same points, the cells and weights found once."""
        fc = (np.asarray(x) - self.origin[0]) / self.cell_m
        fr = (np.asarray(y) - self.origin[1]) / self.cell_m
        c0 = np.clip(np.floor(fc).astype(np.int64), 0, self.shape[1] - 2)
        r0 = np.clip(np.floor(fr).astype(np.int64), 0, self.shape[0] - 2)
        tc, tr = np.clip(fc - c0, 0, 1), np.clip(fr - r0, 0, 1)
        out = []
        for h in grids:
            top = h[r0, c0] * (1 - tc) + h[r0, c0 + 1] * tc
            bot = h[r0 + 1, c0] * (1 - tc) + h[r0 + 1, c0 + 1] * tc
            out.append(top * (1 - tr) + bot * tr)
        return out

COARSE = 4
"""Long-wavelength fields are computed every COARSE cells and upsampled bilinearly (they are smooth)."""


def _upsample(field: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Bilinear upsampling of a field sampled every COARSE vertices to the full vertex grid."""
    rows = np.arange(shape[0], dtype=np.float32) / COARSE
    cols = np.arange(shape[1], dtype=np.float32) / COARSE
    mx, my = np.meshgrid(cols, rows)
    return cv2.remap(field.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def _query(trail: Trail, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
    """Exact distance (m), nearest sample index and signed lateral offset (m, + left) to the centreline."""
    dist, idx = cKDTree(trail.xy).query(np.stack([x.ravel(), y.ravel()], axis=1), workers=2)
    idx = idx.reshape(x.shape)
    h = trail.heading[idx]
    lat = -(x - trail.xy[idx, 0]) * np.sin(h) + (y - trail.xy[idx, 1]) * np.cos(h)
    return dist.reshape(x.shape), idx, lat


def _nearest_trail(trail: Trail, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, ...]:
    """Trail-relative coordinates of every vertex: exact within 15 m of the trail, interpolated beyond."""
    cd, ci, cl = _query(trail, x[::COARSE, ::COARSE], y[::COARSE, ::COARSE])
    dist, lat = _upsample(cd, x.shape), _upsample(cl, x.shape)
    idx = np.rint(_upsample(ci.astype(np.float32), x.shape)).astype(np.int64)
    near = dist < 15.0
    nd, ni, nl = _query(trail, x[near], y[near])
    dist[near], idx[near], lat[near] = nd, ni, nl
    return dist, idx, lat


def _natural_height(
    rng: np.random.Generator, x: np.ndarray, y: np.ndarray, w: np.ndarray, biomes: list[Biome]
) -> np.ndarray:
    """Rolling ground + hills + bumps, each noise shared by all biomes and scaled by blended amplitudes."""
    amp = {k: sum(w[..., i] * getattr(b.terrain, k) for i, b in enumerate(biomes)) for k in
           ("roll_amplitude_m", "hill_amplitude_m", "bumps_amplitude_m")}
    wl_roll = float(np.mean([b.terrain.roll_wavelength_m for b in biomes]))
    wl_hill = float(np.mean([b.terrain.hill_wavelength_m for b in biomes]))
    xc, yc = x[::COARSE, ::COARSE], y[::COARSE, ::COARSE]
    roll = _upsample(fbm(rng, xc, yc, wl_roll, octaves=3), x.shape)
    hill = _upsample(fbm(rng, xc, yc, wl_hill, octaves=2), x.shape)
    bumps = fbm(rng, x, y, 4.0, octaves=2)
    return amp["roll_amplitude_m"] * roll + amp["hill_amplitude_m"] * hill + amp["bumps_amplitude_m"] * bumps


def _banks(
    rng: np.random.Generator, trail: Trail, idx: np.ndarray, lat: np.ndarray, biomes: list[Biome]
) -> np.ndarray:
    """Steep earth banks (terraces) parallel to the trail, 9-30 m off it, a few per kilometre."""
    rise = np.zeros(idx.shape, np.float32)
    s_cell = trail.s[idx]
    for i, b in enumerate(biomes):
        share = trail.biome_weights[:, i].sum() * trail.ds
        for _ in range(rng.poisson(b.terrain.banks_per_km * share / 1000.0)):
            s0 = rng.uniform(trail.s[0] + 60, trail.s[-1] - 60)
            if trail.biome_weights[trail.index_at(s0), i] < 0.5:
                continue
            length, side, off = rng.uniform(25, 60), rng.choice([-1.0, 1.0]), rng.uniform(9, 30)
            height = rng.uniform(*b.terrain.bank_height_m)
            across = np.clip((side * lat - off) / (height * 0.6), 0, 1)
            along = np.clip(np.minimum(s_cell - s0, s0 + length - s_cell) / 8.0, 0, 1)
            rise += height * across * across * (3 - 2 * across) * along
    return rise


def build_terrain(
    trail: Trail, biomes: list[Biome], rng: np.random.Generator, spec: TerrainSpec | None = None,
    grid: TileGrid | None = None,
) -> Terrain:
    """Generate the heightmap, grade the trail into it, and classify every cell (``grid``: the trail's tile
    grid when the caller has it already, as ``World`` has from sizing the world)."""
    spec = TerrainSpec() if spec is None else spec
    grid = tile_grid(trail.xy, spec) if grid is None else grid
    lo, ntr, ntc, tiles = grid.lo, grid.rows, grid.cols, grid.tiles
    ny, nx = ntr * spec.tile_cells + 1, ntc * spec.tile_cells + 1
    x, y = np.meshgrid(lo[0] + np.arange(nx) * spec.cell_m, lo[1] + np.arange(ny) * spec.cell_m)
    dist, idx, lat = _nearest_trail(trail, x, y)
    w = trail.biome_weights[idx]
    height = _natural_height(rng, x, y, w, biomes) + _banks(rng, trail, idx, lat, biomes)
    height = _grade_trail(trail, height, dist, idx, x, y, spec)
    tall = _tall_grass_mask(rng, x, y, w, biomes)
    cell_class = _classify_cells(trail, dist, idx, tall)
    tall = tall.astype(np.float32)
    return Terrain(lo, spec.cell_m, spec.tile_cells, height.astype(np.float64), cell_class,
                   dist.astype(np.float32), trail.s[idx].astype(np.float32), w.astype(np.float32),
                   tall, lat.astype(np.float32), (trail.width[idx] / 2).astype(np.float32), tiles)


def _grade_trail(
    trail: Trail, height: np.ndarray, dist: np.ndarray, idx: np.ndarray, x: np.ndarray, y: np.ndarray,
    spec: TerrainSpec,
) -> np.ndarray:
    """Replace the ground near the trail by the trail's smooth, level-across profile."""
    c = ((trail.xy - [x[0, 0], y[0, 0]]) / spec.cell_m)
    r, col = np.clip(np.rint(c[:, 1]).astype(int), 0, height.shape[0] - 1), np.clip(
        np.rint(c[:, 0]).astype(int), 0, height.shape[1] - 1)
    profile = gaussian_filter1d(height[r, col], spec.trail_smoothing_m / trail.ds, mode="nearest")
    half = trail.width[idx] / 2
    t = np.clip((dist - half - 0.5) / spec.grading_m, 0, 1)
    blend = 1 - t * t * (3 - 2 * t)
    return blend * profile[idx] + (1 - blend) * height


def _tall_grass_mask(
    rng: np.random.Generator, x: np.ndarray, y: np.ndarray, w: np.ndarray, biomes: list[Biome]
) -> np.ndarray:
    """Patches of tall grass covering about the biome's ``tall_fraction`` of the ground."""
    frac = sum(w[..., i] * b.grass.tall_fraction for i, b in enumerate(biomes))
    wl = float(np.mean([b.grass.patch_wavelength_m for b in biomes]))
    n = _upsample(fbm(rng, x[::COARSE, ::COARSE], y[::COARSE, ::COARSE], wl, octaves=3), x.shape)
    # fBm here is roughly uniform in [-0.6, 0.6]; map the fraction to a threshold on it.
    return n > (0.6 - 1.2 * frac)


def _classify_cells(trail: Trail, dist: np.ndarray, idx: np.ndarray, tall: np.ndarray) -> np.ndarray:
    """Surface class per cell (ny-1, nx-1) from its centre's distance to the trail and the grass mask."""
    d = 0.25 * (dist[:-1, :-1] + dist[1:, :-1] + dist[:-1, 1:] + dist[1:, 1:])
    half = trail.width[idx[:-1, :-1]] / 2
    cls = np.where(tall[:-1, :-1], Surface.TALL_GRASS, Surface.GRASS).astype(np.uint8)
    cls[d < half] = Surface.TRAIL
    return cls
