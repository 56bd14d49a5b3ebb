"""ROS bags in and out: a drive recorded as a ROS 2 bag replays through ALTER to the labels and predictions of
its sensor log bit for bit; a bag another tool wrote (ROS 1, its own topic names, an Ouster-style point layout,
compressed images, extrinsics through a tf chain) replays too; bad bags are one-line errors naming the topic."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest
from rosbags.rosbag1 import Writer as Writer1
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.spatial.transform import Rotation

from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.log import LogError, SensorLog
from alter.ros_bag import BagLog, BagOptions, BagTopics, bag_topics
from scenarios.cli import main
from scenarios.replay import ReplaySettings, replay
from sim.drive import DriveSpec
from sim.recording import record_drive
from sim.sensors.camera import CameraSpec
from sim.vehicle.driver import DriverSpec

SECONDS = 9.0
SPEC = DriveSpec(camera_hz=2.0, camera=CameraSpec(native_width=256, native_height=192, width=256, height=192),
                 driver=DriverSpec(target_speed_mps=8.0), seed=4)
OURS = BagTopics("/velodyne_points", "/camera/image_raw", "/odom")


@pytest.fixture(scope="module")
def log_and_bag(small_world, tmp_path_factory):
    root = tmp_path_factory.mktemp("drive")
    log, bag = record_drive(small_world, SPEC, SECONDS, root / "log", bag=root / "bag")
    return SensorLog(log), bag


@pytest.fixture(scope="module")
def native(log_and_bag, tmp_path_factory):
    """The drive's sensor log replayed once, for every comparison of the module: (directory, summary)."""
    out = tmp_path_factory.mktemp("native") / "replay"
    return out, _replayed(log_and_bag[0], out)


def _replayed(source, out, steps: int = 5):
    out.mkdir()
    return replay(source, out, ReplaySettings(steps_per_cycle=steps))


def test_bag_holds_the_standard_topics(log_and_bag):
    log, bag = log_and_bag
    topics = bag_topics(bag)
    n_img, n_sweeps, n_odom = len(log.camera["t"]), len(log.lidar["t_end"]), len(log.odometry["t"])
    assert topics == {"/camera/camera_info": n_img, "/camera/image_raw": n_img, "/odom": n_odom,
                      "/tf": n_odom + n_img, "/tf_static": 1, "/velodyne_points": n_sweeps}
    b = BagLog(bag, OURS)
    assert (b.lidar_frame, b.camera_frame, b.base_frame, b.world_frame) == ("velodyne", "camera_optical",
                                                                            "base_link", "odom")
    assert np.allclose(b.T_base_lidar, log.T_base_lidar, atol=1e-12) and b.sweep_period_s == pytest.approx(0.1)


def test_bag_streams_what_the_log_does(log_and_bag):
    log, bag = log_and_bag
    pairs = list(zip(log.messages(), BagLog(bag, OURS).messages(), strict=True))
    for a, b in pairs:
        assert type(a) is type(b)
        if isinstance(a, PoseStamped):
            assert a.t == b.t and np.allclose(a.pose_base_in_world, b.pose_base_in_world, atol=1e-12)
        elif isinstance(a, LidarSweep):
            assert (a.t_start, a.t_end) == pytest.approx((b.t_start, b.t_end), abs=1e-12)
            assert np.array_equal(a.points_lidar, b.points_lidar) and np.array_equal(a.time_offset_s, b.time_offset_s)
        else:
            assert a.t == b.t and np.array_equal(a.image, b.image) and np.allclose(a.K, b.K, atol=1e-12)
            assert np.allclose(a.pose_camera_in_world, b.pose_camera_in_world, atol=1e-12)
    assert sum(isinstance(a, CameraImage) for a, _ in pairs) == round(SECONDS * SPEC.camera_hz)


def test_bag_replays_to_the_logs_labels_and_predictions_bit_for_bit(log_and_bag, native, tmp_path):
    (native_dir, a), bag = native, log_and_bag[1]
    b = _replayed(BagLog(bag, OURS), tmp_path / "bag")
    assert a["frames"] == b["frames"] and a["labels"] == b["labels"] and len(a["labels"]) >= 6
    for sub, n in (("labels", len(a["labels"])), ("predictions", len(a["frames"]))):
        for i in range(n):
            x, y = (np.load(d / sub / f"{i:06d}.npz")["cost"] for d in (native_dir, tmp_path / "bag"))
            assert np.array_equal(x, y, equal_nan=True), (sub, i)
    last = np.load(tmp_path / "bag" / "labels" / f"{len(a['labels']) - 1:06d}.npz")["cost"]
    assert np.isfinite(last).mean() > 0.05


