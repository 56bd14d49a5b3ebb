"""A ROS 1 or ROS 2 bag read as a sensor log (``rosbags``, pure Python, no ROS install): odometry, LiDAR sweeps
and camera images in arrival order, as ``alter.log.SensorLog`` gives them, so ALTER labels and learns on any
vehicle's recording. Camera poses come from the tf tree (or the odometry) at each image's stamp, extrinsics
from ``/tf_static`` or a file. Bad input is refused with a one-line ``LogError`` naming the topic."""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.log_checks import LogError, one_line, transform
from alter.ros_messages import cloud_arrays, image_rgb, intrinsics, pose_matrix, stamp_ns, stamp_s, sweep_times

TYPES = {"lidar": ("sensor_msgs/msg/PointCloud2",),
         "camera": ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"),
         "odom": ("nav_msgs/msg/Odometry",), "camera_info": ("sensor_msgs/msg/CameraInfo",),
         "tf": ("tf2_msgs/msg/TFMessage",), "tf_static": ("tf2_msgs/msg/TFMessage",)}
RANK = {"odom": 0, "lidar": 1, "camera": 2}
"""Messages logged at one instant: odometry, then LiDAR, then camera (as ``alter.log_reader``)."""
MAX_POSE_GAP_S = 0.5
"""An image farther than this (s) from the nearest pose sample on either side is skipped (no pose for it)."""


@dataclass(frozen=True)
class BagTopics:
    """Which topics hold what; ``camera_info`` defaults to the camera topic's sibling ``camera_info``."""

    lidar: str
    camera: str
    odom: str
    camera_info: str | None = None
    tf: str = "/tf"
    tf_static: str = "/tf_static"

    def info_topic(self) -> str:
        if self.camera_info:
            return self.camera_info
        parts = self.camera.rstrip("/").split("/")
        drop = 2 if parts[-1] in ("compressed", "theora") and len(parts) > 2 else 1
        return "/".join(parts[:-drop] + ["camera_info"])


@dataclass(frozen=True)
class BagOptions:
    """How to read what bags leave open: the image size the model gets (None: as recorded), what a cloud's
    stamp marks ("start" or "end" of the sweep) and the sweep period (s; None: from the cloud rate)."""

    image_size: tuple[int, int] | None = None
    cloud_stamp: str = "start"
    sweep_period_s: float | None = None
    extrinsics: Path | None = None


def open_reader(path: Path):
    """A ``rosbags`` AnyReader for a ROS 1 ``.bag`` file or a ROS 2 bag directory, opened."""
    from rosbags.highlevel import AnyReader

    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such bag (a ROS 1 .bag file or a ROS 2 bag directory)")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise LogError(f"{path}: a directory without metadata.yaml, not a ROS 2 bag")
    try:
        reader = AnyReader([path])
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises several kinds; each becomes one line
        raise LogError(f"{path}: not a readable bag ({one_line(exc)})") from None
    return reader


def bag_topics(path: Path) -> dict[str, int]:
    """Topic -> message count of a bag."""
    reader = open_reader(path)
    try:
        return {topic: info.msgcount for topic, info in sorted(reader.topics.items())}
    finally:
        reader.close()


class PoseTrack:
    """Poses sampled at integer-nanosecond stamps (the last sample at a stamp wins), looked up at any time:
    exact at a sample, interpolated between two (linear position, slerp rotation)."""

    def __init__(self, stamps_ns: list[int], poses: list[np.ndarray]) -> None:
        order = np.argsort(np.asarray(stamps_ns, np.int64), kind="stable")
        ns = np.asarray(stamps_ns, np.int64)[order]
        last = np.r_[ns[1:] != ns[:-1], True] if len(ns) else np.zeros(0, bool)
        self.ns = ns[last]
        self.T = np.asarray(poses, float).reshape(-1, 4, 4)[order][last]

    def __len__(self) -> int:
        return len(self.ns)

    def at(self, stamp_ns: int) -> np.ndarray | None:
        """T at the stamp, or None when it lies outside the samples or too far from them."""
        i = int(np.searchsorted(self.ns, stamp_ns))
        if i < len(self.ns) and self.ns[i] == stamp_ns:
            return self.T[i]
        if i == 0 or i == len(self.ns) or (self.ns[i] - self.ns[i - 1]) / 1e9 > 2 * MAX_POSE_GAP_S:
            return None
        a, b = self.ns[i - 1], self.ns[i]
        s = (stamp_ns - a) / (b - a)
        T = np.eye(4)
        T[:3, 3] = (1 - s) * self.T[i - 1][:3, 3] + s * self.T[i][:3, 3]
        rots = Rotation.from_matrix(np.stack([self.T[i - 1][:3, :3], self.T[i][:3, :3]]))
        T[:3, :3] = Slerp([0.0, 1.0], rots)(s).as_matrix()
        return T


