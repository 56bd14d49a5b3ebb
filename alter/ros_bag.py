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

import numpy as np

from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.log_checks import LogError, one_line, transform
from alter.ros_messages import cloud_arrays, image_rgb, intrinsics, pose_matrix, stamp_ns, stamp_s, sweep_times
from alter.ros_tf import PoseTrack, chain

TYPES = {"lidar": ("sensor_msgs/msg/PointCloud2",),
         "camera": ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"),
         "odom": ("nav_msgs/msg/Odometry",), "camera_info": ("sensor_msgs/msg/CameraInfo",),
         "tf": ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage"), "tf_static": ("tf2_msgs/msg/TFMessage",)}
RANK = {"odom": 0, "lidar": 1, "camera": 2}
"""Messages logged at one instant: odometry, then LiDAR, then camera (as ``alter.log_reader``)."""
FIRST_CLOUDS = 50
"""Clouds read at opening to tell the sweep period and what a cloud's stamp marks."""
CLOCK_SLACK_S = 5.0
"""The first cloud and image must be stamped within this long (s) of the odometry's span: one clock."""
FAR_ORIGIN_M = 10_000.0
"""Odometry farther than this (m) from its origin (UTM, say) is moved near the origin (by the first pose,
rounded to 10 m, so the voxel grid keeps its alignment): the voxel map's keys and float32 features need
coordinates of a few kilometres."""
TF_AGREES_M = 0.05
"""/tf's world-to-base samples give the camera poses only where they lie this close (m) to the odometry's."""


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
    """How to read what bags leave open: what a cloud's stamp marks ("start" or "end" of the sweep, or "auto":
    told from the clouds' arrival times), the sweep period (s; None: the clouds' median interval), a file of
    extrinsics, and whether the images are rectified (intrinsics from CameraInfo's P)."""

    cloud_stamp: str = "auto"
    sweep_period_s: float | None = None
    extrinsics: Path | None = None
    rectified: bool = False


def open_reader(path: Path):
    """A ``rosbags`` AnyReader for a ROS 1 ``.bag`` file or a ROS 2 bag directory, opened."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such bag (a ROS 1 .bag file or a ROS 2 bag directory)")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise LogError(f"{path}: a directory without metadata.yaml, not a ROS 2 bag")
    try:  # bags of ROS 2 Humble and older hold no message definitions: Humble's are the default
        reader = AnyReader([path], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises several kinds; each becomes one line
        raise LogError(f"{path}: not a readable bag ({one_line(exc)})") from None
    return reader


def guarded(stream, path: Path, what: str):
    """A bag's message stream whose read errors (a damaged chunk, a codec error) are one-line LogErrors."""
    try:
        yield from stream
    except LogError:
        raise
    except Exception as exc:  # noqa: BLE001 - rosbags and its codecs raise many kinds
        raise LogError(f"{path}: unreadable bag data while reading {what} ({one_line(exc)})") from None


def bag_topics(path: Path) -> dict[str, int]:
    """Topic -> message count of a bag."""
    reader = open_reader(path)
    try:
        return {topic: info.msgcount for topic, info in sorted(reader.topics.items())}
    finally:
        reader.close()


class BagLog:
    """A bag opened and checked: topics and their types, odometry, the tf tree, intrinsics and extrinsics
    (read in one pass at opening); clouds and images are decoded as ``messages`` streams them."""

    def __init__(self, path: str | Path, topics: BagTopics, options: BagOptions = BagOptions()) -> None:
        self.path, self.topics, self.options = Path(path), topics, options
        if options.cloud_stamp not in ("auto", "start", "end"):
            raise LogError(f"cloud stamp '{options.cloud_stamp}': expected auto, start or end")
        reader = open_reader(self.path)
        try:
            self.conns = self._connections(reader)
            self._read_small(reader)
            self._first_sensor_messages(reader)
        finally:
            reader.close()
        self.T_base_lidar, self.T_base_camera = self._extrinsics()
        self.dropped = {"odometry": 0, "lidar": 0, "camera": 0}
        """Messages ``messages`` left out: odometry not after the last, sweeps before the first odometry, images
        with no pose."""
        self.meta = {"format": "ros-bag", "path": str(self.path), "topics": topics.__dict__,
                     "cloud_stamp": self.cloud_stamp, "sweep_period_s": self.sweep_period_s,
                     "camera_poses": self.camera_poses, "origin_shift_m": self.origin.tolist()}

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
            if bad and role not in ("tf", "tf_static"):
                raise LogError(f"{topic}: of type {bad[0]}, expected {' or '.join(TYPES[role])} for the {role}")
            out[role] = [c for c in conns if c.msgtype in TYPES[role]]  # a tf topic of another type is not read
        return out

    def _stream(self, reader, roles: tuple[str, ...]):
        """(role, message, log time ns) of the named roles, in log order, read errors as LogErrors."""
        topic_role = {c.topic: role for role in roles for c in self.conns[role]}
        conns = [c for c in reader.connections if c.topic in topic_role and c.msgtype in TYPES[topic_role[c.topic]]]
        for conn, t, raw in guarded(reader.messages(connections=conns), self.path, ", ".join(sorted(topic_role))):
            yield topic_role[conn.topic], conn, t, raw

    def _read_small(self, reader) -> None:
        """Odometry, tf and camera info (small messages), in one pass."""
        odom_ns, odom_T, tf_samples, self.static = [], [], {}, {}
        self.world_frame = self.base_frame = self.K = None
        for role, conn, _, raw in self._stream(reader, ("odom", "tf", "tf_static", "camera_info")):
            msg = self._decode(reader, raw, conn)
            if role == "odom":
                self.world_frame = self.world_frame or msg.header.frame_id
                self.base_frame = self.base_frame or msg.child_frame_id
                odom_ns.append(stamp_ns(msg.header))
                odom_T.append(self._pose(msg.pose.pose.position, msg.pose.pose.orientation, conn.topic))
            elif role == "camera_info":
                if self.K is None:
                    self.K, *size = intrinsics(msg, conn.topic, self.options.rectified)
                    self.info_size = tuple(size)
            else:
                self._add_transforms(msg, conn.topic, role == "tf_static", tf_samples)
        if not odom_ns:
            raise LogError(f"{self.topics.odom}: no odometry messages")
        if self.K is None:
            raise LogError(f"{self.topics.info_topic()}: no CameraInfo messages (--camera-info names the topic)")
        self.world_frame = (self.world_frame or "odom").lstrip("/")
        self.base_frame = (self.base_frame or "base_link").lstrip("/")
        self._set_tracks(odom_ns, odom_T, tf_samples)

    def _add_transforms(self, msg, topic: str, static: bool, samples: dict) -> None:
        """A TFMessage's transforms into the static edges or the timed samples; a transform that is not a rigid
        motion is skipped (an edge the replay does not use may carry one before localisation starts)."""
        for tf in msg.transforms:
            try:
                T = pose_matrix(tf.transform.translation, tf.transform.rotation)
            except ValueError:
                continue
            key = (tf.header.frame_id.lstrip("/"), tf.child_frame_id.lstrip("/"))
            if static:
                self.static[key] = T
            else:
                samples.setdefault(key, ([], []))
                samples[key][0].append(stamp_ns(tf.header))
                samples[key][1].append(T)

    def _set_tracks(self, odom_ns: list[int], odom_T: list[np.ndarray], tf_samples: dict) -> None:
        """The odometry track (moved to the origin when far from it), the camera's pose track (tf's world-to-base
        samples where they agree with the odometry, else the odometry) and tf's other edges as extrinsics."""
        far = np.abs(np.asarray(odom_T)[:, :3, 3]).max() > FAR_ORIGIN_M
        self.origin = np.round(odom_T[0][:3, 3], -1) if far else np.zeros(3)  # whole 10 m: voxels keep their grid
        shift = np.eye(4)
        shift[:3, 3] = -self.origin
        self.odometry = PoseTrack(odom_ns, [shift @ T for T in odom_T])
        on_tf = tf_samples.pop((self.world_frame, self.base_frame), None)
        self.camera_track, self.camera_poses = self.odometry, "odometry"
        if on_tf:
            track = PoseTrack(on_tf[0], [shift @ T for T in on_tf[1]])
            if self._agrees(track):
                self.camera_track, self.camera_poses = track, "tf"
        for key, (_, Ts) in tf_samples.items():  # extrinsics some bags publish on /tf: their first sample
            self.static.setdefault(key, Ts[0])

    def _agrees(self, track: PoseTrack) -> bool:
        """Whether tf's world-to-base samples lie on the odometry's trajectory (one estimator, not two)."""
        picks = track.ns[np.linspace(0, len(track) - 1, min(len(track), 50)).astype(int)]
        gaps = [np.linalg.norm(a[:3, 3] - b[:3, 3]) for a, b in
                ((track.at(int(t)), self.odometry.at(int(t))) for t in picks) if a is not None and b is not None]
        return bool(gaps) and float(np.max(gaps)) < TF_AGREES_M

    def _first_sensor_messages(self, reader) -> None:
        """From the first clouds and the first image: the sensors' frame ids, the sweep period (s, the clouds'
        median interval), what a cloud's stamp marks, and that both sensors share the odometry's clock."""
        stamps, arrivals = [], []
        for _, conn, t, raw in itertools.islice(self._stream(reader, ("lidar",)), FIRST_CLOUDS + 1):
            cloud = self._decode(reader, raw, conn)  # one at a time: only their stamps are kept
            self.lidar_frame = cloud.header.frame_id.lstrip("/")
            stamps.append(stamp_ns(cloud.header))
            arrivals.append(t)
        if not stamps:
            raise LogError(f"{self.topics.lidar}: no point clouds")
        period = float(np.median(np.diff(arrivals))) / 1e9 if len(arrivals) > 1 else 0.1
        if self.options.sweep_period_s is None and not 0.01 <= period <= 1.0:
            raise LogError(f"{self.topics.lidar}: clouds arrive every {period:.3g} s (median), not a spinning "
                           "LiDAR's 0.01-1 s; pass --sweep-period")
        self.sweep_period_s = self.options.sweep_period_s or period
        self.cloud_stamp = self.options.cloud_stamp
        if self.cloud_stamp == "auto":  # a stamp at the sweep's start arrives a revolution before its cloud does
            lag = float(np.median(np.subtract(arrivals, stamps))) / 1e9
            self.cloud_stamp = "start" if lag > 0.5 * self.sweep_period_s else "end"
        found = next(iter(self._stream(reader, ("camera",))), None)
        if found is None:
            raise LogError(f"{self.topics.camera}: no images")
        image = self._decode(reader, found[3], found[1])
        self.camera_frame = image.header.frame_id.lstrip("/")
        for topic, ns in ((self.topics.lidar, stamps[0]), (self.topics.camera, stamp_ns(image.header))):
            lo, hi = self.odometry.ns[0] / 1e9, self.odometry.ns[-1] / 1e9
            t = ns / 1e9
            if not lo - CLOCK_SLACK_S <= t <= hi + CLOCK_SLACK_S:
                raise LogError(f"{topic}: first stamp {t:.3f} s lies {min(abs(t - lo), abs(t - hi)):.3g} s outside "
                               f"the odometry's {lo:.3f}-{hi:.3f} s ({self.topics.odom}): another clock?")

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
            data = json.loads(json.dumps(yaml.safe_load(path.read_text())))
        except (OSError, UnicodeDecodeError, yaml.YAMLError, TypeError, ValueError) as exc:
            raise LogError(f"{path}: not a readable YAML or JSON file of numbers ({one_line(exc)})") from None
        if not isinstance(data, dict) or not ({"T_base_lidar", "T_base_camera"} & set(data)):
            raise LogError(f"{path}: expected a mapping with T_base_lidar and/or T_base_camera (4x4 lists)")
        unknown = set(data) - {"T_base_lidar", "T_base_camera"}
        if unknown:
            raise LogError(f"{path}: unknown key(s) {', '.join(sorted(unknown))} (T_base_lidar, T_base_camera)")
        out = {k: transform(path, k, v) for k, v in data.items()}
        for k, T in out.items():
            if not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-4) or np.linalg.det(T[:3, :3]) < 0:
                raise LogError(f"{path}: {k} is not a rigid motion (its rotation is not orthonormal)")
        return out

    def _decode(self, reader, raw, conn):
        try:
            return reader.deserialize(raw, conn.msgtype)
        except Exception as exc:  # noqa: BLE001 - a damaged message
            raise LogError(f"{conn.topic}: a {conn.msgtype} message that does not decode ({one_line(exc)})") from None

    def _pose(self, position, orientation, topic: str) -> np.ndarray:
        try:
            return pose_matrix(position, orientation)
        except ValueError as exc:
            raise LogError(f"{topic}: {exc}") from None

    # --- streaming --------------------------------------------------------------------------------------

    def messages(self) -> Iterator[PoseStamped | LidarSweep | CameraImage]:
        """Every odometry sample, sweep and image in arrival (bag log time) order, ties as ``RANK``. Left out and
        counted in ``dropped``: odometry not stamped after the last passed on, sweeps logged before the first
        odometry, images with no pose (``alter.ros_tf.MAX_POSE_GAP_S``)."""
        self.dropped = dict.fromkeys(self.dropped, 0)
        last_odom = None
        reader = open_reader(self.path)
        try:
            for _, group in itertools.groupby(self._stream(reader, tuple(RANK)), key=lambda m: m[2]):
                for role, conn, _, raw in sorted(group, key=lambda m: RANK[m[0]]):
                    msg = self._decode(reader, raw, conn)
                    out = self._message(role, msg, conn, last_odom)
                    if out is None:
                        self.dropped[{"odom": "odometry"}.get(role, role)] += 1
                        continue
                    if role == "odom":
                        last_odom = out.t
                    yield out
        finally:
            reader.close()

    def _message(self, role: str, msg, conn, last_odom: float | None) -> PoseStamped | LidarSweep | CameraImage | None:
        if role == "odom":
            t = stamp_s(msg.header)
            if last_odom is not None and t <= last_odom:
                return None
            T = self._pose(msg.pose.pose.position, msg.pose.pose.orientation, conn.topic)
            T[:3, 3] -= self.origin
            return PoseStamped(t, T)
        if role == "lidar":
            sweep = self._sweep(msg, conn.topic)
            return sweep if last_odom is not None else None  # the labeler places a sweep by the poses before it
        return self._image(msg, conn)

    def _sweep(self, msg, topic: str) -> LidarSweep:
        points, raw, field = cloud_arrays(msg, topic)
        if field is None:
            raise LogError(f"{topic}: clouds without a per-point time field (one of time, t, timestamp, ...): "
                           "ALTER deskews each point by its firing time")
        datatype = next(f.datatype for f in msg.fields if f.name == field)
        t0, t1, offsets = sweep_times(stamp_s(msg.header), raw, field, datatype, self.cloud_stamp,
                                      self.sweep_period_s, topic)
        return LidarSweep(t0, t1, points, offsets)

    def _image(self, msg, conn) -> CameraImage | None:
        rgb = image_rgb(msg, conn.msgtype, conn.topic)
        T_wb = self.camera_track.at(stamp_ns(msg.header))
        if T_wb is None:
            return None
        K = self.K.copy()
        h, w = rgb.shape[:2]
        if (w, h) != tuple(self.info_size):
            K[:2] *= np.array([[w / self.info_size[0]], [h / self.info_size[1]]])
        return CameraImage(stamp_s(msg.header), rgb, K, T_wb @ self.T_base_camera)

    @property
    def duration_s(self) -> float:
        return float(self.odometry.ns[-1] - self.odometry.ns[0]) / 1e9 if len(self.odometry) else 0.0
