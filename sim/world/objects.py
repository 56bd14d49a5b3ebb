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
from sim.world.shapes import icosphere, instances, prism, tuft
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
    ground_slope_deg: np.ndarray | None = None
    """(N,) slope (deg) of the ground under each instance, for parts that are ground cover (grass tufts): truth
    judges them by it, as it judges the grass around them, not by the steep sides of their blades."""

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


def _blobs(
    rng: np.random.Generator, centre: np.ndarray, radii: np.ndarray, k: np.ndarray, lift: float = 1.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split each of N ellipsoids (centre (N,3), radii (N,3)) into k[i] smaller overlapping blobs inside it:
    their centres (M,3), radii (M,3) and the index of the ellipsoid each belongs to (M,). A blob's size shrinks
    as 1.2 / k^(1/3) of its ellipsoid's; ``lift`` scales the vertical spread of the blobs."""
    owner = np.repeat(np.arange(len(centre)), k)
    frac = np.minimum(1.0, 1.2 / np.cbrt(k[owner]))[:, None]
    d = rng.normal(size=(len(owner), 3))
    d /= np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-9)
    reach = np.cbrt(rng.uniform(0.2, 1.0, (len(owner), 1))) * (1 - frac)
    offset = d * reach * radii[owner] * np.array([1.0, 1.0, lift])
    return centre[owner] + offset, radii[owner] * frac * rng.uniform(0.85, 1.15, (len(owner), 1)), owner


def _clusters(biomes: list[Biome], dominant: np.ndarray, field: str) -> np.ndarray:
    """Per site, the ``trees.crown_clusters`` or ``bushes.clusters`` of its dominant biome."""
    kind, name = field.split(".")
    return np.array([getattr(getattr(b, kind), name) for b in biomes], np.int64)[dominant]


def _round_crowns(rng, terrain, xy, hk, yaw, biome, k) -> ObjectPart:
    """Round crowns: one jittered sphere each (k = 1), or k foliage clusters within that sphere's ellipsoid."""
    tmpl = icosphere(1)
    n = len(xy)
    rad, sz = 0.28 * hk * rng.uniform(0.8, 1.2, n), 0.22 * hk
    centre = _ground(terrain, xy, hk - sz)
    if (k == 1).all():
        jit = rng.uniform(0.82, 1.12, (n, len(tmpl[0])))
        return _part("crown", Surface.TREE, tmpl, np.column_stack([rad, rad, sz]), yaw, centre, terrain,
                     _patch(rng, n), biome, jit)
    pos, radii, owner = _blobs(rng, centre, np.column_stack([rad, rad, sz]), k)
    m = len(owner)
    tmpl = icosphere(0)  # clusters overlap: a coarser blob each keeps a crown's triangles near one sphere's
    jit = rng.uniform(0.8, 1.15, (m, len(tmpl[0])))
    return _part("crown", Surface.TREE, tmpl, radii, rng.uniform(0, 2 * np.pi, m), pos, terrain, _patch(rng, m),
                 biome[owner], jit)


def _conifer_crowns(rng, terrain, xy, hk, yaw, biome, k) -> ObjectPart:
    """Conifer crowns: one cone each (k = 1), or k overlapping skirts, each narrower and higher than the one
    below, with ragged rims; the top one ends at the tree's height."""
    n = len(xy)
    rad = 0.22 * hk * rng.uniform(0.8, 1.2, n)
    if (k == 1).all():
        return _part("crown", Surface.TREE, prism(8, 1.0, 0.0, 1.0), np.column_stack([rad, rad, 0.8 * hk]), yaw,
                     _ground(terrain, xy, 0.2 * hk), terrain, _patch(rng, n), biome)
    owner = np.repeat(np.arange(n), k)
    tier = np.arange(len(owner)) - np.repeat(np.cumsum(k) - k, k)
    frac = tier / k[owner]
    span = 0.8 * hk[owner]
    base = 0.2 * hk[owner] + span * 0.85 * frac
    top = 0.2 * hk[owner] + span * (0.45 + 0.55 * (tier + 1) / k[owner])
    r = rad[owner] * (1 - 0.6 * frac)
    tmpl = prism(8, 1.0, 0.0, 1.0)
    rim = np.ones((len(owner), len(tmpl[0])))
    rim[:, :8] = rng.uniform(0.7, 1.15, (len(owner), 8))
    return _part("crown", Surface.TREE, tmpl, np.column_stack([r, r, top - base]),
                 rng.uniform(0, 2 * np.pi, len(owner)), _ground(terrain, xy[owner], base), terrain,
                 _patch(rng, len(owner)), biome[owner], rim)


