"""Reading a sensor log from disk (format ``alter-sensor-log`` v1, ``docs/log-format.md``) and replaying it
through ALTER in arrival order. Any vehicle's data converted to that layout runs the same way; nothing
here knows a simulator wrote it."""

from __future__ import annotations

import heapq
import json
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from alter.config import AlterLabelConfig
from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.labels import NearToFarLabeler
from alter.pipeline import AlterPipeline, Message

FORMAT, VERSION = "alter-sensor-log", 1
RANK = {PoseStamped: 0, LidarSweep: 1, CameraImage: 2}
"""Messages arriving at one instant: odometry, then LiDAR, then camera (the order a live loop feeds them)."""


class LogError(ValueError):
    """The directory is not a readable sensor log; the message says what is wrong and where."""


class SensorLog:
    """A log directory: metadata and indices read at once, sweeps and images read lazily when iterated."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        meta_path = self.path / "log.json"
        if not meta_path.is_file():
            raise LogError(f"{self.path}: no log.json, not a sensor log")
        try:
            self.meta = json.loads(meta_path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise LogError(f"{meta_path}: not valid JSON ({e})") from None
        if self.meta.get("format") != FORMAT or self.meta.get("version") != VERSION:
            raise LogError(f"{meta_path}: format {self.meta.get('format')!r} version {self.meta.get('version')!r}, "
                           f"expected {FORMAT!r} version {VERSION}")
        self.T_base_lidar = np.asarray(self.meta["T_base_lidar"], float)
        if self.T_base_lidar.shape != (4, 4):
            raise LogError(f"{meta_path}: T_base_lidar must be 4x4, got shape {self.T_base_lidar.shape}")
        self.odometry = self._arrays("odometry", ("t", "T_world_base", "velocity_world"))
        self.camera = self._arrays("camera", ("t", "K", "T_world_camera"))
        self.lidar = self._arrays("lidar", ("t_start", "t_end", "t_arrival"))

    def _arrays(self, stream: str, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
        path = self.path / f"{stream}.npz"
        try:
            with np.load(path) as z:
                arrays = {k: z[k] for k in keys}
        except (OSError, KeyError, ValueError) as e:
            raise LogError(f"{path}: unreadable or missing a key of {keys} ({e})") from None
        want = self.meta.get("counts", {}).get(stream)
        for k, a in arrays.items():
            if len(a) != want:
                raise LogError(f"{path}: {k} has {len(a)} entries, log.json counts {want}")
        return arrays

    def poses(self) -> Iterator[PoseStamped]:
        o = self.odometry
        for t, T in zip(o["t"], o["T_world_base"], strict=True):
            yield PoseStamped(float(t), T)

    def sweep(self, i: int) -> LidarSweep:
        path = self.path / "sweeps" / f"{i:06d}.npz"
        try:
            with np.load(path) as z:
                points, offsets = z["points_lidar"], z["time_offset_s"]
        except (OSError, KeyError, ValueError) as e:
            raise LogError(f"{path}: unreadable sweep ({e})") from None
        return LidarSweep(float(self.lidar["t_start"][i]), float(self.lidar["t_end"][i]), points, offsets)

    def image(self, i: int) -> CameraImage:
        path = self.path / "images" / f"{i:06d}.png"
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if bgr is None:
            raise LogError(f"{path}: missing or not an image")
        c = self.camera
        return CameraImage(float(c["t"][i]), np.ascontiguousarray(bgr[..., ::-1]), c["K"][i], c["T_world_camera"][i])

    def messages(self) -> Iterator[Message]:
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


def labelled_frames(log: SensorLog, config: AlterLabelConfig = AlterLabelConfig()
                    ) -> Iterator[tuple[CameraImage, np.ndarray]]:
    """(image, per-pixel cost label) pairs of a log, in time order as the near-to-far labeler makes them:
    what pretraining reads (``alter.pretrain.pretrain``)."""
    pipe = AlterPipeline(NearToFarLabeler(log.T_base_lidar, config), {})
    for m in log.messages():
        pipe.feed(m)
        for image, label in pipe.take_labels():
            yield image, label.cost
