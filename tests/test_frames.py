"""ALTER's input contract rejects malformed frames with messages that name the field."""

from __future__ import annotations

import numpy as np
import pytest

from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.poses import PoseBuffer


def test_bad_images_and_poses_are_rejected():
    K = np.eye(3)
    with pytest.raises(ValueError, match="HxWx3 uint8"):
        CameraImage(0.0, np.zeros((4, 4), np.uint8), K, np.eye(4))
    with pytest.raises(ValueError, match="HxWx3 uint8"):
        CameraImage(0.0, np.zeros((4, 4, 3), np.float32), K, np.eye(4))
    bad = np.eye(4)
    bad[0, 3] = np.nan
    with pytest.raises(ValueError, match="pose_camera_in_world"):
        CameraImage(0.0, np.zeros((4, 4, 3), np.uint8), K, bad)
    with pytest.raises(ValueError, match="pose_base_in_world"):
        PoseStamped(0.0, np.eye(3))


def test_bad_sweeps_are_rejected():
    with pytest.raises(ValueError, match="points_lidar"):
        LidarSweep(0.0, 0.1, np.zeros((5, 2), np.float32), np.zeros(5, np.float32))
    with pytest.raises(ValueError, match="time_offset_s"):
        LidarSweep(0.0, 0.1, np.zeros((5, 3), np.float32), np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="t_end >= t_start"):
        LidarSweep(0.2, 0.1, np.zeros((5, 3), np.float32), np.zeros(5, np.float32))


def test_time_going_backwards_is_rejected():
    buf = PoseBuffer()
    buf.add(PoseStamped(1.0, np.eye(4)))
    with pytest.raises(ValueError, match="backwards"):
        buf.add(PoseStamped(0.5, np.eye(4)))