def build_trees(rng: np.random.Generator, terrain: Terrain, biomes: list[Biome]) -> list[ObjectPart]:
    """Trunks plus crowns; a biome's ``conifer_fraction`` of them get conifer crowns, the rest round ones."""
    xy = _sample_sites(rng, terrain, biomes, "trees", cluster=True)
    w = _weights(terrain, xy, len(biomes))
    h = _ranges(biomes, "trees", w, rng)
    n = len(xy)
    dominant = w.argmax(1)
    conifer = rng.random(n) < np.array([b.trees.conifer_fraction for b in biomes])[dominant]
    yaw = rng.uniform(0, 2 * np.pi, n)
    r_trunk = 0.12 + 0.02 * h * rng.uniform(0.7, 1.3, n)
    parts = [_part("trunk", Surface.TREE, prism(6, 1.0, 0.6, 1.0),
                   np.column_stack([r_trunk, r_trunk, h * np.where(conifer, 0.5, 0.7)]), yaw,
                   _ground(terrain, xy, -0.2), terrain, _patch(rng, n), dominant)]
    k = _clusters(biomes, dominant, "trees.crown_clusters")
    for mask, build in ((conifer, _conifer_crowns), (~conifer, _round_crowns)):
        if mask.any():
            parts.append(build(rng, terrain, xy[mask], h[mask], yaw[mask], dominant[mask], k[mask]))
    parts[0].height = h.copy()  # a trunk belongs to a tree as tall as its crown's top
    return parts


def _bushes(rng, terrain, xy, h, yaw, patch, biome, k) -> ObjectPart:
    """Bushes: one jittered ellipsoid each (k = 1), or k foliage blobs within it; every blob carries its
    bush's height (the top of its highest blob), which is what truth and LiDAR judge."""
    tmpl = icosphere(1)
    n = len(xy)
    scale = np.column_stack([h[:, None] * rng.uniform(0.7, 1.4, (n, 2)), 0.55 * h])
    jit = rng.uniform(0.85, 1.1, (n, len(tmpl[0])))
    centre = _ground(terrain, xy, 0.45 * h)
    if (k == 1).all():
        return _part("bushes", Surface.BUSH, tmpl, scale, yaw, centre, terrain, patch, biome, jit)
    pos, radii, owner = _blobs(rng, centre, scale, k, lift=0.4)
    m = len(owner)
    tmpl = icosphere(0)
    part = _part("bushes", Surface.BUSH, tmpl, radii, rng.uniform(0, 2 * np.pi, m), pos, terrain,
                 _patch(rng, m), biome[owner], rng.uniform(0.8, 1.15, (m, len(tmpl[0]))))
    top = np.zeros(n)
    np.maximum.at(top, owner, part.height)
    part.height = top[owner]
    return part


def build_scatter(
    rng: np.random.Generator, terrain: Terrain, biomes: list[Biome], kind: str
) -> ObjectPart | None:
    """Bushes (clustered ellipsoids), rocks (jittered ellipsoids) or logs (six-sided prisms lying down)."""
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
    if kind == "bushes":
        return _bushes(rng, terrain, xy, h, yaw, patch, biome, _clusters(biomes, biome, "bushes.clusters"))
    tmpl = icosphere(1)
    scale = np.column_stack([h[:, None] * rng.uniform(0.6, 1.1, (n, 2)), 0.55 * h])
    jit = rng.uniform(0.85, 1.1, (n, len(tmpl[0])))
    return _part(kind, Surface.ROCK, tmpl, scale, yaw, _ground(terrain, xy, 0.45 * h), terrain, patch, biome, jit)


TUFT_GAP_M = 0.15
"""Tufts start this far beyond the trail's edge: the trail itself stays bare."""


