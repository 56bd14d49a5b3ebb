"""The world: trail, terrain, objects and the one triangle soup that rendering, LiDAR and truth share.

Every triangle carries its semantic surface class, its object's height above ground (0 for terrain) and its
slope (degrees). The same triangles go to MuJoCo (terrain as heightfield tiles, objects as merged meshes)
and to an Open3D ``RaycastingScene`` (LiDAR and truth). A world is a pure function of its spec and seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import open3d as o3d

from sim.world.biome import Biome, SkySpec, load_biome
from sim.world.classes import Surface
from sim.world.lighting import sequence_sky
from sim.world.objects import ObjectPart, build_objects
from sim.world.route import RouteSpec, Trail
from sim.world.season import sequence_biome
from sim.world.terrain import Terrain, TerrainSpec, build_terrain
from sim.world.world_size import check_world_size, world_seeds


@dataclass(frozen=True)
class WorldSpec:
    """What the world is built from: a route, the terrain grid, texture resolution and a seed."""

    route: RouteSpec = field(default_factory=RouteSpec)
    terrain: TerrainSpec = field(default_factory=TerrainSpec)
    texture_px: int = 256
    """Texture size (pixels per side) of one terrain tile."""
    seed: int = 0


@dataclass
class Triangles:
    """A triangle soup with per-triangle attributes (all arrays index by triangle)."""

    vertices: np.ndarray
    """(V, 3) float32 world metres."""
    faces: np.ndarray
    """(F, 3) uint32."""
    surface: np.ndarray
    """(F,) uint8 ``Surface``."""
    object_height: np.ndarray
    """(F,) float32 metres; 0 for terrain."""
    slope_deg: np.ndarray
    """(F,) float32 angle of the face normal from vertical."""
    normals: np.ndarray
    """(F, 3) float32 unit normals."""
    blade_short: np.ndarray
    """(F,) float32 biome-blended short-grass blade height of each terrain face (metres; 0 for objects)."""
    blade_tall: np.ndarray
    """(F,) float32 the same for tall grass."""
    n_terrain: int
    """Faces [0, n_terrain) are terrain; the rest are objects."""
    mixed: np.ndarray
    """(F,) bool: terrain faces whose cell straddles a trail or tall-grass edge."""
    edge_m: np.ndarray
    """(F,) float32 distance (m) of a terrain face's centroid beyond the trail's edge (inf for objects)."""


def _terrain_triangles(terrain: Terrain) -> tuple[np.ndarray, ...]:
    """Vertices, faces, per-face classes and per-face "mixed" flags of every built tile, two triangles per
    grid cell. A face is mixed when its cell's corners disagree on trail / grass / tall grass, so the class
    of a point on it has to be read from the continuous fields (``Terrain.ground_surface``)."""
    ny, nx = terrain.shape
    rows, cols = np.mgrid[0:ny, 0:nx]
    x, y = terrain.vertex_xy(rows, cols)
    verts = np.stack([x, y, terrain.height], -1).reshape(-1, 3).astype(np.float32)
    keep = np.zeros((ny - 1, nx - 1), bool)
    k = terrain.tile_cells
    for r, c in terrain.tiles:
        keep[r * k:(r + 1) * k, c * k:(c + 1) * k] = True
    cr, cc = np.nonzero(keep)
    v00 = cr * nx + cc
    v01, v10, v11 = v00 + 1, v00 + nx, v00 + nx + 1
    faces = np.concatenate([np.stack([v00, v01, v11], 1), np.stack([v00, v11, v10], 1)]).astype(np.uint32)
    # a face is trail when its centroid lies within the trail's half-width (finer than whole cells)
    dist, half = terrain.trail_dist.ravel(), terrain.trail_half.ravel()
    centroid_d = dist[faces].mean(1)
    cls = np.tile(terrain.cell_class[cr, cc], 2)
    cls[cls == Surface.TRAIL] = Surface.GRASS
    cls[centroid_d < half[faces].mean(1)] = Surface.TRAIL
    corners = np.stack([v00, v01, v10, v11], 1)
    on_trail = (dist - half)[corners] < 0
    tall = terrain.tall_mask.ravel()[corners] > 0.5
    mixed = (on_trail.any(1) & ~on_trail.all(1)) | (tall.any(1) & ~tall.all(1))
    edge = (dist - half)[faces].mean(1).astype(np.float32)
    return verts, faces, cls, np.tile(mixed, 2), edge


def _face_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (verts[faces[:, i]].astype(np.float64) for i in range(3))
    n = np.cross(b - a, c - a)
    return (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)).astype(np.float32)


def _blade_heights(terrain: Terrain, biomes: list[Biome], faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per terrain face: the biome-blended short and tall grass blade heights (m)."""
    w = terrain.biome_w.reshape(-1, len(biomes))[faces[:, 0]]
    short = w @ np.array([b.grass.short_height_m for b in biomes], np.float32)
    tall = w @ np.array([b.grass.tall_height_m for b in biomes], np.float32)
    return short.astype(np.float32), tall.astype(np.float32)


