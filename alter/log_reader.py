"""Reading a sensor log from disk (format ``alter-sensor-log`` v1, ``docs/log-format.md``): the metadata and
stream indices are checked in full when a ``SensorLog`` is opened, each sweep and image when it is read, and a
broken log is refused with a one-line ``LogError`` naming the file (``alter.log_checks``). Any vehicle's data
converted to that layout reads the same way; nothing here knows a simulator wrote it. Imports numpy, OpenCV
and ``alter.frames`` only (no torch), so a command that refuses a bad log does so at once."""

from __future__ import annotations

import heapq
import struct
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.log_checks import (
    FORMAT,
    VERSION,
    LogError,
    as_finite,
    check_intrinsics,
    check_poses,
    check_sorted,
    check_spans,
    read_bounded,
    read_meta,
    read_npz,
    transform,
)

__all__ = ["FORMAT", "RANK", "VERSION", "LogError", "SensorLog"]

RANK = {PoseStamped: 0, LidarSweep: 1, CameraImage: 2}
"""Messages arriving at one instant: odometry, then LiDAR, then camera (the order a live loop feeds them)."""
STREAMS: dict[str, dict[str, tuple[int, ...]]] = {
    "odometry": {"t": (), "T_world_base": (4, 4), "velocity_world": (3,)},
    "camera": {"t": (), "K": (3, 3), "T_world_camera": (4, 4)},
    "lidar": {"t_start": (), "t_end": (), "t_arrival": ()},
}
"""Each index file's arrays and their shape after the leading count axis."""
MAX_SWEEP_POINTS = 2_000_000
"""Most points one sweep may hold (a 128-beam LiDAR gives about 260,000 per revolution)."""
MAX_SWEEP_BYTES = 128 * 2**20
"""A sweep file larger than this (bytes) is refused unread."""
MAX_IMAGE_SIDE = 4096
"""Widest and tallest image accepted (pixels)."""
MAX_IMAGE_BYTES = 64 * 2**20
"""A PNG larger than this (bytes) is refused unread (a 4096x4096 RGB image is 48 MiB raw)."""
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class SensorLog:
    """A log directory: metadata and indices read and checked at once, sweeps and images read (and checked)
    lazily when iterated."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        meta_path = self.path / "log.json"
        if not meta_path.is_file():
            raise LogError(f"{self.path}: no log.json, not a sensor log")
        self.meta = read_meta(meta_path)
        self.T_base_lidar = transform(meta_path, "T_base_lidar", self.meta["T_base_lidar"])
        self.odometry = self._index("odometry")
        self.camera = self._index("camera")
        self.lidar = self._index("lidar")
        self._check_streams()

    def _index(self, stream: str) -> dict[str, np.ndarray]:
        """One stream's arrays (float64), their sizes checked against ``counts`` before they are read."""
        n = self.meta["counts"][stream]
        shapes = {key: (n, *tail) for key, tail in STREAMS[stream].items()}
        cap = 2**20 + 2 * sum(8 * int(np.prod(s)) for s in shapes.values())
        path = self.path / f"{stream}.npz"
        arrays = read_npz(path, shapes, n, f"{stream} index", cap)
        return {key: as_finite(path, key, a, np.float64) for key, a in arrays.items()}

    def _check_streams(self) -> None:
        """What the replay and ``alter.frames`` rely on: times in order, rigid poses, sane intrinsics, and
        every sweep ending no earlier than it starts."""
        check_sorted(self.path / "odometry.npz", "t", self.odometry["t"])
        check_poses(self.path / "odometry.npz", "T_world_base", self.odometry["T_world_base"])
        camera = self.path / "camera.npz"
        check_sorted(camera, "t", self.camera["t"])
        check_intrinsics(camera, "K", self.camera["K"])
        check_poses(camera, "T_world_camera", self.camera["T_world_camera"])
        check_sorted(self.path / "lidar.npz", "t_arrival", self.lidar["t_arrival"])
        check_spans(self.path / "lidar.npz", self.lidar["t_start"], self.lidar["t_end"])

    def check_files(self, streams: tuple[str, ...] = ("sweeps", "images")) -> None:
        """Every sweep and image (of ``streams``) the indices name exists as a regular file (one stat each), so
        a missing one is reported before any expensive work; not done on opening, since a reader of one stream
        may be handed a log without the other (e.g. images only)."""
        counts = {"sweeps": ("npz", len(self.lidar["t_end"])), "images": ("png", len(self.camera["t"]))}
        for sub in streams:
            ext, n = counts[sub]
            missing = [i for i in range(n) if not (self.path / sub / f"{i:06d}.{ext}").is_file()]
            if missing:
                raise LogError(f"{self.path / sub / f'{missing[0]:06d}.{ext}'}: missing or not a regular file "
                               f"({len(missing)} of {n} {sub})")

    def poses(self) -> Iterator[PoseStamped]:
        o = self.odometry
        for t, T in zip(o["t"], o["T_world_base"], strict=True):
            yield PoseStamped(float(t), T)

    def sweep(self, i: int) -> LidarSweep:
        """Sweep ``i``: points_lidar (P,3) float32 [m] and time_offset_s (P,) float32 [s], checked as read."""
        path = self.path / "sweeps" / f"{i:06d}.npz"
        shapes = {"points_lidar": (None, 3), "time_offset_s": (None,)}
        z = read_npz(path, shapes, MAX_SWEEP_POINTS, "sweep", MAX_SWEEP_BYTES)
        points, offsets = z["points_lidar"], z["time_offset_s"]
        if len(offsets) != len(points):
            raise LogError(f"{path}: time_offset_s has {len(offsets)} entries, points_lidar {len(points)}")
        points = as_finite(path, "points_lidar", points, np.float32)
        offsets = as_finite(path, "time_offset_s", offsets, np.float32)
        return LidarSweep(float(self.lidar["t_start"][i]), float(self.lidar["t_end"][i]), points, offsets)

    def image(self, i: int) -> CameraImage:
        """Frame ``i`` as an RGB (H,W,3) uint8 image with its intrinsics and pose, checked as read."""
        c = self.camera
        rgb = read_png(self.path / "images" / f"{i:06d}.png")
        return CameraImage(float(c["t"][i]), rgb, c["K"][i], c["T_world_camera"][i])

    def messages(self) -> Iterator[PoseStamped | LidarSweep | CameraImage]:
        """Every message in arrival order (ties: odometry, LiDAR, camera)."""
        streams = (
            ((float(p.t), RANK[PoseStamped], i, p) for i, p in enumerate(self.poses())),
            ((float(t), RANK[LidarSweep], i, None) for i, t in enumerate(self.lidar["t_arrival"])),
            ((float(t), RANK[CameraImage], i, None) for i, t in enumerate(self.camera["t"])),
        )
        for _, rank, i, pose in heapq.merge(*streams, key=lambda e: e[:3]):
            yield pose if rank == 0 else self.sweep(i) if rank == 1 else self.image(i)

    @property
    def duration_s(self) -> float:
        t = self.odometry["t"]
        return float(t[-1] - t[0]) if len(t) else 0.0


def png_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) in pixels from a PNG's IHDR chunk, or None when ``data`` does not start as a PNG."""
    if len(data) < 24 or not data.startswith(PNG_SIGNATURE) or data[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", data[16:24])


def read_png(path: Path) -> np.ndarray:
    """An 8-bit PNG as RGB (H,W,3) uint8; its size is read from the header and bounded before it is decoded."""
    data = read_bounded(path, MAX_IMAGE_BYTES, "image")
    wh = png_size(data)
    if wh is None:
        raise LogError(f"{path}: not a PNG image")
    if not (0 < wh[0] <= MAX_IMAGE_SIDE and 0 < wh[1] <= MAX_IMAGE_SIDE):
        raise LogError(f"{path}: PNG of {wh[0]}x{wh[1]} pixels, expected 1..{MAX_IMAGE_SIDE} on each side")
    try:
        bgr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    except cv2.error:
        bgr = None
    if bgr is None or bgr.shape != (wh[1], wh[0], 3) or bgr.dtype != np.uint8:
        raise LogError(f"{path}: does not decode as a {wh[0]}x{wh[1]} colour PNG (damaged?)")
    return np.ascontiguousarray(bgr[..., ::-1])
