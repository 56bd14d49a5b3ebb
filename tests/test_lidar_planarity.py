"""The paper's premise in our world: near the vehicle, LiDAR sees the trail as planar and grass as rough."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from sim.drive import Drive, DriveSpec
from sim.sensors.measurements import LidarScan
from sim.world.classes import Surface
from tests.voxel_stats import voxel_planarity


def deskew(scan: LidarScan) -> np.ndarray:
    """World-frame points, each moved by the sensor pose at its own firing time."""
    frac = scan.time_offset_s / (scan.t_end - scan.t_start)
    rot = Slerp([0, 1], Rotation.from_matrix([scan.pose_start[:3, :3], scan.pose_end[:3, :3]]))(frac)
    pos = scan.pose_start[:3, 3] + frac[:, None] * (scan.pose_end[:3, 3] - scan.pose_start[:3, 3])
    return rot.apply(scan.points_lidar.astype(float)) + pos


def test_trail_cells_are_more_planar_than_grass_within_20_m(small_world):
    drive = Drive(small_world, DriveSpec(camera=None, truth=False, seed=2))
    pts, lab = [], []
    for m in drive.run(3.0):
        if isinstance(m, LidarScan):
            p = deskew(m)
            near = np.linalg.norm(m.points_lidar[:, :2], axis=1) < 20.0
            pts.append(p[near])
            lab.append(m.truth_surface[near])
    drive.close()
    planarity, label = voxel_planarity(np.concatenate(pts), np.concatenate(lab), min_points=10)
    trail = planarity[label == Surface.TRAIL]
    grass = planarity[np.isin(label, (Surface.GRASS, Surface.TALL_GRASS))]
    assert len(trail) > 30 and len(grass) > 30
    # measured on this world: about 0.74 for the trail against 0.64 for grass (0.25 m voxels)
    assert np.median(trail) > np.median(grass) + 0.05, (np.median(trail), np.median(grass))
    assert np.mean(trail > 1.0) > np.mean(grass > 1.0)