def assemble_triangles(terrain: Terrain, parts: list[ObjectPart], biomes: list[Biome]) -> Triangles:
    """Terrain triangles first, then every object part's, with their attributes."""
    verts, faces, cls, mixed, edge = _terrain_triangles(terrain)
    short, tall = _blade_heights(terrain, biomes, faces)
    n_terrain = len(faces)
    heights = [np.zeros(len(faces), np.float32)]
    all_v, all_f, all_c = [verts], [faces], [cls]
    offset = len(verts)
    for p in parts:
        v = p.vertices.reshape(-1, 3).astype(np.float32)
        all_v.append(v)
        all_f.append((p.faces + offset).astype(np.uint32))
        all_c.append(np.full(len(p.faces), p.surface, np.uint8))
        heights.append(np.repeat(p.height.astype(np.float32), p.faces_per_instance))
        offset += len(v)
    verts, faces = np.concatenate(all_v), np.concatenate(all_f)
    normals = _face_normals(verts, faces)
    slope = np.degrees(np.arccos(np.clip(np.abs(normals[:, 2]), 0, 1))).astype(np.float32)
    start = n_terrain
    for p in parts:  # ground cover standing up (tufts) is judged by the ground's slope under it
        if p.ground_slope_deg is not None:
            slope[start:start + len(p.faces)] = np.repeat(p.ground_slope_deg, p.faces_per_instance)
        start += len(p.faces)
    pad = np.zeros(len(faces) - n_terrain, np.float32)
    return Triangles(verts, faces, np.concatenate(all_c), np.concatenate(heights), slope, normals,
                     np.concatenate([short, pad]), np.concatenate([tall, pad]), n_terrain,
                     np.concatenate([mixed, np.zeros(len(pad), bool)]),
                     np.concatenate([edge, np.full(len(pad), np.inf, np.float32)]))


class World:
    """A built world; ``raycaster`` is the Open3D scene over all its triangles."""

    def __init__(self, spec: WorldSpec) -> None:
        self.spec = spec
        seeds = world_seeds(spec.seed)
        by_name = {seg.biome: load_biome(seg.biome) for seg in spec.route.segments}
        # before any building (a camera's renderer has its own limit: checked where a scene is drawn)
        self.trail: Trail
        self.trail, grid = check_world_size(spec.route, spec.terrain, spec.seed, by_name, rendered=False)
        sequence = {}
        for seg in spec.route.segments:  # a biome wears the season of the first sequence the route drives of it
            sequence.setdefault(seg.biome, seg.sequence)
        self.biomes: list[Biome] = [sequence_biome(by_name[n], sequence[n]) for n in self.trail.biome_names]
        self.terrain: Terrain = build_terrain(self.trail, self.biomes, np.random.default_rng(seeds[1]),
                                              spec.terrain, grid)
        self.parts: list[ObjectPart] = build_objects(np.random.default_rng(seeds[2]), self.terrain, self.biomes)
        self.texture_seed = seeds[3]
        self.triangles = assemble_triangles(self.terrain, self.parts, self.biomes)

    @cached_property
    def raycaster(self) -> o3d.t.geometry.RaycastingScene:
        """Open3D ray-casting scene (Embree BVH) over every world triangle; built on first use."""
        scene = o3d.t.geometry.RaycastingScene(nthreads=2)
        scene.add_triangles(o3d.core.Tensor(self.triangles.vertices),
                            o3d.core.Tensor(self.triangles.faces))
        return scene

    def cast(self, origins: np.ndarray, directions: np.ndarray, normals: bool = False) -> tuple[np.ndarray, ...]:
        """Cast rays (N,3)+(N,3) world; returns t_hit (N,) in units of |direction| (inf: none), face id
        (N,) int64 (-1: none) and, when asked, the hit faces' unit normals (N,3)."""
        rays = np.concatenate([origins, directions], 1, dtype=np.float32)
        out = self.raycaster.cast_rays(o3d.core.Tensor(rays), nthreads=2)
        t = out["t_hit"].numpy()
        pid = out["primitive_ids"].numpy().astype(np.int64)
        pid[pid == o3d.t.geometry.RaycastingScene.INVALID_ID] = -1
        if normals:
            return t, pid, out["primitive_normals"].numpy()
        return t, pid

    def hit_surface(self, face: np.ndarray, origins: np.ndarray, dirs: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Surface class of ray hits (face ids >= 0 of rays origins + t * dirs): by the face, except on faces
        that straddle an edge, where ``Terrain.ground_surface`` decides at the hit point."""
        surface = self.triangles.surface[face]
        edge = np.nonzero(self.triangles.mixed[face])[0]
        o = origins if origins.ndim == 1 else origins[edge]
        p = o + dirs[edge] * t[edge, None]
        surface[edge] = self.terrain.ground_surface(p[:, 0], p[:, 1])
        return surface

    @cached_property
    def start_sky(self) -> SkySpec:
        """The light a drive starts under: the first segment's (biome, sequence) sky (``sequence_sky``)."""
        return sequence_sky(self.biomes[0], self.spec.route.segments[0].sequence)

    def start_pose(self) -> tuple[np.ndarray, float]:
        """Trail point and heading (rad) at route metre 0, where the drive begins."""
        i = int(self.trail.index_at(0.0))
        x, y = self.trail.xy[i]
        return np.array([x, y, float(self.terrain.height_at(x, y))]), float(self.trail.heading[i])

    @property
    def surface_names(self) -> list[str]:
        return [s.name.lower() for s in Surface]
