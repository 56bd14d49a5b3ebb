"""Decoding standard ROS messages (as ``rosbags`` deserialises them, ROS 1 or ROS 2) into arrays: point clouds
with their per-point times, images, camera intrinsics and poses. Each decoder refuses what it cannot read with
a one-line ``LogError`` naming the topic; nothing here knows which tool recorded the bag."""

from __future__ import annotations

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from alter.log_checks import LogError

POINT_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
"""sensor_msgs/PointField datatype -> numpy type code."""
TIME_FIELDS = ("time", "t", "timestamp", "time_stamp", "offset_time", "ts", "time_offset")
"""Per-point time field names drivers use (Velodyne, Ouster, Hesai, Livox, ...), tried in this order."""
MAX_POINTS = 2_000_000
MAX_IMAGE_SIDE = 4096
ENCODINGS = {"rgb8": (3, None), "bgr8": (3, cv2.COLOR_BGR2RGB), "rgba8": (4, cv2.COLOR_RGBA2RGB),
             "bgra8": (4, cv2.COLOR_BGRA2RGB), "mono8": (1, cv2.COLOR_GRAY2RGB)}
"""Image encodings read (channels, OpenCV conversion to RGB)."""


def stamp_ns(header) -> int:
    """A message header's stamp in integer nanoseconds (ROS 1 ``nsec`` or ROS 2 ``nanosec``)."""
    st = header.stamp
    return int(st.sec) * 10**9 + int(getattr(st, "nanosec", getattr(st, "nsec", 0)))


def stamp_s(header) -> float:
    """The stamp in seconds, as the nearest float to its nanoseconds (a simulator clock on whole nanoseconds
    reads back exactly)."""
    return stamp_ns(header) / 1e9


def pose_matrix(position, orientation) -> np.ndarray:
    """A geometry_msgs position (or translation) and quaternion as a 4x4 transform."""
    T = np.eye(4)
    q = np.array([orientation.x, orientation.y, orientation.z, orientation.w], float)
    if not np.all(np.isfinite(q)) or np.linalg.norm(q) < 1e-9:
        raise ValueError(f"not a rotation: quaternion {q.tolist()}")
    T[:3, :3] = Rotation.from_quat(q).as_matrix()
    T[:3, 3] = [position.x, position.y, position.z]
    if not np.all(np.isfinite(T)):
        raise ValueError(f"not a finite position: {T[:3, 3].tolist()}")
    return T


def cloud_arrays(msg, topic: str) -> tuple[np.ndarray, np.ndarray | None, str | None]:
    """A PointCloud2's points (N,3) float32 in its frame (NaN points dropped), their raw per-point times
    (float64, in the field's own unit) and that field's name (None: the cloud has no time field)."""
    names = {f.name: f for f in msg.fields}
    missing = [a for a in "xyz" if a not in names]
    if missing:
        raise LogError(f"{topic}: PointCloud2 without field(s) {', '.join(missing)} (has: {', '.join(names)})")
    n = int(msg.width) * int(msg.height)
    if n > MAX_POINTS:
        raise LogError(f"{topic}: a cloud of {n} points, more than the {MAX_POINTS} read")
    time_name = next((k for k in TIME_FIELDS if k in names), None)
    wanted = ["x", "y", "z"] + ([time_name] if time_name else [])
    endian = ">" if msg.is_bigendian else "<"
    for k in wanted:
        f = names[k]
        if f.datatype not in POINT_TYPES:
            raise LogError(f"{topic}: field {k} has datatype {f.datatype}, not a number type")
        if f.offset + np.dtype(POINT_TYPES[f.datatype]).itemsize > msg.point_step:
            raise LogError(f"{topic}: field {k} at byte {f.offset} lies past the point step {msg.point_step}")
    dtype = np.dtype({"names": wanted, "offsets": [names[k].offset for k in wanted],
                      "formats": [endian + POINT_TYPES[names[k].datatype] for k in wanted],
                      "itemsize": int(msg.point_step)})
    data = np.asarray(msg.data, np.uint8)
    row = int(msg.width) * int(msg.point_step)
    if int(msg.row_step) < row or len(data) < int(msg.row_step) * (int(msg.height) - 1) + row:
        raise LogError(f"{topic}: cloud data of {len(data)} bytes is short for {msg.height} rows of "
                       f"{msg.width} points of {msg.point_step} bytes (row_step {msg.row_step})")
    if n == 0:
        return np.zeros((0, 3), np.float32), None if time_name is None else np.zeros(0), time_name
    rows = data[:int(msg.row_step) * int(msg.height)].reshape(int(msg.height), -1)[:, :row]
    rec = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    xyz = np.stack([rec[a].astype(np.float32) for a in "xyz"], axis=1)
    keep = np.isfinite(xyz).all(axis=1)
    times = None if time_name is None else rec[time_name].astype(np.float64)[keep]
    return xyz[keep], times, time_name


