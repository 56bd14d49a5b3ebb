"""Scatter trees, bushes, rocks and logs over the terrain and build their low-poly meshes.

Densities come from the biomes (per hectare), blended where biomes meet and, for trees, modulated by a
clustering noise. Nothing is placed on the trail or within its clearance. Heights straddle the 1 m
threshold of the cost rules (bushes, rocks); trees are always tall, logs always low.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.noise import fbm
from sim.world.biome import Biome
from sim.world.classes import Surface
from sim.world.shapes import icosphere, instances, prism
from sim.world.terrain import Terrain

ATLAS_GRID = 4
"""Each material's texture atlas holds ATLAS_GRID x ATLAS_GRID colour patches."""


@dataclass
class ObjectPart:
    """All instances of one mesh kind: triangles, texture coordinates and what they are."""

    material: str
    surface: Surface
    vertices: np.ndarray
    """(N, V, 3) world metres."""
    faces: np.ndarray
    """(N*F, 3) indices into the flattened vertices."""
    uv: np.ndarray
    """(N, V, 2) coordinates in the material's atlas."""
    height: np.ndarray
    """(N,) height of each object above the ground at its base (metres)."""
    tile: np.ndarray
    """(N, 2) tile (row, col) each instance belongs to, for render culling."""
    biome: np.ndarray
    """(N,) index of the biome whose palette the instance wears."""

    @property
    def faces_per_instance(self) -> int:
        return len(self.faces) // max(len(self.vertices), 1)


CLEARANCE_M = {"trees": 2.5, "bushes": 1.2, "rocks": 1.2, "logs": 2.0}
"""Minimum gap (metres) between the trail's edge and an object's centre."""


def _sample_sites(
    rng: np.random.Generator, terrain: Terrain, biomes: list[Biome], kind: str, cluster: bool
) -> np.ndarray:
    """Rejection-sample (N,2) xy sites at the blended density of ``kind``, off the trail, on built tiles."""
    dens = [getattr(b, kind).density_per_ha for b in biomes]
    top = max(dens) * (2.0 if cluster else 1.0)
    area = len(terrain.tiles) * terrain.tile_m**2
    n = rng.poisson(top * area / 1e4)
    tiles = terrain.tiles[rng.integers(0, len(terrain.tiles), n)]
    xy = (tiles[:, ::-1] + rng.random((n, 2))) * terrain.tile_m + terrain.origin
    x, y = xy[:, 0], xy[:, 1]
    w = np.stack([terrain.sample(terrain.biome_w[..., i], x, y) for i in range(len(biomes))], 1)
    local = (w * dens).sum(1)
    if cluster:
        wl = np.mean([b.trees.cluster_wavelength_m for b in biomes])
        local = local * np.clip(1.0 + 2.0 * fbm(rng, x, y, wl, octaves=2), 0.0, 2.0)
    dist = terrain.sample(terrain.trail_dist, x, y)
    half_width = 2.0  # the trail's half-width is at most 2 m
    keep = (rng.random(n) * top < local) & (dist > half_width + CLEARANCE_M[kind])
    keep &= np.hypot(x, y) > 10.0
    return xy[keep]


def _patch(rng: np.random.Generator, n: int) -> np.ndarray:
    """Atlas patch per instance; every patch of an atlas is one of its palette's colours, jittered."""
    return rng.integers(0, ATLAS_GRID * ATLAS_GRID, n)


