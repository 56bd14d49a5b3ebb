"""Near-to-far self-supervised labels: an image taken at t is labelled from the voxel map accumulated
until t + d, keeping only voxels the LiDAR saw from close by (within 30 m of a vehicle pose in
[t - past, t + d]) and within 100 m of the camera; every voxel still occludes. The LiDAR-only view is the
same ray cast of the map as of t, with no future data and no trimming.

The map is streamed: ``NearToFarLabeler`` takes odometry, sweeps and images in time order and hands back
each image's label as soon as the map has reached t + d.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from alter.config import AlterLabelConfig, LabelConfig
from alter.cost import voxel_cost
from alter.features import Features, compute_features
from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.poses import PoseBuffer
from alter.raycast import cast_voxels, visible_voxels
from alter.registration import register
from alter.voxel_map import ViewWedge, VoxelMap, VoxelSnapshot


@dataclass(frozen=True)
class ImageLabel:
    """Per-pixel cost (rows, W) float32 of an image's labelled rows (NaN: no label), z-depth of the voxel
    that gave it (m, inf: none), and the time of the image."""

    t: float
    cost: np.ndarray
    depth_m: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        return np.isfinite(self.cost)


@dataclass
class MapCosts:
    """A snapshot with its features and per-voxel costs, computed once per map time."""

    time: float
    snap: VoxelSnapshot
    features: Features
    cost: np.ndarray


def near_trajectory(f: Features, traj_xy: np.ndarray, radius_m: float) -> np.ndarray:
    """(G,G) bool: BEV cells within ``radius_m`` (xy) of a trajectory point, by a distance transform."""
    size = f.size
    cells = np.floor(np.asarray(traj_xy).reshape(-1, 2) / f.res).astype(np.int64) - f.origin
    ok = np.all((cells >= 0) & (cells < size), axis=1)
    if not ok.any():
        return np.zeros((size, size), bool)
    seeds = np.full((size, size), 255, np.uint8)
    seeds[cells[ok, 0], cells[ok, 1]] = 0
    dist = cv2.distanceTransform(seeds, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return dist * f.res <= radius_m


def camera_wedge(image: CameraImage, lc: LabelConfig) -> ViewWedge:
    """The ground wedge the labelled rows of an image span: the azimuths of their border pixels' rays about
    the camera's heading (a ray near vertical widens it to the half-disc ahead)."""
    T = image.pose_camera_in_world
    w, h = image.size
    rows = int(round(h * lc.top_fraction))
    u = np.r_[np.linspace(0, w, 9), np.zeros(5), np.full(5, w)]
    v = np.r_[np.zeros(9), np.linspace(0, rows, 5), np.linspace(0, rows, 5)]
    rays = np.column_stack([u, v, np.ones_like(u)]) @ np.linalg.inv(image.K).T @ T[:3, :3].T
    fwd = T[:2, 2] / max(float(np.linalg.norm(T[:2, 2])), 1e-9)
    flat = np.linalg.norm(rays[:, :2], axis=1) / np.linalg.norm(rays, axis=1)
    azimuth = np.arctan2(rays[:, 1] * fwd[0] - rays[:, 0] * fwd[1], rays[:, :2] @ fwd)
    half = np.pi / 2 if flat.min() < 0.2 else float(np.abs(azimuth).max())
    return ViewWedge(T[:2, 3].copy(), fwd, lc.far_m, half)


