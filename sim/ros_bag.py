"""Recording a drive as a ROS 2 bag (MCAP storage, ``rosbags``; no ROS install), with the standard messages a
vehicle's drivers publish: ``sensor_msgs/msg/PointCloud2`` laid out as a VLP-32C driver's (x, y, z, intensity,
ring, per-point time), ``sensor_msgs/msg/Image`` with ``CameraInfo``, ``nav_msgs/msg/Odometry`` and the
sensor extrinsics on ``/tf_static``. Topics, frames and fields are in docs/ros-bags.md; each message is
logged at the instant it was delivered. Written into a hidden sibling of DIR and renamed when whole."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sim.output_dir import OutputError, is_ours, publish, staging_dir
from sim.sensors.measurements import CameraFrame, FrameWithTruth, LidarScan, Measurement, OdometrySample
from sim.world.classes import Surface

TOPICS = {"lidar": "/velodyne_points", "camera": "/camera/image_raw", "camera_info": "/camera/camera_info",
          "odometry": "/odom", "tf": "/tf", "tf_static": "/tf_static"}
FRAMES = {"world": "odom", "base": "base_link", "lidar": "velodyne", "camera": "camera_optical"}
POINT_FIELDS = (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("ring", 16, 4), ("time", 18, 7))
"""(name, byte offset, PointField datatype) of a point: FLOAT32 = 7, UINT16 = 4 (velodyne_pointcloud's
PointXYZIRT); ``time`` is seconds after the header stamp, which marks the sweep's start."""
POINT_STEP = 22
REFLECTIVITY = {Surface.TRAIL: 22.0, Surface.GRASS: 45.0, Surface.TALL_GRASS: 48.0, Surface.BUSH: 42.0,
                Surface.TREE: 38.0, Surface.ROCK: 30.0, Surface.LOG: 33.0, Surface.SKY: 0.0, Surface.VEHICLE: 15.0}
"""Calibrated reflectivity (0-100, diffuse reflectance in percent at 903 nm) a VLP-32C reports per surface:
vegetation is bright in the near infrared, bare soil dark. By surface class only (no incidence angle or
noise): ALTER reads geometry, not intensity."""


def ns(t: float) -> int:
    """Seconds on the simulator's clock as integer nanoseconds (ROS time)."""
    return int(round(t * 1e9))


