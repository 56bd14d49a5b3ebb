"""Registering a LiDAR sweep into the world: drop near and ego points, then move every point by the
vehicle's pose at its own firing time (de-skewing), interpolated from odometry."""

from __future__ import annotations

import numpy as np

from alter.config import MapConfig
from alter.frames import LidarSweep
from alter.poses import PoseBuffer

TIME_BINS = 256
"""Poses are interpolated at this many instants per sweep (0.4 ms apart at 10 Hz, 6 mm at 15 m/s)."""


def ego_mask(points_base: np.ndarray, config: MapConfig) -> np.ndarray:
    """True for points inside the vehicle's own box (base frame, centred 0.6 m below the box centre)."""
    lx, ly, lz = (d / 2 for d in config.ego_box_m)
    p = points_base
    return (np.abs(p[:, 0]) < lx) & (np.abs(p[:, 1]) < ly) & (np.abs(p[:, 2] - (lz - 0.6)) < lz)


def register(sweep: LidarSweep, poses: PoseBuffer, T_base_lidar: np.ndarray, config: MapConfig) -> np.ndarray:
    """World points (M,3) float64 of a sweep, de-skewed by per-point odometry poses."""
    p = sweep.points_lidar.astype(np.float64)
    keep = np.linalg.norm(p, axis=1) >= config.min_range_m
    p_base = p @ T_base_lidar[:3, :3].T + T_base_lidar[:3, 3]
    keep &= ~ego_mask(p_base, config)
    p_base, offs = p_base[keep], sweep.time_offset_s[keep].astype(np.float64)
    if len(p_base) == 0:
        return np.zeros((0, 3))
    span = max(sweep.t_end - sweep.t_start, 1e-9)
    bins = np.clip((offs / span * TIME_BINS).astype(np.int64), 0, TIME_BINS - 1)  # a late or early stamp: the end bins
    t_bins = sweep.t_start + (np.arange(TIME_BINS) + 0.5) / TIME_BINS * span
    pos, rot = poses.interpolate(t_bins)
    return np.einsum("nij,nj->ni", rot[bins], p_base) + pos[bins]
