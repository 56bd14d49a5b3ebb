"""A broken or hostile sensor log is refused by ``SensorLog`` with a one-line ``LogError`` naming the file and
the field, never with another exception and never with a big allocation: one test per way a log was found to
break the reader, then random damage to every file of a real recording (property-based, under a memory cap)."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from alter.log import LogError, SensorLog
from sim.drive import DriveSpec
from sim.recording import record_drive
from sim.sensors.camera import CameraSpec
from sim.vehicle.driver import DriverSpec
from tests.memory_cap import memory_cap

SPEC = DriveSpec(camera_hz=4.0, camera=CameraSpec(native_width=64, native_height=48, width=64, height=48),
                 driver=DriverSpec(target_speed_mps=8.0), truth=False, seed=4)
"""One simulated second: 100 poses, 10 sweeps, 4 images."""


@pytest.fixture(scope="module")
def recorded(small_world, tmp_path_factory) -> Path:
    return record_drive(small_world, SPEC, 1.0, tmp_path_factory.mktemp("logs") / "forest")[0]


@pytest.fixture
def log_dir(recorded, tmp_path) -> Path:
    """A fresh copy of the recorded log, to break."""
    return Path(shutil.copytree(recorded, tmp_path / "log"))


def refused(call, file: Path, *needles: str) -> str:
    """``call()`` raises a one-line LogError naming ``file`` and holding each needle; returns the message."""
    with pytest.raises(LogError) as info:
        call()
    msg = str(info.value)
    assert "\n" not in msg and str(file) in msg, msg
    for needle in needles:
        assert needle in msg, msg
    return msg


def edit_meta(log: Path, **changes) -> Path:
    meta = json.loads((log / "log.json").read_text())
    meta.update(changes)
    (log / "log.json").write_text(json.dumps(meta))
    return log / "log.json"


def edit_npz(path: Path, **changes) -> Path:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(changes)
    np.savez(path, **arrays)
    return path


def test_the_recorded_log_reads_in_full(log_dir):
    log = SensorLog(log_dir)
    log.check_files()
    kinds = [type(m).__name__ for m in log.messages()]
    assert kinds.count("PoseStamped") == 100 and kinds.count("LidarSweep") == 10 and kinds.count("CameraImage") == 4


def test_opening_a_log_loads_no_torch():
    code = "import sys, alter.log; print(sorted({'torch', 'open3d'} & set(sys.modules)))"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout.strip() == "[]"


@pytest.mark.parametrize("text, needle", [
    ("[1, 2]", "must hold a JSON object, got a JSON array of 2"),
    ("[" * 100_000, "nested too deeply"),
    ('{"format": "alter-sensor-log", "version": 1, "T_base_lidar": 1' + "0" * 5000 + "}", "not valid JSON"),
])
def test_log_json_that_is_no_object_is_refused(log_dir, text, needle):
    (log_dir / "log.json").write_text(text)
    refused(lambda: SensorLog(log_dir), log_dir / "log.json", needle)


def test_binary_and_oversized_log_json_are_refused(log_dir):
    meta = log_dir / "log.json"
    meta.write_bytes(bytes(range(128, 256)) * 4)
    refused(lambda: SensorLog(log_dir), meta, "not UTF-8 text")
    with meta.open("r+b") as f:
        f.truncate(17 * 2**20)  # sparse: the size is refused before anything is read
    refused(lambda: SensorLog(log_dir), meta, "17825792 bytes, more than the 16777216")


def test_missing_or_broken_T_base_lidar_is_refused(log_dir):
    meta = json.loads((log_dir / "log.json").read_text())
    del meta["T_base_lidar"]
    (log_dir / "log.json").write_text(json.dumps(meta))
    refused(lambda: SensorLog(log_dir), log_dir / "log.json", "T_base_lidar missing")
    ragged = [[1, 0, 0, 0], [0, 1, 0], [0, 0, 1, 0], [0, 0, 0, 1]]
    path = edit_meta(log_dir, T_base_lidar=ragged)
    refused(lambda: SensorLog(log_dir), path, "T_base_lidar must be a 4x4 nested list", "row 1 is a JSON array of 3")
    path = edit_meta(log_dir, T_base_lidar=[[math.nan, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    refused(lambda: SensorLog(log_dir), path, "T_base_lidar must hold finite numbers, got nan")


@pytest.mark.parametrize("counts, needle", [
    ([100, 4, 10], "counts must be"),
    ({"odometry": 100, "camera": 4}, "counts.lidar must be an integer in 0..50000, got None"),
    ({"odometry": 100, "camera": 4, "lidar": 10**30}, "counts.lidar must be an integer"),
    ({"odometry": 100, "camera": True, "lidar": 10}, "counts.camera must be an integer"),
])
def test_bad_counts_are_refused(log_dir, counts, needle):
    refused(lambda: SensorLog(log_dir), edit_meta(log_dir, counts=counts), needle)


def test_count_mismatch_is_refused(log_dir):
    path = edit_meta(log_dir, counts={"odometry": 100, "camera": 3, "lidar": 10})
    refused(lambda: SensorLog(log_dir), log_dir / "camera.npz", "t has 4 entries, log.json counts 3")
    assert path.exists()


def test_truncated_npz_is_refused(log_dir):
    path = log_dir / "odometry.npz"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    refused(lambda: SensorLog(log_dir), path, "unreadable odometry index (BadZipFile")


def test_missing_npz_and_missing_key_are_refused(log_dir):
    path = edit_npz(log_dir / "lidar.npz")
    with np.load(path) as z:
        np.savez(path, t_start=z["t_start"], t_end=z["t_end"])
    refused(lambda: SensorLog(log_dir), path, "no array 't_arrival'")
    path.unlink()
    refused(lambda: SensorLog(log_dir), path, "unreadable lidar index (no such file)")


@pytest.mark.parametrize("key, value, needle", [
    ("t", np.float64(1.0), "t has shape (), expected (4,)"),
    ("K", np.zeros((4, 3, 4)), "K has shape (4, 3, 4), expected (4, 3, 3)"),
    ("K", np.array([None] * 4, dtype=object), "K has dtype object, expected a real number type"),
    ("t", np.arange(4) + 0j, "t has dtype complex128"),
    ("t", np.array(["0", "1", "2", "3"]), "t has dtype <U1"),
    ("t", np.array([0.0, 0.25, math.nan, 0.75]), "t[2] is not finite"),
    ("t", np.array([0.0, 0.5, 0.25, 0.75]), "t[2] = 0.25 s comes before t[1] = 0.5 s"),
    ("K", np.zeros((4, 3, 3)), "K[0] must have last row [0, 0, 1] and positive fx, fy"),
    ("T_world_camera", np.zeros((4, 4, 4)), "T_world_camera[0] must have last row [0, 0, 0, 1]"),
])
def test_bad_camera_arrays_are_refused(log_dir, key, value, needle):
    refused(lambda: SensorLog(log_dir), edit_npz(log_dir / "camera.npz", **{key: value}), needle)


def test_sweep_ending_before_it_starts_is_refused(log_dir):
    with np.load(log_dir / "lidar.npz") as z:
        t_end = z["t_end"].copy()
    t_end[3] = 0.0
    refused(lambda: SensorLog(log_dir), edit_npz(log_dir / "lidar.npz", t_end=t_end), "t_end[3] = 0.0 s is before")


def _write_member(zf: zipfile.ZipFile, key: str, header: dict, body: bytes, padding_mib: int = 0) -> None:
    with zf.open(key + ".npy", "w", force_zip64=True) as f:
        np.lib.format.write_array_header_1_0(f, header)
        f.write(body)
        for _ in range(padding_mib):
            f.write(bytes(2**20))


def test_huge_declared_arrays_are_refused_unread(log_dir):
    """A header that claims a billion entries, and a member that inflates to 64 MiB more than its header says:
    both refused from the zip's and the header's numbers, before anything is allocated."""
    path = log_dir / "lidar.npz"
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    for shape, padding, needle in (((10**9,), 0, "t_start has 1000000000 entries, log.json counts 10"),
                                   ((10,), 64, "t_start holds 67109")):
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            _write_member(zf, "t_start", {"descr": "<f8", "fortran_order": False, "shape": shape},
                          arrays["t_start"].tobytes(), padding)
            for key in ("t_end", "t_arrival"):
                with zf.open(key + ".npy", "w") as f:
                    np.lib.format.write_array(f, arrays[key])
        with memory_cap(64 * 2**20):
            refused(lambda: SensorLog(log_dir), path, needle)


def test_missing_or_broken_sweep_is_refused_when_read(log_dir):
    log = SensorLog(log_dir)
    (log_dir / "sweeps" / "000003.npz").unlink()
    refused(log.check_files, log_dir / "sweeps" / "000003.npz", "missing or not a regular file (1 of 10 sweeps)")
    refused(lambda: list(log.messages()), log_dir / "sweeps" / "000003.npz", "unreadable sweep (no such file)")
    path = log_dir / "sweeps" / "000004.npz"
    with np.load(path) as z:
        np.savez(path, points_lidar=z["points_lidar"], time_offset_s=z["time_offset_s"][:-1])
    refused(lambda: log.sweep(4), path, "time_offset_s has")
    np.savez(path, points_lidar=np.full((5, 3), np.inf, np.float32), time_offset_s=np.zeros(5, np.float32))
    refused(lambda: log.sweep(4), path, "points_lidar[0] is not finite")
    np.savez(path, points_lidar=np.zeros((5, 2), np.float32), time_offset_s=np.zeros(5, np.float32))
    refused(lambda: log.sweep(4), path, "points_lidar has shape (5, 2), expected (N, 3)")


def test_bad_images_are_refused_when_read(log_dir):
    log = SensorLog(log_dir)
    path = log_dir / "images" / "000001.png"
    data = bytearray(path.read_bytes())
    data[40:60] = bytes(20)
    path.write_bytes(bytes(data))
    refused(lambda: list(log.messages()), path, "does not decode as a 64x48 colour PNG")
    path.write_bytes(b"GIF89a" + bytes(40))
    refused(lambda: log.image(1), path, "not a PNG image")
    data[16:24] = (100_000).to_bytes(4, "big") * 2  # a decompression bomb's header: 10^10 pixels
    path.write_bytes(bytes(data))
    refused(lambda: log.image(1), path, "PNG of 100000x100000 pixels, expected 1..4096")
    path.unlink()
    refused(lambda: log.image(1), path, "missing or unreadable image")


# --- random damage ------------------------------------------------------------------------------------------

JSON_PATHS = [("format",), ("version",), ("T_base_lidar",), ("T_base_lidar", 1), ("T_base_lidar", 3, 3),
              ("T_base_lidar", 0, 3), ("counts",), ("counts", "odometry"), ("counts", "camera"), ("counts", "lidar"),
              ("source",)]
JUNK = st.one_of(st.text(max_size=6), st.floats(allow_nan=True, allow_infinity=True), st.none(), st.booleans(),
                 st.integers(-2**70, 2**70), st.just(10**30), st.integers(0, 200),
                 st.lists(st.integers(-2, 2), max_size=5),
                 st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
                 st.just([[1, 0, 0, 0]] * 4), st.just([[0.0] * 4] * 3 + [[0, 0, 0, 1]]))
NPZ_KEYS = {"odometry.npz": ("t", "T_world_base", "velocity_world"), "camera.npz": ("t", "K", "T_world_camera"),
            "lidar.npz": ("t_start", "t_end", "t_arrival"), "sweeps/000002.npz": ("points_lidar", "time_offset_s")}
ARRAYS = st.one_of(
    st.builds(lambda n, v: np.full((n,), v), st.sampled_from([0, 1, 4, 10, 100]), st.floats(allow_nan=True)),
    st.builds(lambda shape: np.zeros(shape), st.lists(st.sampled_from([0, 1, 3, 4, 10, 100]), max_size=3)
              .map(tuple)),
    st.sampled_from([np.arange(4, dtype=np.uint8), np.array([True] * 10), np.arange(10) * 1j,
                     np.array([None] * 10, dtype=object), np.float64(3.0), np.arange(100)[::-1].astype(float)]),
)


def _set(doc, path: tuple, value) -> None:
    for key in path[:-1]:
        doc = doc[key]
    doc[path[-1]] = value


def _edit_json(log: Path, path: tuple, value) -> None:
    meta = json.loads((log / "log.json").read_text())
    _set(meta, path, value)
    (log / "log.json").write_text(json.dumps(meta))


def _mutate(data, log: Path) -> None:
    """One random injury: a file cut short, bytes overwritten, a log.json field or an npz array replaced."""
    kind = data.draw(st.sampled_from(["truncate", "bytes", "json", "array"]), label="kind")
    files = sorted(str(p.relative_to(log)) for p in log.rglob("*") if p.is_file())
    if kind == "json":
        _edit_json(log, data.draw(st.sampled_from(JSON_PATHS), label="field"), data.draw(JUNK, label="value"))
        return
    if kind == "array":
        name = data.draw(st.sampled_from(sorted(NPZ_KEYS)), label="npz")
        key = data.draw(st.sampled_from(NPZ_KEYS[name]), label="key")
        edit_npz(log / name, **{key: data.draw(ARRAYS, label="array")})
        return
    path = log / data.draw(st.sampled_from(files), label="file")
    raw = bytearray(path.read_bytes())
    at = int(data.draw(st.floats(0, 1, exclude_max=True), label="where") * len(raw))
    if kind == "truncate":
        path.write_bytes(bytes(raw[:at]))
    else:
        junk = data.draw(st.binary(min_size=1, max_size=16), label="bytes")
        raw[at:at + len(junk)] = junk
        path.write_bytes(bytes(raw))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_randomly_damaged_logs_give_only_log_errors(recorded, data):
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(shutil.copytree(recorded, Path(tmp) / "log"))
        _mutate(data, log_path)
        try:
            with memory_cap():
                for _ in SensorLog(log_path).messages():
                    pass
        except LogError as e:
            assert "\n" not in str(e) and str(log_path) in str(e), str(e)