class BagWriter:
    """Appends measurements in arrival order as ROS 2 messages; ``finish`` closes the bag, ``publish`` puts its
    directory in place."""

    def __init__(self, out: Path, T_base_lidar: np.ndarray, T_base_camera: np.ndarray, source: dict) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        self.out = Path(out)
        if self.out.exists() and any(self.out.iterdir()) and not is_ours(self.out):
            raise OutputError(f"{self.out}: exists and was not written by alter-sim: choose another --bag")
        self.tmp = staging_dir(self.out)
        self.store = get_typestore(Stores.ROS2_HUMBLE)
        self.types = self.store.types
        try:
            self.bag = Writer(self.tmp / "rosbag2", version=9, storage_plugin=StoragePlugin.MCAP)
            for key, value in source.items():
                self.bag.set_custom_data(f"alter_sim.{key}", str(value))
            self.bag.open()
        except BaseException:
            shutil.rmtree(self.tmp, ignore_errors=True)
            raise
        msgtypes = {"lidar": "sensor_msgs/msg/PointCloud2", "camera": "sensor_msgs/msg/Image",
                    "camera_info": "sensor_msgs/msg/CameraInfo", "odometry": "nav_msgs/msg/Odometry",
                    "tf": "tf2_msgs/msg/TFMessage", "tf_static": "tf2_msgs/msg/TFMessage"}
        self.conn = {k: self.bag.add_connection(TOPICS[k], t, typestore=self.store) for k, t in msgtypes.items()}
        self.T_base_camera = np.asarray(T_base_camera, float)
        self.T_camera_base = np.linalg.inv(self.T_base_camera)
        statics = [self._transform(0.0, FRAMES["base"], FRAMES["lidar"], np.asarray(T_base_lidar, float)),
                   self._transform(0.0, FRAMES["base"], FRAMES["camera"], self.T_base_camera)]
        self._write("tf_static", 0.0, self.types["tf2_msgs/msg/TFMessage"](transforms=statics))
        self.counts = {"odometry": 0, "lidar": 0, "camera": 0}
        self._last_pose: OdometrySample | None = None

    # --- message builders -------------------------------------------------------------------------------

    def _header(self, t: float, frame: str):
        T = self.types
        n = ns(t)
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=n // 10**9, nanosec=n % 10**9),
                                        frame_id=frame)

    def _pose(self, M: np.ndarray):
        T = self.types
        q = Rotation.from_matrix(M[:3, :3]).as_quat()
        return (T["geometry_msgs/msg/Point"](x=M[0, 3], y=M[1, 3], z=M[2, 3]),
                T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))

    def _transform(self, t: float, parent: str, child: str, M: np.ndarray):
        T = self.types
        p, q = self._pose(M)
        return T["geometry_msgs/msg/TransformStamped"](
            header=self._header(t, parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](x=p.x, y=p.y, z=p.z),
                                                       rotation=q))

    def _write(self, key: str, arrival_t: float, msg) -> None:
        self.bag.write(self.conn[key], ns(arrival_t), self.store.serialize_cdr(msg, msg.__msgtype__))

    # --- measurements -----------------------------------------------------------------------------------

    def add(self, m: Measurement, arrival_t: float | None = None) -> None:
        """Log one measurement; ``arrival_t`` (s) is when it was delivered (by default its own stamp)."""
        {"odometry": self._add_pose, "lidar": self._add_sweep, "camera": self._add_frame}[m.sensor](m, arrival_t)
        self.counts[m.sensor] += 1

    def _add_pose(self, m: OdometrySample, arrival_t: float | None) -> None:
        T = self.types
        R = m.pose_base_in_world[:3, :3]
        v = R.T @ m.velocity_world  # ROS: twist in the child (base) frame
        w = np.zeros(3)
        if self._last_pose is not None and m.t > self._last_pose.t:
            dR = self._last_pose.pose_base_in_world[:3, :3].T @ R
            w = Rotation.from_matrix(dR).as_rotvec() / (m.t - self._last_pose.t)
        self._last_pose = m
        vec = T["geometry_msgs/msg/Vector3"]
        p, q = self._pose(m.pose_base_in_world)
        msg = T["nav_msgs/msg/Odometry"](
            header=self._header(m.t, FRAMES["world"]), child_frame_id=FRAMES["base"],
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=T["geometry_msgs/msg/Pose"](position=p, orientation=q),
                                                           covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=vec(x=v[0], y=v[1], z=v[2]),
                                                   angular=vec(x=w[0], y=w[1], z=w[2])),
                covariance=np.zeros(36)))
        t = m.t if arrival_t is None else arrival_t
        self._write("odometry", t, msg)
        tf = self._transform(m.t, FRAMES["world"], FRAMES["base"], m.pose_base_in_world)
        self._write("tf", t, T["tf2_msgs/msg/TFMessage"](transforms=[tf]))

    def _add_sweep(self, m: LidarScan, arrival_t: float | None) -> None:
        n = len(m.points_lidar)
        rec = np.zeros(n, np.dtype({"names": [f[0] for f in POINT_FIELDS], "offsets": [f[1] for f in POINT_FIELDS],
                                    "formats": ["<f4", "<f4", "<f4", "<f4", "<u2", "<f4"], "itemsize": POINT_STEP}))
        for axis, name in enumerate("xyz"):
            rec[name] = m.points_lidar[:, axis]
        table = np.zeros(max(REFLECTIVITY) + 1, np.float32)
        table[list(REFLECTIVITY)] = list(REFLECTIVITY.values())
        rec["intensity"] = table[m.truth_surface]
        rec["ring"], rec["time"] = m.ring, m.time_offset_s
        T = self.types
        fields = [T["sensor_msgs/msg/PointField"](name=name, offset=off, datatype=dt, count=1)
                  for name, off, dt in POINT_FIELDS]
        msg = T["sensor_msgs/msg/PointCloud2"](
            header=self._header(m.t_start, FRAMES["lidar"]), height=1, width=n, fields=fields, is_bigendian=False,
            point_step=POINT_STEP, row_step=POINT_STEP * n, data=rec.view(np.uint8).reshape(-1), is_dense=True)
        self._write("lidar", m.t_end if arrival_t is None else arrival_t, msg)

    def _add_frame(self, m: FrameWithTruth, arrival_t: float | None) -> None:
        f: CameraFrame = m.frame
        T = self.types
        h, w = f.image.shape[:2]
        t = f.t if arrival_t is None else arrival_t
        header = self._header(f.t, FRAMES["camera"])
        K = f.K.copy()
        K[:2, 2] -= 0.5  # ours: pixel u spans [u, u+1); ROS: pixel centres at integers
        P = np.hstack([K, np.zeros((3, 1))])
        info = T["sensor_msgs/msg/CameraInfo"](
            header=header, height=h, width=w, distortion_model="plumb_bob", d=np.zeros(5), k=K.reshape(-1),
            r=np.eye(3).reshape(-1), p=P.reshape(-1), binning_x=0, binning_y=0,
            roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
        # the chassis pose at the image's instant, so a tf lookup there gives the camera pose the image was taken at
        tf = self._transform(f.t, FRAMES["world"], FRAMES["base"], f.pose_camera_in_world @ self.T_camera_base)
        self._write("tf", t, T["tf2_msgs/msg/TFMessage"](transforms=[tf]))
        self._write("camera_info", t, info)
        image = T["sensor_msgs/msg/Image"](header=header, height=h, width=w, encoding="rgb8", is_bigendian=0,
                                           step=3 * w, data=np.ascontiguousarray(f.image).reshape(-1))
        self._write("camera", t, image)

    # --- closing ----------------------------------------------------------------------------------------

    def finish(self) -> None:
        """Write the bag's index and metadata into the staging directory (nothing is in place yet)."""
        self.bag.close()
        inner = self.tmp / "rosbag2"
        for f in inner.iterdir():
            f.rename(self.tmp / f.name)
        inner.rmdir()

    def publish(self) -> Path:
        """Move the finished bag into place; returns its directory."""
        publish(self.tmp, self.out)
        return self.out

    def abort(self) -> None:
        try:
            self.bag.close()
        except Exception:  # noqa: BLE001 - the bag is being thrown away
            pass
        shutil.rmtree(self.tmp, ignore_errors=True)
