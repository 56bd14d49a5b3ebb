"""The bridge from the simulator's measurements to ALTER's input frames: only what a real vehicle's log
would hold crosses it (no truth)."""

from __future__ import annotations

import numpy as np

from alter.frames import CameraImage, LidarSweep, PoseStamped
from sim.sensors.camera import CameraFrame
from sim.sensors.lidar import LidarScan
from sim.sensors.odometry import OdometrySample
from sim.simulator import Simulator


def to_pose(m: OdometrySample) -> PoseStamped:
    return PoseStamped(m.t, m.pose_base_in_world)


def to_sweep(m: LidarScan) -> LidarSweep:
    return LidarSweep(m.t_start, m.t_end, m.points_lidar, m.time_offset_s)


def to_image(m: CameraFrame) -> CameraImage:
    return CameraImage(m.t, m.image, m.K, m.pose_camera_in_world)


def lidar_extrinsic(sim: Simulator) -> np.ndarray:
    """T_base_lidar: where the LiDAR sits on the vehicle (a calibration a real log ships with)."""
    return sim.lidar_mount()
