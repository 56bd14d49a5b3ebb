"""A simulated VLP-32C: the manual's beam table and firing timing, ray cast with Open3D on the world's
triangles, with the sweep's motion, range noise, quantisation, return dropout and vegetation penetration.

Every point is cast from where the sensor was at its own firing time (poses interpolated over the physics
steps of the sweep) and reported, as the real sensor does, in the sensor frame of that instant. Azimuth is
measured clockwise from the sensor's +x (forward) axis, seen from above, as the head spins.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.geometry import ray_box_distance
from sim.sensors import vlp32c
from sim.sensors.measurements import LidarScan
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


class Lidar:
    """Casts one sweep at a time given the sensor trajectory over it."""

    def __init__(self, world: World, spec: LidarSpec = LidarSpec(), box: tuple | None = None) -> None:
        self.world, self.spec = world, spec
        self.n_cycles = vlp32c.cycles_per_sweep(spec.rpm)
        laser = np.arange(vlp32c.N_LASERS)
        self.ring = np.tile(laser, self.n_cycles).astype(np.uint8)
        self.cycle = np.repeat(np.arange(self.n_cycles), vlp32c.N_LASERS)
        self.offset_s = self.cycle * vlp32c.CYCLE_S + vlp32c.firing_offset_s(self.ring)
        self._offset_f32, self._cycle_i32 = self.offset_s.astype(np.float32), self.cycle.astype(np.int32)
        rate = 360.0 * spec.rpm / 60.0
        az = np.radians(spec.start_azimuth_deg + rate * self.offset_s + vlp32c.AZIMUTH_OFFSET_DEG[self.ring])
        el = np.radians(vlp32c.ELEVATION_DEG[self.ring])
        self.dirs_local = np.stack([np.cos(el) * np.cos(az), -np.cos(el) * np.sin(az), np.sin(el)], 1)
        self._dirs_by_cycle = self.dirs_local.reshape(self.n_cycles, vlp32c.N_LASERS, 3).astype(np.float32)
        # The body box is fixed in the sensor frame, so each beam's distance to it is a constant.
        self.box_range = (np.full(self.n_rays, np.inf) if box is None
                          else ray_box_distance(np.linalg.inv(box[0]), box[1], self.dirs_local))

    @property
    def n_rays(self) -> int:
        return len(self.ring)

    def _trajectory(self, times: np.ndarray, poses: np.ndarray, t_start: float) -> tuple[np.ndarray, np.ndarray]:
        """Sensor position (C,3) and rotation (C,3,3) at each firing cycle, interpolated between samples.

        Rotations are blended linearly between neighbouring physics steps (5 ms, well under a degree
        apart), where the error of not re-orthonormalising is below 1e-5.
        """
        tc = np.clip(t_start + np.arange(self.n_cycles) * vlp32c.CYCLE_S, times[0], times[-1])
        if len(times) == 1:
            return np.repeat(poses[:1, :3, 3], self.n_cycles, 0), np.repeat(poses[:1, :3, :3], self.n_cycles, 0)
        k = np.clip(np.searchsorted(times, tc, side="right") - 1, 0, len(times) - 2)
        a = ((tc - times[k]) / (times[k + 1] - times[k]))[:, None]
        pos = poses[k, :3, 3] * (1 - a) + poses[k + 1, :3, 3] * a
        rot = poses[k, :3, :3] * (1 - a[:, :, None]) + poses[k + 1, :3, :3] * a[:, :, None]
        return pos, rot

    def scan(self, times: np.ndarray, poses: np.ndarray, t_start: float, rng: np.random.Generator) -> LidarScan:
        """Cast the sweep that starts at ``t_start`` given sensor poses T_world_lidar (K,4,4) at ``times``."""
        pos, rot = self._trajectory(np.asarray(times, float), np.asarray(poses, float), t_start)
        dirs = np.matmul(self._dirs_by_cycle, rot.transpose(0, 2, 1).astype(np.float32)).reshape(-1, 3)
        origins = np.repeat(pos.astype(np.float32), vlp32c.N_LASERS, 0)
        t_hit, face, normal = self.world.cast(origins, dirs, normals=True)
        r = np.minimum(np.where(face >= 0, t_hit, np.inf), self.box_range)
        idx = np.nonzero(np.isfinite(r) & (r <= self.spec.max_range_m + 1.0))[0]
        r, face = r[idx].astype(np.float64), face[idx]
        cos_inc = np.abs(np.einsum("ij,ij->i", dirs, normal))[idx]
        origins, dirs = np.take(origins, idx, axis=0), np.take(dirs, idx, axis=0)  # take: 4x fancy indexing's speed
        own = self.box_range[idx] <= r
        surface = np.where(own, Surface.VEHICLE, self.world.hit_surface(face, origins, dirs, r)).astype(np.uint8)
        r = self._penetrate(r, surface, face, cos_inc, origins, dirs, rng)
        keep = (r <= self.spec.max_range_m) & (r >= self.spec.min_range_m)
        keep &= rng.random(len(r)) < self._return_probability(r, cos_inc, surface)
        idx, r, surface = idx[keep], r[keep], surface[keep]
        r = r + rng.normal(0.0, self.spec.range_noise_m, len(r))
        r = np.round(r / self.spec.range_resolution_m) * self.spec.range_resolution_m
        pts = (np.take(self.dirs_local, idx, axis=0) * r[:, None]).astype(np.float32)
        return LidarScan(t_start, t_start + self.spec.sweep_s, pts, self.ring[idx], self._offset_f32[idx],
                         _pose(pos[0], rot[0]), _pose(pos[-1], rot[-1]), surface, self._cycle_i32[idx])

    def _penetrate(self, r, surface, face, cos_inc, origins, dirs, rng) -> np.ndarray:
        """Returns from grass come from a random height within the blades, so they land short of the ground
        by that height over the sine of the grazing angle. The return must lie above grass: where the
        shortened ray would end over the trail (it entered the canopy through its edge), the depth is halved
        until it does not."""
        grass = np.nonzero((surface == Surface.GRASS) | (surface == Surface.TALL_GRASS))[0]
        if len(grass) == 0:
            return r
        tri = self.world.triangles
        tall = surface[grass] == Surface.TALL_GRASS
        blade = np.where(tall, tri.blade_tall[face[grass]], tri.blade_short[face[grass]])
        depth = rng.random(len(grass)) * blade / np.maximum(cos_inc[grass], 0.05)
        todo = np.nonzero(depth > tri.edge_m[face[grass]] - 1.0)[0]  # only returns that may reach the trail
        for _ in range(4):
            g = grass[todo]
            p = origins[g] + dirs[g] * (r[g] - depth[todo])[:, None].astype(np.float32)
            over_trail = self.world.terrain.ground_surface(p[:, 0], p[:, 1]) == Surface.TRAIL
            todo = todo[over_trail]
            if len(todo) == 0:
                break
            depth[todo] *= 0.5
        depth[todo] = 0.0
        out = r.copy()
        out[grass] -= depth
        return out

    def _return_probability(self, r, cos_inc, surface) -> np.ndarray:
        """Falls with range (half at ``half_range_m``) and with grazing incidence; vegetation scatters."""
        diffuse = ((surface >= Surface.GRASS) & (surface <= Surface.TREE)) | (surface == Surface.VEHICLE)
        cos_inc = np.where(diffuse, np.maximum(cos_inc, 0.5), cos_inc)
        p_range = 1.0 / (1.0 + (r / self.spec.half_range_m) ** 4)
        return p_range * (1.0 - np.exp(-cos_inc / self.spec.grazing_scale))


def _pose(p: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T