def _atlas_uv(uv: np.ndarray, patch: np.ndarray) -> np.ndarray:
    """Map template uv (V,2) into each instance's atlas patch: (N,V,2)."""
    g = ATLAS_GRID
    origin = np.stack([patch % g, patch // g], 1)[:, None, :].astype(np.float64)
    return (origin + 0.1 + 0.8 * np.clip(uv, 0, 1)[None]) / g


def _part(
    material: str, surface: Surface, template, scale, yaw, pos, terrain: Terrain, patch, biome, jitter=None
) -> ObjectPart:
    verts, faces = instances(template, scale, yaw, pos, jitter)
    ground = terrain.height_at(pos[:, 0], pos[:, 1])
    return ObjectPart(material, surface, verts, faces, _atlas_uv(template[2], patch),
                      verts[..., 2].max(1) - ground, terrain.tile_of(pos[:, 0], pos[:, 1]), biome)


def _ranges(biomes: list[Biome], kind: str, w: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Draw a height (m) per site from the locally dominant biome's range."""
    lo = np.array([getattr(b, kind).height_m[0] for b in biomes])[w.argmax(1)]
    hi = np.array([getattr(b, kind).height_m[1] for b in biomes])[w.argmax(1)]
    return lo + (hi - lo) * rng.random(len(w))


def _weights(terrain: Terrain, xy: np.ndarray, nb: int) -> np.ndarray:
    return np.stack([terrain.sample(terrain.biome_w[..., i], xy[:, 0], xy[:, 1]) for i in range(nb)], 1)


def _ground(terrain: Terrain, xy: np.ndarray, z_offset: np.ndarray) -> np.ndarray:
    return np.column_stack([xy, terrain.height_at(xy[:, 0], xy[:, 1]) + z_offset])


def build_trees(rng: np.random.Generator, terrain: Terrain, biomes: list[Biome]) -> list[ObjectPart]:
    """Trunks plus crowns; a biome's ``conifer_fraction`` of them get cones, the rest round crowns."""
    xy = _sample_sites(rng, terrain, biomes, "trees", cluster=True)
    w = _weights(terrain, xy, len(biomes))
    h = _ranges(biomes, "trees", w, rng)
    n = len(xy)
    conifer = rng.random(n) < np.array([b.trees.conifer_fraction for b in biomes])[w.argmax(1)]
    yaw = rng.uniform(0, 2 * np.pi, n)
    r_trunk = 0.12 + 0.02 * h * rng.uniform(0.7, 1.3, n)
    parts = [_part("trunk", Surface.TREE, prism(6, 1.0, 0.6, 1.0),
                   np.column_stack([r_trunk, r_trunk, h * np.where(conifer, 0.5, 0.7)]), yaw,
                   _ground(terrain, xy, -0.2), terrain, _patch(rng, n), w.argmax(1))]
    for mask, tmpl, name in ((conifer, prism(8, 1.0, 0.0, 1.0), "conifer"), (~conifer, icosphere(1), "round")):
        k = int(mask.sum())
        if k == 0:
            continue
        hk = h[mask]
        if name == "conifer":
            rad, base, sz = 0.22 * hk * rng.uniform(0.8, 1.2, k), 0.2 * hk, 0.8 * hk
            jit = None
        else:
            rad, sz = 0.28 * hk * rng.uniform(0.8, 1.2, k), 0.22 * hk
            base = hk - sz
            jit = rng.uniform(0.82, 1.12, (k, len(tmpl[0])))
        parts.append(_part("crown", Surface.TREE, tmpl, np.column_stack([rad, rad, sz]), yaw[mask],
                           _ground(terrain, xy[mask], base), terrain, _patch(rng, k), w.argmax(1)[mask],
                           jit))
    parts[0].height = h.copy()  # a trunk belongs to a tree as tall as its crown's top
    return parts


def build_scatter(
    rng: np.random.Generator, terrain: Terrain, biomes: list[Biome], kind: str
) -> ObjectPart | None:
    """Bushes and rocks (jittered ellipsoids) or logs (six-sided prisms lying on the ground)."""
    xy = _sample_sites(rng, terrain, biomes, kind, cluster=False)
    n = len(xy)
    if n == 0:
        return None
    w = _weights(terrain, xy, len(biomes))
    h = _ranges(biomes, kind, w, rng)
    yaw = rng.uniform(0, 2 * np.pi, n)
    patch, biome = _patch(rng, n), w.argmax(1)
    if kind == "logs":
        v, f, uv = prism(6, 1.0, 1.0, 1.0)
        log = (np.column_stack([v[:, 2] - 0.5, v[:, 1], v[:, 0]]), f[:, ::-1], uv)
        length = rng.uniform(2.0, 5.0, n)
        return _part("logs", Surface.LOG, log, np.column_stack([length, h / 2, h / 2]), yaw,
                     _ground(terrain, xy, 0.4 * h), terrain, patch, biome)
    surface = Surface.BUSH if kind == "bushes" else Surface.ROCK
    tmpl = icosphere(1)
    widen = rng.uniform(0.7, 1.4, (n, 2)) if kind == "bushes" else rng.uniform(0.6, 1.1, (n, 2))
    scale = np.column_stack([h[:, None] * widen, 0.55 * h])
    jit = rng.uniform(0.85, 1.1, (n, len(tmpl[0])))
    return _part(kind, surface, tmpl, scale, yaw, _ground(terrain, xy, 0.45 * h), terrain, patch, biome, jit)


def build_objects(rng: np.random.Generator, terrain: Terrain, biomes: list[Biome]) -> list[ObjectPart]:
    """Every object part in the world, trees first."""
    parts = build_trees(rng, terrain, biomes)
    for kind in ("bushes", "rocks", "logs"):
        part = build_scatter(rng, terrain, biomes, kind)
        if part is not None:
            parts.append(part)
    return parts
