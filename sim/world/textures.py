"""Procedural textures: one per terrain tile (trail and grass painted in), and one atlas per object material.

Every surface gets two layers of noise so none is one flat colour: patch-scale mottling (metres) that also
mixes the palette's colours, and texel-scale grain (centimetres) that stays visible at 10 m.
"""

from __future__ import annotations

import cv2
import numpy as np

from sim.noise import fbm, tileable_detail
from sim.world.biome import Biome
from sim.world.objects import ATLAS_GRID
from sim.world.terrain import COARSE, Terrain

GRAIN_PERIOD = 512
CENTRE_STRIP_M = 0.45
"""Half-width (m) of the strip of grass between a trail's ruts (at 0.75 m) where a biome's colours overlap."""
DEAD_GRASS_SHIFT = 0.3
"""How much more of the grass is dead (the biome's dry grass colour) in metre-scale patches at a colour overlap of
1, and how much more of the trail dark wet litter."""
BARE_GROUND_SHIFT = 0.25
"""How much more of the grass is bare soil at a colour overlap of 1 (a shift of the mottle's threshold)."""


class GroundPainter:
    """Paints the texture of any terrain tile from the terrain's fields and the biomes' palettes."""

    def __init__(self, terrain: Terrain, biomes: list[Biome], rng: np.random.Generator, size: int) -> None:
        self.terrain, self.biomes, self.size = terrain, biomes, size
        self.grids = {"dist": terrain.trail_dist, "half": terrain.trail_half, "lat": terrain.trail_lat,
                      "tall": terrain.tall_mask}
        self.grids.update({f"w{i}": np.ascontiguousarray(terrain.biome_w[..., i]) for i in range(len(biomes))})
        self.grain = tileable_detail(rng, GRAIN_PERIOD)
        self.grain2 = tileable_detail(rng, GRAIN_PERIOD, octaves=3)
        self.clumps = tileable_detail(rng, GRAIN_PERIOD, octaves=3, first_cells=8)
        ny, nx = terrain.shape
        xs = terrain.origin[0] + np.arange(0, nx, COARSE) * terrain.cell_m
        ys = terrain.origin[1] + np.arange(0, ny, COARSE) * terrain.cell_m
        gx, gy = np.meshgrid(xs, ys)
        self.mottle = fbm(rng, gx, gy, 9.0, octaves=3).astype(np.float32)
        self.mix = fbm(rng, gx, gy, 30.0, octaves=2).astype(np.float32)

    def _fields(self, row: int, col: int, n: int) -> dict[str, np.ndarray]:
        """Terrain fields resampled on an n x n texel grid of tile (row, col); rows run from +y to -y."""
        t = self.terrain
        cells = t.tile_cells
        f = np.arange(n, dtype=np.float32) / (n - 1) * cells  # edge texels sit on the tile's edges
        cc = col * cells + f
        rr = row * cells + (cells - f)  # texture row 0 is the tile's +y edge
        mx, my = np.meshgrid(cc, rr)

        def at(grid: np.ndarray, scale: float = 1.0) -> np.ndarray:
            return cv2.remap(grid, mx / scale, my / scale, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

        fields = {k: at(g) for k, g in self.grids.items()}
        fields["mottle"], fields["mix"] = at(self.mottle, COARSE), at(self.mix, COARSE)
        return fields

    def _texels(self, row: int, col: int) -> tuple[np.ndarray, np.ndarray]:
        """Indices into the periodic detail textures of tile (row, col)'s texels, continuous across tiles."""
        n = self.size
        return (np.arange(n) + (10_000 - row) * (n - 1)) % GRAIN_PERIOD, (np.arange(n) + col * (n - 1)) % GRAIN_PERIOD

    def _grain(self, row: int, col: int) -> tuple[np.ndarray, np.ndarray]:
        """Texel-scale grain at full texture resolution, continuous across tiles."""
        gj, gi = self._texels(row, col)
        return self.grain[np.ix_(gj, gi)], self.grain2[np.ix_((gj * 3) % GRAIN_PERIOD, (gi * 3) % GRAIN_PERIOD)]

    def paint(self, row: int, col: int) -> np.ndarray:
        """The (size, size, 3) uint8 RGB texture of tile (row, col).

        Colours vary over decimetres, so they are mixed at half resolution and upsampled; the grain that
        makes ground detail visible is applied at full resolution.
        """
        half = self.size // 2
        f = self._fields(row, col, half)
        gj, gi = self._texels(row, col)
        f["clumps"] = cv2.resize(self.clumps[np.ix_(gj, gi)], (half, half), interpolation=cv2.INTER_AREA)
        rgb = np.zeros((half, half, 3), np.float32)
        tall = np.zeros((half, half), np.float32)
        for i, b in enumerate(self.biomes):
            w = f[f"w{i}"]
            if w.max() > 1e-3:
                rgb += w[..., None] * self._biome_rgb(b, f)
                tall += w * b.texture.grain_contrast
        full = cv2.resize(rgb, (self.size, self.size), interpolation=cv2.INTER_LINEAR)
        contrast = cv2.resize(tall, (self.size, self.size), interpolation=cv2.INTER_LINEAR)
        tallw = cv2.resize(np.clip((f["tall"] - 0.3) / 0.4, 0, 1), (self.size, self.size))
        grain, grain2 = self._grain(row, col)
        shade = 1 + contrast * 1.4 * grain + 0.25 * tallw * grain2
        return (np.clip(full * shade[..., None], 0, 1) * 255).astype(np.uint8)

    def _biome_rgb(self, b: Biome, f: dict[str, np.ndarray]) -> np.ndarray:
        """One biome's colours over the tile: grass patches, tall grass, dirt spots, then the trail."""
        mix = np.clip(f["mix"] * 1.6 + 0.5, 0, 1)[..., None]
        short = _palette_blend(b.grass.short_colors, mix)
        tall = _palette_blend(b.grass.tall_colors, mix)
        tall_w = np.clip((f["tall"] - 0.3) / 0.4, 0, 1)[..., None]
        grass = short * (1 - tall_w) + tall * tall_w
        ov = b.texture.colour_overlap
        dirt = np.clip((f["mottle"] - 0.35 + BARE_GROUND_SHIFT * ov) * 4, 0, 1)[..., None] * (0.6 + 0.3 * ov)
        ground = grass * (1 - dirt) + np.asarray(b.grass.dirt_color) * dirt
        trail = _palette_blend(b.trail.colors, np.clip(f["mottle"] * 2 + 0.5, 0, 1)[..., None])
        rut = np.exp(-(((np.abs(f["lat"]) - 0.75) / 0.22) ** 2))[..., None]
        trail = trail * (1 - 0.6 * rut) + np.asarray(b.trail.rut_color) * 0.6 * rut
        if ov > 0:  # metre-scale patches of dead grass in the grass, of dark wet litter on the trail
            dead = np.clip((f["clumps"] - (0.35 - DEAD_GRASS_SHIFT * ov)) * 3, 0, 1)[..., None] * ov
            ground = ground * (1 - 0.7 * dead) + np.asarray(b.sequences.dry_grass_color) * 0.7 * dead
            litter = np.clip((-f["clumps"] - (0.35 - DEAD_GRASS_SHIFT * ov)) * 3, 0, 1)[..., None] * ov
            trail = trail * (1 - 0.35 * litter)
            # grass grows between the ruts and over the trail in patches, as on a two-track
            strip = np.exp(-((f["lat"] / CENTRE_STRIP_M) ** 4)) * np.clip(0.7 + 1.5 * f["clumps"], 0, 1)
            cover = (ov * np.clip(strip + np.clip(f["mix"] - 0.1, 0, 1) * 3, 0, 1))[..., None]
            trail = trail * (1 - cover) + grass * cover
        edge = np.clip((f["dist"] - f["half"]) / b.trail.edge_softness_m + 0.5, 0, 1)[..., None]
        rgb = trail * (1 - edge) + ground * edge
        return rgb * (1 + b.texture.patch_contrast * f["mottle"])[..., None]


def _palette_blend(colors: list[tuple[float, float, float]], t: np.ndarray) -> np.ndarray:
    """Piecewise-linear blend through the palette as t goes 0 -> 1 (t has a trailing axis of 1)."""
    pal = np.asarray(colors, np.float32)
    pos = t * (len(pal) - 1)
    out = np.zeros(t.shape[:-1] + (3,), np.float32)
    for k, colour in enumerate(pal):
        out += np.maximum(0.0, 1.0 - np.abs(pos - k)) * colour
    return out


def borrowed_patches(overlap: float) -> set[int]:
    """Which of an atlas's ATLAS_GRID^2 patches wear the look-alike palette at this overlap: the first
    round(overlap * n) of a fixed stride through them, so the share is exact and spread over the atlas."""
    n = ATLAS_GRID * ATLAS_GRID
    return {(k * 7) % n for k in range(round(overlap * n))}


def paint_atlas(
    colors: list[tuple[float, float, float]], rng: np.random.Generator, size: int = 256, contrast: float = 0.35,
    lookalike: list[tuple[float, float, float]] | None = None, overlap: float = 0.0,
) -> np.ndarray:
    """A (size, size, 3) atlas of ATLAS_GRID^2 patches, patch k in colour k % len(colors), each jittered; an
    ``overlap`` share of them in ``lookalike``'s colours instead (what the object can be mistaken for)."""
    g = ATLAS_GRID
    p = size // g
    grain = tileable_detail(rng, size)
    atlas = np.zeros((size, size, 3), np.float32)
    borrowed = borrowed_patches(overlap) if lookalike else set()
    for k in range(g * g):
        tint = rng.uniform(0.85, 1.15) * rng.uniform(0.96, 1.04, 3)  # brightness, and a little hue
        palette = lookalike if k in borrowed else colors
        base = np.asarray(palette[k % len(palette)], np.float32) * tint
        r, c = divmod(k, g)
        atlas[r * p:(r + 1) * p, c * p:(c + 1) * p] = base
    atlas *= (1 + contrast * 1.5 * grain)[..., None]
    return (np.clip(atlas, 0, 1) * 255).astype(np.uint8)