# --- a bag from another tool ---------------------------------------------------------------------------------

OUSTER = (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 16, 7), ("t", 20, 6), ("reflectivity", 24, 4),
          ("ring", 26, 4), ("ambient", 28, 4), ("range", 32, 6))
"""An Ouster driver's point layout (48-byte points, padding included): ``t`` is nanoseconds after the stamp."""


VELODYNE_END = (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("intensity", 12, 7), ("ring", 16, 4), ("time", 18, 7))
"""velodyne_pointcloud's layout as its ROS 1 driver stamps it: the stamp at the last packet, ``time`` in seconds
from the first firing."""


def _cloud_record(m: LidarSweep, stamp_end: bool) -> tuple[np.ndarray, tuple, int]:
    layout, step = (VELODYNE_END, 22) if stamp_end else (OUSTER, 48)
    formats = {7: "<f4", 6: "<u4", 4: "<u2"}
    rec = np.zeros(len(m.points_lidar), np.dtype({"names": [f[0] for f in layout], "offsets": [f[1] for f in layout],
                                                   "formats": [formats[f[2]] for f in layout], "itemsize": step}))
    for i, a in enumerate("xyz"):
        rec[a] = m.points_lidar[:, i]
    if stamp_end:
        rec["time"] = m.time_offset_s
    else:
        rec["t"] = np.round(m.time_offset_s.astype(np.float64) * 1e9)
    return rec, layout, step


def _write_foreign_bag(log: SensorLog, path, extrinsics_on_tf: bool = True, epoch: float = 0.0,
                       utm: tuple = (0.0, 0.0, 0.0), stamp_end: bool = False, odometry_from_s: float = 0.0) -> None:
    """The log as a ROS 1 bag with another tool's names and layouts: what a real vehicle's bag looks like;
    optionally with wall-clock stamps (``epoch`` s added), UTM-sized positions, clouds stamped at their end and
    odometry that starts late (clouds before it)."""
    store = get_typestore(Stores.ROS1_NOETIC)
    store.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
    T = store.types

    def header(t, frame, seq=0):
        n = round((t + epoch) * 1e9)
        return T["std_msgs/msg/Header"](seq=seq, stamp=T["builtin_interfaces/msg/Time"](sec=n // 10**9,
                                                                                       nanosec=n % 10**9),
                                        frame_id=frame)

    def tf(parent, child, M):
        q = Rotation.from_matrix(M[:3, :3]).as_quat()
        return T["geometry_msgs/msg/TransformStamped"](
            header=header(0.0, parent), child_frame_id=child, transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=M[0, 3], y=M[1, 3], z=M[2, 3]),
                rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))

    k = int(np.flatnonzero(np.isin(log.odometry["t"], log.camera["t"]))[0])
    T_base_camera = np.linalg.inv(log.odometry["T_world_base"][k]) @ log.camera["T_world_camera"][
        int(np.flatnonzero(log.camera["t"] == log.odometry["t"][k])[0])]
    mount = np.eye(4)
    mount[:3, 3] = [0.1, 0.0, 0.5]
    with Writer1(path) as w:
        c = {"pc": w.add_connection("/os1/points", "sensor_msgs/msg/PointCloud2", typestore=store),
             "img": w.add_connection("/cam_front/image_raw/compressed", "sensor_msgs/msg/CompressedImage",
                                     typestore=store),
             "info": w.add_connection("/cam_front/camera_info", "sensor_msgs/msg/CameraInfo", typestore=store),
             "odom": w.add_connection("/ins/odometry", "nav_msgs/msg/Odometry", typestore=store),
             "tf": w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=store)}

        def put(key, t, msg):
            w.write(c[key], round((t + epoch) * 1e9), store.serialize_ros1(msg, msg.__msgtype__))

        statics = [tf("base_link", "cam_front", T_base_camera)]
        if extrinsics_on_tf:
            statics += [tf("base_link", "sensor_mount", mount), tf("sensor_mount", "os1",
                                                                   np.linalg.inv(mount) @ log.T_base_lidar)]
        put("tf", log.odometry["t"][0], T["tf2_msgs/msg/TFMessage"](transforms=statics))
        for m in log.messages():
            if isinstance(m, PoseStamped):
                if m.t < odometry_from_s:
                    continue
                M = m.pose_base_in_world.copy()
                M[:3, 3] += utm
                q = Rotation.from_matrix(M[:3, :3]).as_quat()
                point, quat, vec = (T[f"geometry_msgs/msg/{k}"] for k in ("Point", "Quaternion", "Vector3"))
                pose = T["geometry_msgs/msg/Pose"](position=point(x=M[0, 3], y=M[1, 3], z=M[2, 3]),
                                                   orientation=quat(x=q[0], y=q[1], z=q[2], w=q[3]))
                twist = T["geometry_msgs/msg/Twist"](linear=vec(x=0, y=0, z=0), angular=vec(x=0, y=0, z=0))
                put("odom", m.t, T["nav_msgs/msg/Odometry"](
                    header=header(m.t, "map"), child_frame_id="base_link",
                    pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                    twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=np.zeros(36))))
            elif isinstance(m, LidarSweep):
                rec, layout, step = _cloud_record(m, stamp_end)
                fields = [T["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=d, count=1) for n, o, d in layout]
                stamp = m.t_start + float(m.time_offset_s.max()) if stamp_end else m.t_start
                put("pc", m.t_end, T["sensor_msgs/msg/PointCloud2"](
                    header=header(stamp, "os1"), height=1, width=len(rec), fields=fields, is_bigendian=False,
                    point_step=step, row_step=step * len(rec), data=rec.view(np.uint8).reshape(-1), is_dense=True))
            else:
                K = m.K.copy()
                K[:2, 2] -= 0.5
                info = T["sensor_msgs/msg/CameraInfo"](
                    header=header(m.t, "cam_front"), height=m.image.shape[0], width=m.image.shape[1],
                    distortion_model="plumb_bob", D=np.zeros(5), K=K.reshape(-1), R=np.eye(3).reshape(-1),
                    P=np.hstack([K, np.zeros((3, 1))]).reshape(-1), binning_x=0, binning_y=0,
                    roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                              do_rectify=False))
                put("info", m.t, info)
                ok, jpg = cv2.imencode(".jpg", m.image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])
                put("img", m.t, T["sensor_msgs/msg/CompressedImage"](header=header(m.t, "cam_front"), format="jpeg",
                                                                     data=jpg.reshape(-1)))


