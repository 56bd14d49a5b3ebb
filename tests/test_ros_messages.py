"""Decoding standard ROS messages into arrays, on messages built here as drivers lay them out: organized and
big-endian clouds with row padding, per-point times in the conventions drivers use, images, intrinsics."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.typesys import Stores, get_typestore

from alter.log_checks import LogError
from alter.ros_bag import BagTopics
from alter.ros_messages import cloud_arrays, image_rgb, intrinsics, sweep_times

T = get_typestore(Stores.ROS2_HUMBLE).types


def _cloud(points: np.ndarray, times: np.ndarray | None, big: bool = False, height: int = 1, pad: int = 0,
           time_type: int = 7):
    """A PointCloud2 of float32 x, y, z (and a time field of ``time_type``), ``height`` rows, ``pad`` bytes of
    padding after each row."""
    e = ">" if big else "<"
    names, formats = ["x", "y", "z"], [e + "f4"] * 3
    if times is not None:
        names.append("time")
        formats.append(e + {7: "f4", 6: "u4", 8: "f8"}[time_type])
    step = 4 * 3 + (0 if times is None else np.dtype(formats[-1]).itemsize) + 2  # 2 bytes of a field we skip
    offsets = [0, 4, 8] + ([12] if times is not None else [])
    rec = np.zeros(len(points), np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": step}))
    for i, a in enumerate("xyz"):
        rec[a] = points[:, i]
    if times is not None:
        rec["time"] = times
    width = len(points) // height
    rows = rec.view(np.uint8).reshape(height, width * step)
    data = np.hstack([rows, np.zeros((height, pad), np.uint8)]).reshape(-1)
    fields = [T["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=7 if n != "time" else time_type, count=1)
              for n, o in zip(names, offsets, strict=True)]
    header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=10, nanosec=0), frame_id="l")
    return T["sensor_msgs/msg/PointCloud2"](header=header, height=height, width=width, fields=fields,
                                            is_bigendian=big, point_step=step, row_step=width * step + pad,
                                            data=data, is_dense=False)


def test_organized_big_endian_padded_clouds_decode_and_nan_points_drop():
    pts = np.arange(24, dtype=np.float32).reshape(8, 3)
    pts[5] = np.nan
    xyz, t, name = cloud_arrays(_cloud(pts, np.linspace(0, 0.07, 8), big=True, height=2, pad=6), "/c")
    assert name == "time" and len(xyz) == 7 and np.array_equal(xyz, np.delete(pts, 5, axis=0))
    assert np.allclose(t, np.delete(np.linspace(0, 0.07, 8), 5), atol=1e-7)


def test_a_cloud_missing_xyz_or_short_data_is_refused_naming_the_topic():
    msg = _cloud(np.zeros((4, 3), np.float32), None)
    msg.fields = msg.fields[:2]
    with pytest.raises(LogError, match="/c: PointCloud2 without field"):
        cloud_arrays(msg, "/c")
    short = _cloud(np.zeros((4, 3), np.float32), None)
    short.data = short.data[:10]
    with pytest.raises(LogError, match="/c: cloud data of 10 bytes is short"):
        cloud_arrays(short, "/c")


@pytest.mark.parametrize(("raw", "datatype", "stamp", "stamp_at", "want_start"), [
    (np.array([0.0, 0.05, 0.0999]), 7, 10.0, "start", 10.0),        # seconds after a start stamp (ours, LIO-SAM)
    (np.array([0, 50_000_000, 99_900_000]), 6, 10.0, "start", 10.0),  # Ouster: uint32 ns after the stamp
    (np.array([-0.0999, -0.05, 0.0]), 7, 10.0, "end", 9.9001),     # seconds before an end stamp
    (np.array([0.0, 0.05, 0.0999]), 7, 10.0, "end", 9.9001),       # velodyne ROS 1: stamp last, times from first
    (np.array([1.7e9 + 0.01, 1.7e9 + 0.06]), 8, 1.7e9, "start", 1.7e9 + 0.01),  # Hesai: absolute float64 s
])
def test_per_point_time_conventions(raw, datatype, stamp, stamp_at, want_start):
    t0, t1, offsets = sweep_times(stamp, raw, "t", datatype, stamp_at, 0.1, "/c")
    assert t0 == pytest.approx(want_start, abs=1e-6) and t1 - t0 >= 0.1 - 1e-6  # float64 at 1.7e9 s: 0.24 us
    assert offsets.min() == 0.0 and offsets.dtype == np.float32


def test_times_spanning_far_more_than_a_revolution_are_refused():
    with pytest.raises(LogError, match="span 5 s in one sweep"):
        sweep_times(10.0, np.array([0.0, 5.0]), "time", 7, "start", 0.1, "/c")


def test_images_and_intrinsics():
    bgr = T["sensor_msgs/msg/Image"](header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
        sec=0, nanosec=0), frame_id="c"), height=2, width=3, encoding="bgr8", is_bigendian=0, step=12,
        data=np.arange(24, dtype=np.uint8))
    rgb = image_rgb(bgr, "sensor_msgs/msg/Image", "/i")
    assert rgb.shape == (2, 3, 3) and rgb.flags.writeable and list(rgb[0, 0]) == [2, 1, 0]  # step 12 > 9: padding
    bgr.encoding = "bayer_rggb8"
    with pytest.raises(LogError, match="/i: image encoding 'bayer_rggb8' not read"):
        image_rgb(bgr, "sensor_msgs/msg/Image", "/i")
    info = T["sensor_msgs/msg/CameraInfo"](
        header=bgr.header, height=384, width=512, distortion_model="plumb_bob", d=np.array([0.1, 0, 0, 0, 0.0]),
        k=np.array([400.0, 0, 255.5, 0, 400, 191.5, 0, 0, 1]), r=np.eye(3).reshape(-1),
        p=np.array([380.0, 0, 250.5, 0, 0, 380, 190.5, 0, 0, 0, 1, 0]), binning_x=0, binning_y=0,
        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
    with pytest.raises(LogError, match="--rectified"):
        intrinsics(info, "/ci")
    K, w, h = intrinsics(info, "/ci", rectified=True)
    assert (w, h) == (512, 384) and K[0, 0] == 380.0 and K[0, 2] == 251.0 and K[1, 2] == 191.0  # +0.5: ours


def test_camera_info_topic_defaults_to_the_cameras_sibling():
    assert BagTopics("/l", "/cam/image_raw", "/o").info_topic() == "/cam/camera_info"
    assert BagTopics("/l", "/cam/image_raw/compressed", "/o").info_topic() == "/cam/camera_info"
    assert BagTopics("/l", "/cam/image_raw", "/o", camera_info="/x/info").info_topic() == "/x/info"
