"""LiDAR faults on delivered sweeps: full dropout (empty sweeps), dead rings, extra range noise, a lower
return rate (dust), and a delayed stream (sweeps arrive late, stamped with their true times)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from sim.faults.fault import Fault, fault_type
from sim.sensors.measurements import LidarScan


def _subset(scan: LidarScan, keep: np.ndarray) -> LidarScan:
    return dataclasses.replace(scan, points_lidar=scan.points_lidar[keep], ring=scan.ring[keep],
                               time_offset_s=scan.time_offset_s[keep], truth_surface=scan.truth_surface[keep],
                               azimuth_index=scan.azimuth_index[keep])


@dataclass
class LidarFault(Fault):
    """Base: a window (judged at the sweep's end time) and a severity in [0, 1]."""

    sensor = "lidar"

    def stamp(self, scan: LidarScan) -> float:
        return scan.t_end

    def transform(self, scan: LidarScan, rng: np.random.Generator) -> LidarScan:
        return self.corrupt(scan, rng)

    def corrupt(self, scan: LidarScan, rng: np.random.Generator) -> LidarScan:
        raise NotImplementedError


@fault_type("lidar_dropout")
class LidarDropout(LidarFault):
    """Sweeps keep coming but hold no points; below severity 1 each sweep of the window is empty with that
    probability (at 1 every one is, and nothing is drawn)."""

    def corrupt(self, scan, rng):
        if self.severity < 1 and rng.random() >= self.severity:
            return scan
        return _subset(scan, np.zeros(len(scan.ring), bool))


@fault_type("dead_rings")
@dataclass
class DeadRings(LidarFault):
    """A share (``severity``) of the 32 lasers return nothing; which ones is drawn once."""

    _dead: np.ndarray | None = field(default=None, repr=False)

    def corrupt(self, scan, rng):
        if self._dead is None:
            n = max(int(round(32 * self.severity)), 1)
            self._dead = np.sort(rng.choice(32, n, replace=False))
        return _subset(scan, ~np.isin(scan.ring, self._dead))


@fault_type("range_noise")
class RangeNoise(LidarFault):
    """Extra range noise along each ray, standard deviation up to 0.5 m."""

    def corrupt(self, scan, rng):
        p = scan.points_lidar.astype(np.float64)
        r = np.linalg.norm(p, axis=1, keepdims=True)
        scale = 1 + rng.normal(0, 0.5 * self.severity, r.shape) / np.maximum(r, 1e-6)
        return dataclasses.replace(scan, points_lidar=(p * scale).astype(np.float32))


@fault_type("dust")
class Dust(LidarFault):
    """A lower return rate: each point survives with probability 1 - 0.9 severity."""

    def corrupt(self, scan, rng):
        return _subset(scan, rng.random(len(scan.ring)) >= 0.9 * self.severity)


@fault_type("scan_delay")
@dataclass
class ScanDelay(LidarFault):
    """Sweeps ending in the window arrive ``delay_s`` late (``severity`` scales 0-2 s if unset), stamped with
    their true times; the stream stays in order (the delivery holds later sweeps behind a late one)."""

    delay_s: float | None = None

    def lateness(self, scan: LidarScan) -> float:
        if not self.window.active(scan.t_end):
            return 0.0
        return self.delay_s if self.delay_s is not None else 2.0 * self.severity

    def corrupt(self, scan, rng):
        return scan