FOREIGN = ["--lidar", "/os1/points", "--camera", "/cam_front/image_raw/compressed", "--odom", "/ins/odometry"]


def test_a_ros1_bag_from_another_tool_replays(log_and_bag, native, tmp_path, capsys):
    log, (native_dir, native) = log_and_bag[0], native
    _write_foreign_bag(log, tmp_path / "drive.bag")
    assert main(["replay", str(tmp_path / "drive.bag"), "--out", str(tmp_path / "out"), "--quiet",
                 "--steps", "5"] + FOREIGN) == 0
    summary = json.loads((tmp_path / "out" / "replay.json").read_text())
    assert [f["t"] for f in summary["frames"]] == [f["t"] for f in native["frames"]]
    assert len(summary["labels"]) == len(native["labels"]) >= 6
    for i in range(len(native["labels"])):  # the same geometry (ns point times, a tf chain): the same labels
        x, y = (np.load(d / "labels" / f"{i:06d}.npz")["cost"] for d in (tmp_path / "out", native_dir))
        both = np.isfinite(x) & np.isfinite(y)
        assert (np.isfinite(x) == np.isfinite(y)).mean() > 0.999 and np.abs(x[both] - y[both]).max() < 1e-3
    assert "LiDAR served 100.0% of the frames" in (tmp_path / "out" / "report.md").read_text()  # 9 s: no head yet
    for name in ("source_over_time.png", "samples.png"):
        assert cv2.imread(str(tmp_path / "out" / name)).std() > 10


