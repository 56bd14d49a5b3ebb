"""The bridge from the simulator's measurements to ALTER's input frames: only what a real vehicle's log
would hold crosses it (no truth, no clean render). ``to_frame`` is the one place a measurement's kind is
told apart on the way in."""

from __future__ import annotations

from functools import singledispatch

import numpy as np

from alter.frames import CameraImage, LidarSweep, PoseStamped
from sim.sensors.measurements import CameraFrame, FrameWithTruth, LidarScan, OdometrySample
from sim.simulator import Simulator


@singledispatch
def to_frame(m: object) -> PoseStamped | LidarSweep | CameraImage:
    """ALTER's frame for a delivered measurement (a camera frame as faults left it)."""
    raise TypeError(f"not a sim measurement: {type(m).__name__}")


@to_frame.register
def to_pose(m: OdometrySample) -> PoseStamped:
    return PoseStamped(m.t, m.pose_base_in_world)


@to_frame.register
def to_sweep(m: LidarScan) -> LidarSweep:
    return LidarSweep(m.t_start, m.t_end, m.points_lidar, m.time_offset_s)


@to_frame.register
def to_image(m: CameraFrame) -> CameraImage:
    return CameraImage(m.t, m.image, m.K, m.pose_camera_in_world)


@to_frame.register
def _delivered_image(m: FrameWithTruth) -> CameraImage:
    return to_image(m.frame)


def lidar_extrinsic(sim: Simulator) -> np.ndarray:
    """T_base_lidar: where the LiDAR sits on the vehicle (a calibration a real log ships with)."""
    return sim.lidar_mount()
