"""What the sensors deliver, one dataclass per stream, in a module of its own (numpy only) so that faults,
recordings and consumers read them without loading the renderer or the ray caster. ``sensor`` names the stream
each belongs to: the key of its faults and of its place in the delivery order."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from sim.sensors import vlp32c

if TYPE_CHECKING:
    from sim.truth import FrameTruth


@dataclass(frozen=True)
class OdometrySample:
    """T_world_base (4x4, the chassis frame: x forward, y left, z up) and world velocity (m/s) at t (s)."""

    sensor: ClassVar[str] = "odometry"
    t: float
    pose_base_in_world: np.ndarray
    velocity_world: np.ndarray

    def __post_init__(self) -> None:
        if self.pose_base_in_world.shape != (4, 4) or not np.all(np.isfinite(self.pose_base_in_world)):
            raise ValueError("pose_base_in_world must be a finite 4x4 transform")


@dataclass(frozen=True)
class LidarScan:
    """One sweep. Points in the sensor frame at their firing instant (N,3) float32 [m], laser id (N,),
    time offset from ``t_start`` (N,) float32 [s], and the sensor pose T_world_lidar at start and end."""

    sensor: ClassVar[str] = "lidar"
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


@dataclass(frozen=True)
class CameraFrame:
    """One image with its time (s), intrinsics K (3x3) and pose T_world_camera (4x4, OpenCV axes)."""

    sensor: ClassVar[str] = "camera"
    t: float
    image: np.ndarray
    K: np.ndarray
    pose_camera_in_world: np.ndarray

    def __post_init__(self) -> None:
        if self.image.ndim != 3 or self.image.shape[2] != 3 or self.image.dtype != np.uint8:
            raise ValueError(f"image must be HxWx3 uint8, got {self.image.shape} {self.image.dtype}")


@dataclass(frozen=True)
class FrameWithTruth:
    """A camera frame as delivered (faults and all), its perfect truth and the frame as rendered (the truth and
    the clean render stay on the simulator's side: neither crosses into ALTER)."""

    sensor: ClassVar[str] = "camera"
    frame: CameraFrame
    truth: FrameTruth | None
    rendered: CameraFrame | None = None
    """The clean render; None: the same as ``frame`` (no fault acted)."""

    @property
    def clean(self) -> CameraFrame:
        return self.frame if self.rendered is None else self.rendered


Measurement = OdometrySample | LidarScan | FrameWithTruth
"""One delivered measurement of any sensor."""
SENSORS = ("odometry", "lidar", "camera")
"""The streams, in the order a drive hands out what falls due in one physics step."""