def test_a_bag_with_wall_clock_stamps_utm_positions_and_end_stamped_clouds_replays(log_and_bag, native, tmp_path):
    """Stamps near 1.7e9 s, positions 5,000 km from the origin, clouds stamped at their last firing (told from
    their arrival) and odometry that starts after the first clouds: the labels are the native log's, but for the
    two sweeps left out and float rounding (the world is moved near the origin by whole 10 m)."""
    log, _ = log_and_bag
    _write_foreign_bag(log, tmp_path / "field.bag", epoch=1.7e9, utm=(500_000.0, 5_400_000.0, 300.0),
                       stamp_end=True, odometry_from_s=0.25)
    bag = BagLog(tmp_path / "field.bag", BagTopics(*FOREIGN[1::2]))
    assert bag.cloud_stamp == "end" and np.linalg.norm(bag.origin) > 5e6
    (native_dir, native), field = native, _replayed(bag, tmp_path / "field")
    # a cloud stamped at its last firing that returned ends a little before the sweep: the last image's label,
    # due exactly at the last sweep's end in the native log, may not be due yet in the field bag's
    assert field["dropped"]["lidar"] == 2 and len(native["labels"]) - 1 <= len(field["labels"]) <= len(
        native["labels"]) and len(field["labels"]) >= 6
    agree = []
    for i in range(len(field["labels"])):
        x, y = (np.load(d / "labels" / f"{i:06d}.npz")["cost"] for d in (tmp_path / "field", native_dir))
        agree.append(np.mean((np.isfinite(x) == np.isfinite(y)) & ~(np.abs(np.nan_to_num(x - y)) > 1.0)))
    assert np.mean(agree) > 0.99, agree


def test_bad_bags_are_one_line_errors_naming_the_topic(log_and_bag, tmp_path, capsys):
    log, bag = log_and_bag

    def error(*args) -> str:
        assert main(["replay", str(args[0]), "--out", str(tmp_path / "never"), "--quiet", *args[1:]]) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and not (tmp_path / "never").exists()
        return err

    assert "/lidar: no such topic" in error(bag, "--lidar", "/lidar") and "/velodyne_points" in error(bag, "--lidar",
                                                                                                      "/lidar")
    assert "/camera/image_raw: of type sensor_msgs/msg/Image, expected sensor_msgs/msg/PointCloud2" in error(
        bag, "--lidar", "/camera/image_raw")
    assert "/front/camera_info: no such topic" in error(bag, "--camera-info", "/front/camera_info")
    _write_foreign_bag(log, tmp_path / "no_tf.bag", extrinsics_on_tf=False)
    err = error(tmp_path / "no_tf.bag", *FOREIGN)
    assert "/os1/points: no transform from base_link to its frame 'os1'" in err and "--extrinsics" in err
    assert "no such bag" in error(tmp_path / "missing.bag")
    (tmp_path / "junk.bag").write_bytes(b"not a bag at all")
    assert "not a readable bag" in error(tmp_path / "junk.bag")
    with pytest.raises(LogError, match="expected auto, start or end"):
        BagLog(bag, OURS, BagOptions(cloud_stamp="middle"))
    assert main(["replay", str(bag), "--out", str(bag / "replay"), "--quiet"]) == 2  # never inside the input
    assert "lies inside the replayed" in capsys.readouterr().err
    (tmp_path / "ext.yaml").write_text("T_base_lidar: [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n")
    assert "not a rigid motion" in error(bag, "--extrinsics", str(tmp_path / "ext.yaml"))


@pytest.mark.slow
def test_online_learning_on_a_bag_equals_the_log_bit_for_bit(small_world, tmp_path):
    """Long enough for a head to be trained and published: its predictions too are equal on both paths."""
    log, bag = record_drive(small_world, SPEC, 34.0, tmp_path / "log", bag=tmp_path / "bag")
    a, b = _replayed(SensorLog(log), tmp_path / "r_log", 30), _replayed(BagLog(bag, OURS), tmp_path / "r_bag", 30)
    assert a["cycles"] == b["cycles"] and len(a["cycles"]) >= 2 and a["frames"] == b["frames"]
    served = [i for i, f in enumerate(a["frames"]) if f["source"].startswith("head")]
    assert served, "no frame was served by a head"
    for i in served:
        x, y = (np.load(tmp_path / k / "predictions" / f"{i:06d}.npz")["cost"] for k in ("r_log", "r_bag"))
        assert np.array_equal(x, y, equal_nan=True)


def test_a_bag_that_fails_to_finish_leaves_neither_output(small_world, tmp_path, monkeypatch):
    """The log and the bag are put in place together: a bag whose index cannot be written leaves no log."""
    from sim import ros_bag

    def broken(self):
        raise OSError("disk full")

    monkeypatch.setattr(ros_bag.BagWriter, "finish", broken)
    with pytest.raises(OSError, match="disk full"):
        record_drive(small_world, SPEC, 1.0, tmp_path / "log", bag=tmp_path / "bag")
    assert sorted(p.name for p in tmp_path.iterdir()) == []