def sweep_times(stamp: float, raw: np.ndarray | None, field: str | None, datatype: int | None, stamp_at: str,
                period_s: float, topic: str) -> tuple[float, float, np.ndarray]:
    """(t_start, t_end, offsets from t_start (N,) float32, all >= 0) of a sweep from its header stamp and raw
    per-point times. Raw times are absolute when they lie near the stamp (seconds, or nanoseconds for integer
    fields; within an hour), else relative to the stamp (seconds for float fields, nanoseconds for integer
    ones). ``stamp_at``: whether the stamp marks the sweep's first firing ("start") or its last ("end");
    ``period_s``: one revolution. A sweep spans at least one period."""
    if raw is None or len(raw) == 0:
        t0 = stamp if stamp_at == "start" else stamp - period_s
        return t0, t0 + period_s, np.zeros(0 if raw is None else len(raw), np.float32)
    integer = datatype in (1, 2, 3, 4, 5, 6)
    scale = 1e-9 if integer or float(np.max(np.abs(raw))) > 1e15 else 1.0
    absolute = abs(float(np.median(raw)) * scale - stamp) < 3600.0 and abs(stamp) > 3600.0
    rel = raw * scale - stamp if absolute else raw * scale
    if not np.all(np.isfinite(rel)):
        raise LogError(f"{topic}: per-point field {field} holds non-finite times")
    lo = float(rel.min())
    offsets = rel - lo if lo else rel
    span = float(offsets.max())
    if span > max(2.0, 1.5 * period_s):
        raise LogError(f"{topic}: per-point times of field {field} span {span:.3g} s in one sweep (expected "
                       f"about one revolution, {period_s:.3g} s); is the field in another unit?")
    if stamp_at == "end" and lo >= 0:  # times count from the first firing, the stamp is the last one
        t_start = stamp - (span if span > 0.5 * period_s else period_s)
    else:  # times relative to the stamp, wherever it lies in the sweep
        t_start = stamp + lo
    return t_start, t_start + max(period_s, span), offsets.astype(np.float32)


def image_rgb(msg, msgtype: str, topic: str) -> np.ndarray:
    """An Image or CompressedImage as RGB (H,W,3) uint8."""
    if msgtype.endswith("CompressedImage"):
        rgb = cv2.imdecode(np.asarray(msg.data, np.uint8), cv2.IMREAD_COLOR)
        if rgb is None:
            raise LogError(f"{topic}: a CompressedImage ({msg.format or 'no format'}) that does not decode")
        rgb = cv2.cvtColor(rgb, cv2.COLOR_BGR2RGB)
    else:
        enc = msg.encoding.lower()
        if enc not in ENCODINGS:
            raise LogError(f"{topic}: image encoding '{msg.encoding}' not read (read: {', '.join(ENCODINGS)})")
        ch, conv = ENCODINGS[enc]
        h, w, step = int(msg.height), int(msg.width), int(msg.step)
        data = np.asarray(msg.data, np.uint8)
        if step < w * ch or len(data) < step * h:
            raise LogError(f"{topic}: {w}x{h} {enc} image with step {step} and {len(data)} bytes of data")
        rgb = data[:step * h].reshape(h, step)[:, :w * ch].reshape(h, w, ch)
        rgb = rgb.copy() if conv is None else cv2.cvtColor(np.ascontiguousarray(rgb), conv)
    h, w = rgb.shape[:2]
    if not (0 < w <= MAX_IMAGE_SIDE and 0 < h <= MAX_IMAGE_SIDE):
        raise LogError(f"{topic}: image of {w}x{h} pixels, expected 1..{MAX_IMAGE_SIDE} on each side")
    return rgb


def intrinsics(info, topic: str, rectified: bool = False) -> tuple[np.ndarray, int, int]:
    """CameraInfo's intrinsics in our convention (pixel u spans [u, u+1), so the principal point moves by +0.5)
    and the image size (width, height) it was calibrated for: K for raw images without distortion, P's left
    3x3 for ``rectified`` ones (image_proc's ``image_rect``, whose D describes the raw image)."""
    if not (int(info.width) > 0 and int(info.height) > 0):
        raise LogError(f"{topic}: CameraInfo of {info.width}x{info.height} pixels")
    if rectified:
        K = np.asarray(getattr(info, "p", getattr(info, "P", None)), float).reshape(3, 4)[:, :3].copy()
    else:
        K = np.asarray(getattr(info, "k", getattr(info, "K", None)), float).reshape(3, 3).copy()
    if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0 or not np.allclose(K[2], [0, 0, 1]):
        raise LogError(f"{topic}: CameraInfo {'P' if rectified else 'K'} {K.reshape(-1).tolist()} is not a "
                       "pinhole matrix")
    d = np.asarray(getattr(info, "d", getattr(info, "D", [])), float)
    if not rectified and len(d) and np.any(np.abs(d) > 1e-6):
        raise LogError(f"{topic}: distorted images (D = {d.tolist()}) are not read; name the rectified image "
                       "topic (image_proc's image_rect) and pass --rectified")
    K[:2, 2] += 0.5
    return K, int(info.width), int(info.height)