def chain(edges: dict[tuple[str, str], np.ndarray], parent: str, child: str) -> np.ndarray | None:
    """T_parent_child through a tree of fixed transforms (each edge usable both ways), or None."""
    graph: dict[str, list[tuple[str, np.ndarray]]] = {}
    for (p, c), T in edges.items():
        graph.setdefault(p, []).append((c, T))
        graph.setdefault(c, []).append((p, np.linalg.inv(T)))
    seen, frontier = {parent}, [(parent, np.eye(4))]
    while frontier:
        frame, T = frontier.pop()
        if frame == child:
            return T
        for nxt, E in graph.get(frame, []):
            if nxt not in seen:
                seen.add(nxt)
                frontier.append((nxt, T @ E))
    return None


class BagLog:
    """A bag opened and checked: topics and their types, odometry, the tf tree, intrinsics and extrinsics
    (read in one pass at opening); clouds and images are decoded as ``messages`` streams them."""

    def __init__(self, path: str | Path, topics: BagTopics, options: BagOptions = BagOptions()) -> None:
        self.path, self.topics, self.options = Path(path), topics, options
        if options.cloud_stamp not in ("start", "end"):
            raise LogError(f"cloud stamp '{options.cloud_stamp}': expected start or end")
        reader = open_reader(self.path)
        try:
            self.conns = self._connections(reader)
            self._read_small(reader)
            self.lidar_frame, self.camera_frame, period = self._first_sensor_messages(reader)
        finally:
            reader.close()
        self.sweep_period_s = options.sweep_period_s or period
        self.T_base_lidar, self.T_base_camera = self._extrinsics()
        self.meta = {"format": "ros-bag", "path": str(self.path), "topics": topics.__dict__}

    # --- opening ----------------------------------------------------------------------------------------

    def _connections(self, reader) -> dict[str, list]:
        """Each role's connections, their types checked; tf topics may be absent."""
        named = {"lidar": self.topics.lidar, "camera": self.topics.camera, "odom": self.topics.odom,
                 "camera_info": self.topics.info_topic(), "tf": self.topics.tf, "tf_static": self.topics.tf_static}
        have = sorted(reader.topics)
        out = {}
        for role, topic in named.items():
            conns = [c for c in reader.connections if c.topic == topic]
            if not conns and role not in ("tf", "tf_static"):
                flag = "--camera-info" if role == "camera_info" else f"--{role}"
                raise LogError(f"{topic}: no such topic in {self.path} ({flag}; the bag has: {', '.join(have)})")
            bad = [c.msgtype for c in conns if c.msgtype not in TYPES[role]]
            if bad:
                raise LogError(f"{topic}: of type {bad[0]}, expected {' or '.join(TYPES[role])} for the {role}")
            out[role] = conns
        return out

    def _read_small(self, reader) -> None:
        """Odometry, tf and camera info (small messages), in one pass."""
        odom_ns, odom_T, tf_samples, self.static = [], [], {}, {}
        self.world_frame = self.base_frame = None
        self.K = None
        roles = {c.id: role for role in ("odom", "tf", "tf_static", "camera_info") for c in self.conns[role]}
        conns = [c for role in ("odom", "tf", "tf_static", "camera_info") for c in self.conns[role]]
        for conn, _, raw in reader.messages(connections=conns):
            role = roles[conn.id]
            msg = self._decode(reader, raw, conn)
            if role == "odom":
                self.world_frame = self.world_frame or msg.header.frame_id
                self.base_frame = self.base_frame or msg.child_frame_id
                odom_ns.append(stamp_ns(msg.header))
                odom_T.append(self._pose(msg.pose.pose.position, msg.pose.pose.orientation, conn.topic))
            elif role == "camera_info":
                if self.K is None:
                    self.K, self.info_size = intrinsics(msg, conn.topic)[0], intrinsics(msg, conn.topic)[1:]
            else:
                for tf in msg.transforms:
                    T = self._pose(tf.transform.translation, tf.transform.rotation, conn.topic)
                    key = (tf.header.frame_id.lstrip("/"), tf.child_frame_id.lstrip("/"))
                    if role == "tf_static":
                        self.static[key] = T
                    else:
                        tf_samples.setdefault(key, ([], []))
                        tf_samples[key][0].append(stamp_ns(tf.header))
                        tf_samples[key][1].append(T)
        if not odom_ns:
            raise LogError(f"{self.topics.odom}: no odometry messages")
        if self.K is None:
            raise LogError(f"{self.topics.info_topic()}: no CameraInfo messages (--camera-info names the topic)")
        self.world_frame = (self.world_frame or "odom").lstrip("/")
        self.base_frame = (self.base_frame or "base_link").lstrip("/")
        self.odometry = PoseTrack(odom_ns, odom_T)
        on_tf = tf_samples.get((self.world_frame, self.base_frame))
        self.camera_track = PoseTrack(*on_tf) if on_tf else self.odometry
        """Where camera poses come from: tf's world -> base samples when the bag has them, else the odometry."""
        for key, (_, Ts) in tf_samples.items():  # extrinsics some bags publish on /tf: their first sample
            if key != (self.world_frame, self.base_frame):
                self.static.setdefault(key, Ts[0])

    def _first_sensor_messages(self, reader) -> tuple[str, str, float]:
        """The LiDAR's and camera's frame ids (from their first messages) and the sweep period (s): the median
        interval between the first clouds' arrivals."""
        lidar = reader.messages(connections=self.conns["lidar"])
        first = [(conn, t, raw) for conn, t, raw in itertools.islice(lidar, 51)]
        if not first:
            raise LogError(f"{self.topics.lidar}: no point clouds")
        cloud = self._decode(reader, first[0][2], first[0][0])
        gaps = np.diff([t for _, t, _ in first])
        period = float(np.median(gaps)) / 1e9 if len(gaps) else 0.1
        if not 0.01 <= period <= 1.0:
            raise LogError(f"{self.topics.lidar}: clouds arrive every {period:.3g} s (median), not a spinning "
                           "LiDAR's 0.01-1 s; pass --sweep-period")
        conn, _, raw = next(iter(reader.messages(connections=self.conns["camera"])), (None, None, None))
        if conn is None:
            raise LogError(f"{self.topics.camera}: no images")
        image = self._decode(reader, raw, conn)
        return cloud.header.frame_id.lstrip("/"), image.header.frame_id.lstrip("/"), period

    def _extrinsics(self) -> tuple[np.ndarray, np.ndarray]:
        """T_base_lidar and T_base_camera: from ``--extrinsics`` where it gives them, else the tf tree."""
        given = self._extrinsics_file() if self.options.extrinsics else {}
        out = []
        for key, frame, topic in (("T_base_lidar", self.lidar_frame, self.topics.lidar),
                                  ("T_base_camera", self.camera_frame, self.topics.camera)):
            T = given.get(key)
            if T is None:
                T = np.eye(4) if frame == self.base_frame else chain(self.static, self.base_frame, frame)
            if T is None:
                raise LogError(f"{topic}: no transform from {self.base_frame} to its frame '{frame}' on "
                               f"{self.topics.tf_static} or {self.topics.tf}; pass --extrinsics FILE with {key}")
            out.append(T)
        return out[0], out[1]

    def _extrinsics_file(self) -> dict[str, np.ndarray]:
        import yaml

        path = Path(self.options.extrinsics)
        try:
            data = yaml.safe_load(path.read_text())
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as exc:
            raise LogError(f"{path}: not a readable YAML or JSON file ({one_line(exc)})") from None
        if not isinstance(data, dict) or not ({"T_base_lidar", "T_base_camera"} & set(data)):
            raise LogError(f"{path}: expected a mapping with T_base_lidar and/or T_base_camera (4x4 lists)")
        unknown = set(data) - {"T_base_lidar", "T_base_camera"}
        if unknown:
            raise LogError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} (T_base_lidar, T_base_camera)")
        return {k: transform(path, k, json.loads(json.dumps(v))) for k, v in data.items()}

    def _decode(self, reader, raw, conn):
        try:
            return reader.deserialize(raw, conn.msgtype)
        except Exception as exc:  # noqa: BLE001 - a damaged message
            raise LogError(f"{conn.topic}: a {conn.msgtype} message that does not decode ({one_line(exc)})") from None

    @staticmethod
    def _pose(position, orientation, topic: str) -> np.ndarray:
        try:
            return pose_matrix(position, orientation)
        except ValueError as exc:
            raise LogError(f"{topic}: {exc}") from None

    # --- streaming --------------------------------------------------------------------------------------

    def messages(self) -> Iterator[PoseStamped | LidarSweep | CameraImage]:
        """Every odometry sample, sweep and image in arrival (bag log time) order, ties as ``RANK``; images with
        no pose within ``MAX_POSE_GAP_S`` are skipped (counted in ``skipped_images``)."""
        self.skipped_images = 0
        reader = open_reader(self.path)
        try:
            topic_role = {self.conns[role][0].topic: role for role in RANK}
            conns = [c for c in reader.connections if c.topic in topic_role]
            roles = {c.id: topic_role[c.topic] for c in conns}
            stream = reader.messages(connections=conns)
            for _, group in itertools.groupby(stream, key=lambda m: m[1]):
                for conn, _, raw in sorted(group, key=lambda m: RANK[roles[m[0].id]]):
                    out = self._message(roles[conn.id], self._decode(reader, raw, conn), conn)
                    if out is not None:
                        yield out
        finally:
            reader.close()

    def _message(self, role: str, msg, conn) -> PoseStamped | LidarSweep | CameraImage | None:
        if role == "odom":
            return PoseStamped(stamp_s(msg.header), self._pose(msg.pose.pose.position, msg.pose.pose.orientation,
                                                               conn.topic))
        if role == "lidar":
            return self._sweep(msg, conn.topic)
        return self._image(msg, conn)

    def _sweep(self, msg, topic: str) -> LidarSweep:
        points, raw, field = cloud_arrays(msg, topic)
        if field is None:
            raise LogError(f"{topic}: clouds without a per-point time field (one of time, t, timestamp, ...): "
                           "ALTER deskews each point by its firing time")
        datatype = next(f.datatype for f in msg.fields if f.name == field)
        t0, t1, offsets = sweep_times(stamp_s(msg.header), raw, field, datatype, self.options.cloud_stamp,
                                      self.sweep_period_s, topic)
        return LidarSweep(t0, t1, points, offsets)

    def _image(self, msg, conn) -> CameraImage | None:
        rgb = image_rgb(msg, conn.msgtype, conn.topic)
        T_wb = self.camera_track.at(stamp_ns(msg.header))
        if T_wb is None:
            self.skipped_images += 1
            return None
        K = self.K.copy()
        h, w = rgb.shape[:2]
        if (w, h) != tuple(self.info_size):
            K[:2] *= np.array([[w / self.info_size[0]], [h / self.info_size[1]]])
        if self.options.image_size and self.options.image_size != (w, h):
            W, H = self.options.image_size
            rgb = cv2.resize(rgb, (W, H), interpolation=cv2.INTER_AREA)
            K[:2] *= np.array([[W / w], [H / h]])
        return CameraImage(stamp_s(msg.header), rgb, K, T_wb @ self.T_base_camera)

    @property
    def duration_s(self) -> float:
        return float(self.odometry.ns[-1] - self.odometry.ns[0]) / 1e9 if len(self.odometry) else 0.0
