"""ALTER's input contract: what a real vehicle log provides, and nothing more.

Every message is a frozen dataclass whose fields carry their frame and unit; shapes and finiteness are
checked at construction, so a malformed log fails where it is read, with the field named.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np


def _check_pose(name: str, T: np.ndarray) -> None:
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{name} must be a finite 4x4 transform, got shape {T.shape}")
    if not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError(f"{name}: last row must be [0, 0, 0, 1]")


@dataclass(frozen=True)
class PoseStamped:
    """T_world_base (4x4, x forward, y left, z up, metres) at time t (s): one odometry sample."""

    t: float
    pose_base_in_world: np.ndarray

    def __post_init__(self) -> None:
        if not np.isfinite(self.t):
            raise ValueError("PoseStamped.t must be finite")
        _check_pose("pose_base_in_world", self.pose_base_in_world)


@dataclass(frozen=True)
class LidarSweep:
    """One LiDAR revolution: points (N,3) float32 in the sensor frame at each point's firing time (m), with
    per-point time offsets (N,) from ``t_start`` (s). The sensor sits at ``T_base_lidar`` on the vehicle."""

    t_start: float
    t_end: float
    points_lidar: np.ndarray
    time_offset_s: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.points_lidar)
        if self.points_lidar.ndim != 2 or self.points_lidar.shape[1] != 3:
            raise ValueError(f"LidarSweep.points_lidar must be (N,3), got {self.points_lidar.shape}")
        if self.time_offset_s.shape != (n,):
            raise ValueError(f"LidarSweep.time_offset_s must be ({n},), got {self.time_offset_s.shape}")
        if not (np.isfinite(self.t_start) and np.isfinite(self.t_end)) or self.t_end < self.t_start:
            raise ValueError(f"LidarSweep times must be finite with t_end >= t_start ({self.t_start}, {self.t_end})")


@dataclass(frozen=True)
class CameraImage:
    """An RGB image (H,W,3) uint8 taken at t (s), with intrinsics K (3x3, pixel (u,v) centred at u+0.5, v+0.5)
    and pose T_world_camera (4x4, OpenCV axes: x right, y down, z forward)."""

    t: float
    image: np.ndarray
    K: np.ndarray
    pose_camera_in_world: np.ndarray

    def __post_init__(self) -> None:
        if self.image.ndim != 3 or self.image.shape[2] != 3 or self.image.dtype != np.uint8:
            raise ValueError(f"CameraImage.image must be HxWx3 uint8, got {self.image.shape} {self.image.dtype}")
        if self.K.shape != (3, 3) or not np.all(np.isfinite(self.K)):
            raise ValueError("CameraImage.K must be a finite 3x3 matrix")
        if not np.isfinite(self.t):
            raise ValueError("CameraImage.t must be finite")
        _check_pose("pose_camera_in_world", self.pose_camera_in_world)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.image.shape[1], self.image.shape[0]


LIDAR = "lidar"
"""The source of a prediction served by the LiDAR-only view (a fallback, or the LiDAR-only method)."""


@dataclass(frozen=True)
class Prediction:
    """A per-pixel cost (rows, W) float32 in [0, 10] of an image's top part (NaN: no prediction) and where
    it came from: ``"head N"``, ``"lidar"`` or another method's name."""

    t: float
    cost: np.ndarray
    source: str

    @property
    def head_id(self) -> int | None:
        return int(self.source.split()[1]) if self.source.startswith("head ") else None


Message = PoseStamped | LidarSweep | CameraImage
"""One sensor message of a log or a live stream."""


class FrameSink(Protocol):
    """What takes messages in time order: the labeler, the pipeline."""

    def add_pose(self, pose: PoseStamped) -> Any: ...

    def add_sweep(self, sweep: LidarSweep) -> Any: ...

    def add_image(self, image: CameraImage) -> Any: ...


def feed(sink: FrameSink, message: Message) -> Any:
    """Hand one message to the sink's ``add_pose``, ``add_sweep`` or ``add_image`` and return what it returns:
    the one place ALTER tells its input messages apart."""
    handlers = {PoseStamped: sink.add_pose, LidarSweep: sink.add_sweep, CameraImage: sink.add_image}
    handler = handlers.get(type(message))
    if handler is None:
        raise TypeError(f"not a sensor message: {type(message).__name__}")
    return handler(message)