def _verge_sites(rng: np.random.Generator, terrain: Terrain, biomes: list[Biome]) -> np.ndarray:
    """(N,2) xy of grass tufts: Poisson points over the verge cells (between TUFT_GAP_M and the local biome's
    ``verge_m`` beyond the trail's edge) at the blended ``tufts_per_m2``, twice that in tall grass."""
    gap = terrain.trail_dist - terrain.trail_half
    top_verge = max(b.grass.verge_m for b in biomes)
    cell_gap = gap[:-1, :-1]
    rows, cols = np.nonzero((cell_gap > TUFT_GAP_M - terrain.cell_m) & (cell_gap < top_verge + terrain.cell_m))
    top = 2.0 * max(b.grass.tufts_per_m2 for b in biomes)
    per_cell = rng.poisson(top * terrain.cell_m**2, len(rows))
    r, c = np.repeat(rows, per_cell), np.repeat(cols, per_cell)
    x, y = terrain.vertex_xy(r + rng.random(len(r)), c + rng.random(len(c)))
    fields = (terrain.trail_dist, terrain.trail_half, terrain.tall_mask) + tuple(
        np.ascontiguousarray(terrain.biome_w[..., i]) for i in range(len(biomes)))
    dist, half, tall, *w = terrain.sample_many(fields, x, y)
    w = np.stack(w, 1)
    density = w @ np.array([b.grass.tufts_per_m2 for b in biomes]) * np.where(tall > 0.5, 2.0, 1.0)
    verge = w @ np.array([b.grass.verge_m for b in biomes])
    keep = (rng.random(len(x)) * top < density) & (dist - half > TUFT_GAP_M) & (dist - half < verge)
    keep &= terrain.tile_exists(terrain.tile_of(x, y))
    return np.column_stack([x, y])[keep]


def ground_slope_deg(terrain: Terrain, xy: np.ndarray, step_m: float = 0.5) -> np.ndarray:
    """(N,) slope (deg) of the terrain at xy, from central differences of its height over ``step_m``."""
    x, y = xy[:, 0], xy[:, 1]
    gx = terrain.height_at(x + step_m, y) - terrain.height_at(x - step_m, y)
    gy = terrain.height_at(x, y + step_m) - terrain.height_at(x, y - step_m)
    return np.degrees(np.arctan(np.hypot(gx, gy) / (2 * step_m)))


def build_tufts(rng: np.random.Generator, terrain: Terrain, biomes: list[Biome]) -> list[ObjectPart]:
    """3-D grass tufts on the trail's verges, as tall as the grass they grow in (tall grass parts, or grass
    parts in short grass), so LiDAR and the camera see blades standing up where the texture paints them."""
    if max(b.grass.tufts_per_m2 * b.grass.verge_m for b in biomes) == 0:
        return []
    xy = _verge_sites(rng, terrain, biomes)
    n = len(xy)
    if n == 0:
        return []
    w = _weights(terrain, xy, len(biomes))
    tall = terrain.sample(terrain.tall_mask, xy[:, 0], xy[:, 1]) > 0.5
    blade = w @ np.array([[b.grass.short_height_m, b.grass.tall_height_m] for b in biomes])
    h = np.where(tall, blade[:, 1], blade[:, 0]) * rng.uniform(0.6, 1.1, n)
    r = np.maximum(h, 0.1) * rng.uniform(0.2, 0.4, n)
    tmpl = tuft()
    jit = rng.uniform(0.75, 1.2, (n, len(tmpl[0])))
    part = _part("tufts", Surface.TALL_GRASS, tmpl, np.column_stack([r, r, h]), rng.uniform(0, 2 * np.pi, n),
                 _ground(terrain, xy, -0.03), terrain, _patch(rng, n), w.argmax(1), jit)
    part.ground_slope_deg = ground_slope_deg(terrain, xy)
    parts = []
    for cls, sel in ((Surface.TALL_GRASS, tall), (Surface.GRASS, ~tall)):
        if sel.any():
            parts.append(_subset(part, sel, cls))
    return parts


def _subset(part: ObjectPart, sel: np.ndarray, surface: Surface) -> ObjectPart:
    """The instances ``sel`` of a part, as a part of their own surface class."""
    fpi = part.faces_per_instance
    nv = part.vertices.shape[1]
    k = int(sel.sum())
    faces = part.faces[:fpi][None] + (np.arange(k) * nv)[:, None, None]
    slope = None if part.ground_slope_deg is None else part.ground_slope_deg[sel]
    return ObjectPart(part.material, surface, part.vertices[sel], faces.reshape(-1, 3), part.uv[sel],
                      part.height[sel], part.tile[sel], part.biome[sel], slope)


def build_objects(rng: np.random.Generator, terrain: Terrain, biomes: list[Biome]) -> list[ObjectPart]:
    """Every object part in the world, trees first, grass tufts last (drawn from their own stream of ``rng``
    only when a biome asks for them, so a world without tufts is the world it always was)."""
    parts = build_trees(rng, terrain, biomes)
    for kind in ("bushes", "rocks", "logs"):
        part = build_scatter(rng, terrain, biomes, kind)
        if part is not None:
            parts.append(part)
    return parts + build_tufts(rng, terrain, biomes)