class NearToFarLabeler:
    """Streams sensor data into the voxel map and produces near-to-far labels and LiDAR-only views."""

    def __init__(self, T_base_lidar: np.ndarray, config: AlterLabelConfig = AlterLabelConfig()) -> None:
        self.config = config
        self.T_base_lidar = np.asarray(T_base_lidar, float)
        self.poses = PoseBuffer(keep_s=config.labels.past_s + config.labels.delay_s + 30.0)
        self.map = VoxelMap(config.map)
        self.pending: list[CameraImage] = []
        self._costs: MapCosts | None = None

    def add_pose(self, sample: PoseStamped) -> None:
        self.poses.add(sample)

    def add_sweep(self, sweep: LidarSweep) -> None:
        """Register a sweep with the odometry and insert it (the map centre follows the vehicle)."""
        if len(self.poses) == 0:
            raise ValueError("a LiDAR sweep arrived before any odometry: cannot place it")
        pts = register(sweep, self.poses, self.T_base_lidar, self.config.map)
        self.map.set_centre(self.poses.pose_at(sweep.t_end)[:3, 3])
        self.map.insert(pts, sweep.t_end)

    def add_image(self, image: CameraImage) -> None:
        """Queue an image for labelling once the map reaches its time plus the delay."""
        self.pending.append(image)

    deferred = False
    """The labels of a sweep come back at once (a ``LabelWorker`` answers later)."""

    def submit(self, sweep: LidarSweep) -> list[tuple[CameraImage, ImageLabel]]:
        """Insert a sweep; the labels it made ready, which ``result`` hands back as they are (the interface
        ``alter.pipeline`` drives this labeler and a ``LabelWorker`` through)."""
        self.add_sweep(sweep)
        return self.ready()

    @staticmethod
    def result(labels: list[tuple[CameraImage, ImageLabel]]) -> list[tuple[CameraImage, ImageLabel]]:
        return labels

    def close(self) -> None:
        """Nothing runs beside it: nothing to stop."""

    def ready(self) -> list[tuple[CameraImage, ImageLabel]]:
        """Labels of the queued images whose delay has passed, oldest first."""
        done = [im for im in self.pending if im.t + self.config.labels.delay_s <= self.map.time]
        self.pending = [im for im in self.pending if im.t + self.config.labels.delay_s > self.map.time]
        return [(im, self.label(im)) for im in done]

    def costs(self, image: CameraImage | None = None) -> MapCosts:
        """Features and voxel costs of the map as it stands, over the part of it the image's camera can see
        (the whole map without an image); cached until the map or the camera changes."""
        view = None if image is None else camera_wedge(image, self.config.labels)
        key = (self.map.time, None if view is None else tuple(np.r_[view.eye, view.forward, view.half_angle_rad]))
        if self._costs is None or self._costs_key != key:
            snap = self.map.snapshot(self.config.labels.min_voxel_points, view)
            f = compute_features(snap, self.config.features, self.map.nxy, self.poses.positions())
            self._costs = MapCosts(self.map.time, snap, f, voxel_cost(f, self.config.cost))
            self._costs_key = key
        return self._costs

    _costs_key: tuple | None = None

    def label(self, image: CameraImage) -> ImageLabel:
        """Near-to-far label of an image from the current map (call when the map has reached t + d)."""
        lc = self.config.labels
        mc = self.costs(image)
        traj = self.poses.trajectory(image.t - lc.past_s, image.t + lc.delay_s, lc.pose_spacing_m)
        near = near_trajectory(mc.features, traj, lc.near_m).ravel()
        admissible = (mc.features.pillar >= 0) & near[np.maximum(mc.features.pillar, 0)]
        cam = image.pose_camera_in_world[:3, 3]
        admissible &= np.linalg.norm(mc.snap.centres()[:, :2] - cam[:2], axis=1) <= lc.far_m
        return self._render(image, mc, admissible)

    def lidar_only(self, image: CameraImage) -> ImageLabel:
        """The LiDAR-only baseline's view of an image: the map as of now (no future), no trimming."""
        mc = self.costs(image)
        return self._render(image, mc, np.ones(len(mc.cost), bool))

    def _render(self, image: CameraImage, mc: MapCosts, admissible: np.ndarray) -> ImageLabel:
        lc = self.config.labels
        w, h = image.size
        rows = int(round(h * lc.top_fraction))
        vis = visible_voxels(mc.snap.centres(), image.K, image.pose_camera_in_world, w, rows, lc.far_m,
                             mc.snap.voxel_m)
        seen, depth = cast_voxels(mc.snap.idx[vis], mc.snap.voxel_m, image.K, image.pose_camera_in_world, w, rows)
        hit = seen >= 0
        src = vis[seen[hit]]
        cost = np.full(rows * w, np.nan, np.float32)
        cost[hit] = np.where(admissible[src], mc.cost[src], np.nan)
        return ImageLabel(image.t, cost.reshape(rows, w), depth.reshape(rows, w))
