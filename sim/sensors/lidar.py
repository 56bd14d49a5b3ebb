"""A simulated VLP-32C: the manual's beam table and firing timing, ray cast with Open3D on the world's
triangles, with the sweep's motion, range noise, quantisation, return dropout and vegetation penetration.

Every point is cast from where the sensor was at its own firing time (poses interpolated over the physics
steps of the sweep) and reported, as the real sensor does, in the sensor frame of that instant. Azimuth is
measured clockwise from the sensor's +x (forward) axis, seen from above, as the head spins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from sim.sensors import vlp32c
from sim.world.classes import Surface
from sim.world.world import World


@dataclass(frozen=True)
class LidarSpec:
    """Sensor settings (metres, seconds, degrees). Defaults are the VLP-32C at 600 rpm."""

    rpm: float = 600.0
    max_range_m: float = vlp32c.MAX_RANGE_M
    min_range_m: float = 0.5
    range_noise_m: float = 0.03
    range_resolution_m: float = vlp32c.RANGE_RESOLUTION_M
    half_range_m: float = 140.0
    """Range at which the return probability of a surface seen head-on halves."""
    grazing_scale: float = 0.08
    """Return probability falls as 1 - exp(-cos(incidence) / grazing_scale)."""
    start_azimuth_deg: float = 180.0
    """Where each sweep starts (behind the vehicle), so the view ahead is never cut."""

    @property
    def sweep_s(self) -> float:
        return 60.0 / self.rpm


@dataclass(frozen=True)
class LidarScan:
    """One sweep. Points in the sensor frame at their firing instant (N,3) float32 [m], laser id (N,),
    time offset from ``t_start`` (N,) float32 [s], and the sensor pose T_world_lidar at start and end."""

    t_start: float
    t_end: float
    points_lidar: np.ndarray
    ring: np.ndarray
    time_offset_s: np.ndarray
    pose_start: np.ndarray
    pose_end: np.ndarray
    truth_surface: np.ndarray
    """(N,) uint8 what each point hit: simulation truth for tests, never given to ALTER."""
    azimuth_index: np.ndarray
    """(N,) firing cycle of each point (0..cycles-1), the column of a range image."""

    def __post_init__(self) -> None:
        n = len(self.points_lidar)
        if self.points_lidar.shape != (n, 3):
            raise ValueError(f"points_lidar must be (N,3), got {self.points_lidar.shape}")
        for name in ("ring", "time_offset_s", "truth_surface", "azimuth_index"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} has {len(getattr(self, name))} entries for {n} points")

    def range_image(self, columns: int = 1800) -> np.ndarray:
        """(32, columns) float32 ranges, rows from the lowest beam up, 0 where no return."""
        img = np.zeros((vlp32c.N_LASERS, columns), np.float32)
        row = np.argsort(vlp32c.rings_by_elevation())[self.ring]
        col = np.minimum(self.azimuth_index * columns // max(int(self.azimuth_index.max(initial=0)) + 1, 1),
                         columns - 1)
        img[row, col] = np.linalg.norm(self.points_lidar, axis=1)
        return img


class Lidar:
    """Casts one sweep at a time given the sensor trajectory over it."""

    def __init__(self, world: World, spec: LidarSpec = LidarSpec(), box: tuple | None = None) -> None:
        self.world, self.spec = world, spec
        self.n_cycles = vlp32c.cycles_per_sweep(spec.rpm)
        cyc = np.arange(self.n_cycles)
        laser = np.arange(vlp32c.N_LASERS)
        self.ring = np.tile(laser, self.n_cycles).astype(np.uint8)
        self.cycle = np.repeat(cyc, vlp32c.N_LASERS)
        self.offset_s = (self.cycle * vlp32c.CYCLE_S + vlp32c.firing_offset_s(self.ring)).astype(np.float64)
        rate = 360.0 * spec.rpm / 60.0
        az = np.radians(spec.start_azimuth_deg + rate * self.offset_s + vlp32c.AZIMUTH_OFFSET_DEG[self.ring])
        el = np.radians(vlp32c.ELEVATION_DEG[self.ring])
        self.dirs_local = np.stack([np.cos(el) * np.cos(az), -np.cos(el) * np.sin(az), np.sin(el)], 1)
        self.box = box
        """Optional (T_lidar_box 4x4, half sizes 3): the vehicle's own body, which the lower beams hit."""

    @property
    def n_rays(self) -> int:
        return len(self.ring)

    def _trajectory(self, times: np.ndarray, poses: np.ndarray, t_start: float) -> tuple[np.ndarray, np.ndarray]:
        """Sensor position (C,3) and rotation (C,3,3) at each firing cycle, interpolated from samples."""
        tc = t_start + np.arange(self.n_cycles) * vlp32c.CYCLE_S
        tc = np.clip(tc, times[0], times[-1])
        pos = np.stack([np.interp(tc, times, poses[:, i, 3]) for i in range(3)], 1)
        if len(times) == 1:
            return pos, np.repeat(poses[:1, :3, :3], self.n_cycles, 0)
        rot = Slerp(times, Rotation.from_matrix(poses[:, :3, :3]))(tc).as_matrix()
        return pos, rot

    def scan(self, times: np.ndarray, poses: np.ndarray, t_start: float, rng: np.random.Generator) -> LidarScan:
        """Cast the sweep that starts at ``t_start`` given sensor poses T_world_lidar (K,4,4) at ``times``."""
        pos, rot = self._trajectory(np.asarray(times, float), np.asarray(poses, float), t_start)
        origins = pos[self.cycle]
        dirs = np.einsum("nij,nj->ni", rot[self.cycle], self.dirs_local)
        t_hit, face = self.world.cast(origins, dirs)
        surface = np.where(face >= 0, self.world.triangles.surface[np.maximum(face, 0)], Surface.SKY)
        rng_true = np.where(face >= 0, t_hit, np.inf).astype(np.float64)
        rng_true, surface = self._self_hits(rng_true, surface)
        r = self._penetrate(rng_true, surface, face, dirs, origins, rng)
        keep = np.isfinite(r) & (r <= self.spec.max_range_m) & (r >= self.spec.min_range_m)
        keep &= rng.random(len(r)) < self._return_probability(r, face, dirs, surface)
        r = r + rng.normal(0.0, self.spec.range_noise_m, len(r))
        r = np.round(r / self.spec.range_resolution_m) * self.spec.range_resolution_m
        pts = (self.dirs_local[keep] * r[keep, None]).astype(np.float32)
        return LidarScan(t_start, t_start + self.spec.sweep_s, pts, self.ring[keep],
                         self.offset_s[keep].astype(np.float32), _pose(pos[0], rot[0]), _pose(pos[-1], rot[-1]),
                         surface[keep].astype(np.uint8), self.cycle[keep].astype(np.int32))

    def _self_hits(self, r: np.ndarray, surface: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rays that meet the vehicle's own body box (fixed in the sensor frame) stop there."""
        if self.box is None:
            return r, surface
        T, half = self.box
        t_box = ray_box_distance(np.linalg.inv(T), half, self.dirs_local)
        closer = t_box < r
        return np.where(closer, t_box, r), np.where(closer, Surface.VEHICLE, surface)

    def _penetrate(self, r, surface, face, dirs, origins, rng) -> np.ndarray:
        """Returns from grass come from a random height within the blades, so they land short of the ground."""
        grass = (surface == Surface.GRASS) | (surface == Surface.TALL_GRASS)
        if not grass.any():
            return r
        hit = origins[grass] + dirs[grass] * r[grass, None]
        blade = _blade_height(self.world, hit, surface[grass])
        normal = self.world.triangles.normals[face[grass]]
        sin_graze = np.maximum(np.abs(np.einsum("ij,ij->i", dirs[grass], normal)), 0.05)
        out = r.copy()
        out[grass] = r[grass] - rng.random(grass.sum()) * blade / sin_graze
        return out

    def _return_probability(self, r, face, dirs, surface) -> np.ndarray:
        """Falls with range (half at ``half_range_m``) and with grazing incidence; vegetation scatters."""
        normal = self.world.triangles.normals[np.maximum(face, 0)]
        cos_inc = np.abs(np.einsum("ij,ij->i", dirs, normal))
        veg = np.isin(surface, (Surface.GRASS, Surface.TALL_GRASS, Surface.BUSH, Surface.TREE))
        cos_inc = np.where(veg | (surface == Surface.VEHICLE), np.maximum(cos_inc, 0.5), cos_inc)
        p_range = 1.0 / (1.0 + (np.nan_to_num(r, posinf=1e6) / self.spec.half_range_m) ** 4)
        return p_range * (1.0 - np.exp(-cos_inc / self.spec.grazing_scale))


def _blade_height(world: World, xyz: np.ndarray, surface: np.ndarray) -> np.ndarray:
    """Blend of the biomes' short / tall grass heights (metres) at the hit points."""
    t = world.terrain
    h = np.zeros(len(xyz))
    for i, b in enumerate(world.biomes):
        w = t.sample(t.biome_w[..., i], xyz[:, 0], xyz[:, 1])
        h += w * np.where(surface == Surface.TALL_GRASS, b.grass.tall_height_m, b.grass.short_height_m)
    return h


def ray_box_distance(T_box_from_frame: np.ndarray, half: np.ndarray, dirs: np.ndarray,
                     origin: np.ndarray | None = None) -> np.ndarray:
    """Slab test: distance along unit rays from ``origin`` (default the frame origin) to an oriented box
    (inf where missed)."""
    o = T_box_from_frame[:3, 3] if origin is None else T_box_from_frame[:3, :3] @ origin + T_box_from_frame[:3, 3]
    d = dirs @ T_box_from_frame[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    return np.where((far >= np.maximum(near, 0)) & (far > 0), np.maximum(near, 0), np.inf)


def _pose(p: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T
