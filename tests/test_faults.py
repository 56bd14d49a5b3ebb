"""Every fault changes its sensor's output as it says, and only inside its window."""

from __future__ import annotations

import numpy as np
import pytest

from sim.faults.fault import FAULTS
from sim.faults.schedule import FaultSchedule
from sim.sensors.delivery import Delivery
from sim.sensors.measurements import CameraFrame, LidarScan, OdometrySample

START, END = 2.0, 4.0
CAMERA_FAULTS, LIDAR_FAULTS, ODOMETRY_FAULTS = ({k for k, f in FAULTS.items() if f.sensor == s}
                                                for s in ("camera", "lidar", "odometry"))
TIMES = (1.9, 2.0, 3.0, 3.95, 4.0, 5.0)
INSIDE = (False, True, True, True, False, False)


def _frame(t: float) -> CameraFrame:
    rng = np.random.default_rng(0)
    img = np.zeros((96, 128, 3), np.uint8)
    img[:48] = (150, 180, 220)
    img[48:] = rng.integers(60, 140, (48, 128, 3))
    return CameraFrame(t, img, np.eye(3), np.eye(4))


def _scan(t: float) -> LidarScan:
    rng = np.random.default_rng(1)
    n = 3200
    dirs = rng.normal(size=(n, 3))
    pts = (dirs / np.linalg.norm(dirs, axis=1, keepdims=True) * rng.uniform(5, 50, (n, 1))).astype(np.float32)
    ring = np.arange(n) % 32
    return LidarScan(t - 0.1, t, pts, ring, rng.uniform(0, 0.1, n).astype(np.float32), np.eye(4), np.eye(4),
                     np.zeros(n, np.uint8), np.arange(n) // 32)


def _odom(t: float) -> OdometrySample:
    T = np.eye(4)
    T[:3, 3] = [100.0 + 10 * t, 50.0, 3.0]
    return OdometrySample(t, T, np.array([10.0, 0, 0]))


@pytest.mark.parametrize("kind", sorted(CAMERA_FAULTS))
def test_camera_fault_changes_frames_only_in_its_window(kind):
    sev = 1.0 if kind in INTERMITTENT else 0.8  # below 1 these act on a random share of the frames
    sched = FaultSchedule.from_specs([{"type": kind, "start_s": START, "end_s": END, "severity": sev}], seed=3)
    changed = []
    for t in TIMES:
        before = _frame(t)
        after = sched.apply("camera", before)[0]
        assert after.image.shape == before.image.shape and after.image.dtype == np.uint8
        changed.append(not np.array_equal(after.image, before.image))
    if kind == "frozen_frame":  # the frozen frame equals the first frame of the window here (a still scene)
        assert changed == [False] * 6
    else:
        assert changed == list(INSIDE), kind


def test_camera_fault_effects():
    f = _frame(3.0)
    def run(kind, frame=f, sev=1.0):
        return FaultSchedule.from_specs([{"type": kind, "start_s": START, "end_s": END, "severity": sev}]
                                        ).apply("camera", frame)[0].image
    assert run("camera_dropout").max() == 0
    mud = run("mud", sev=0.6)
    brown = (np.abs(mud.astype(int) - [92, 64, 38]) < 25).all(2)
    assert 0.15 < brown.mean() < 0.6
    assert run("glare").mean() > f.image.mean() + 60
    assert np.abs(run("heavy_noise").astype(int) - f.image).mean() > 30
    blur = run("motion_blur").astype(float)
    assert np.abs(np.diff(blur[48:], axis=1)).mean() < 0.5 * np.abs(np.diff(f.image[48:].astype(float), axis=1)).mean()
    sched = FaultSchedule.from_specs([{"type": "frozen_frame", "start_s": START, "end_s": END}])
    first = sched.apply("camera", _frame(2.1))[0]
    other = _frame(2.5)
    other.image[:] = 7
    assert np.array_equal(sched.apply("camera", other)[0].image, first.image)
    mud_sched = FaultSchedule.from_specs([{"type": "mud", "start_s": START, "end_s": END}], seed=1)
    a, b = (mud_sched.apply("camera", _frame(t))[0].image for t in (2.1, 3.5))
    assert np.array_equal((a == b).all(2), (a == b).all(2)) and ((a != f.image).any(2) == (b != f.image).any(2)).all()


@pytest.mark.parametrize("kind", sorted(set(LIDAR_FAULTS) - {"scan_delay"}))
def test_lidar_fault_changes_sweeps_only_in_its_window(kind):
    sev = 1.0 if kind in INTERMITTENT else 0.5
    sched = FaultSchedule.from_specs([{"type": kind, "start_s": START, "end_s": END, "severity": sev}], seed=2)
    for t, inside in zip(TIMES, INSIDE, strict=True):
        s = _scan(t)
        out, late = sched.apply("lidar", s)
        assert late == 0.0
        same = len(out.ring) == len(s.ring) and np.array_equal(out.points_lidar, s.points_lidar)
        assert same != inside, (kind, t)
    out = FaultSchedule.from_specs([{"type": kind, "start_s": START, "end_s": END, "severity": sev}]).apply(
        "lidar", _scan(3.0))[0]
    if kind == "lidar_dropout":
        assert len(out.ring) == 0
    elif kind == "dead_rings":
        assert len(np.unique(out.ring)) == 16
    elif kind == "dust":
        assert 0.45 < len(out.ring) / 3200 < 0.65
    else:
        r0 = np.linalg.norm(_scan(3.0).points_lidar, axis=1)
        assert 0.15 < np.std(np.linalg.norm(out.points_lidar, axis=1) - r0) < 0.35


INTERMITTENT = ("camera_dropout", "frozen_frame", "lidar_dropout")
"""All-or-nothing faults: below severity 1 each measurement in the window is hit with that probability."""


@pytest.mark.parametrize("kind", INTERMITTENT)
def test_an_all_or_nothing_fault_hits_a_severity_share_of_the_window(kind):
    sensor = "lidar" if kind == "lidar_dropout" else "camera"

    def hits(sev: float) -> float:
        sched = FaultSchedule.from_specs([{"type": kind, "start_s": 0.0, "end_s": 100.0, "severity": sev}], seed=4)
        first, n = None, 0
        for k in range(400):
            m = _scan(0.05 + k * 0.1) if sensor == "lidar" else _frame(0.05 + k * 0.1)
            if sensor == "camera":
                m.image[:] = k % 250 + 1  # every live frame differs from the first and from black
            out = sched.apply(sensor, m)[0]
            first = out if first is None else first
            hit = len(out.ring) == 0 if sensor == "lidar" else (
                out.image.max() == 0 if kind == "camera_dropout" else np.array_equal(out.image, first.image))
            n += hit
        return (n - (kind == "frozen_frame")) / (400 - (kind == "frozen_frame"))

    assert hits(1.0) == 1.0
    assert 0.25 < hits(0.33) < 0.42 and 0.6 < hits(0.66) < 0.73


def test_delayed_scans_arrive_late_in_order_with_their_own_times():
    sched = FaultSchedule.from_specs([{"type": "scan_delay", "start_s": START, "end_s": END, "delay_s": 0.5}])
    delivery, got = Delivery(), {}
    for k in range(10, 60):
        t = k / 10
        scan, late = sched.apply("lidar", _scan(t))
        delivery.send("lidar", scan, t + late)
        for s in delivery.due(t):
            got[round(s.t_end, 1)] = t
    assert got[1.5] == 1.5 and got[2.5] == 3.0 and got[3.9] == 4.4 and got[5.0] == 5.0
    assert got[4.0] == 4.4, "the first sweep after the window waits for the late ones before it"
    assert list(got) == sorted(got), "delivered in the order they were taken"


@pytest.mark.parametrize("kind", sorted(ODOMETRY_FAULTS))
def test_odometry_fault_offsets_poses_only_in_its_window(kind):
    sched = FaultSchedule.from_specs([{"type": kind, "start_s": START, "end_s": END}])
    errors = []
    for t in TIMES:
        p = _odom(t)
        q = sched.apply("odometry", p)[0]
        errors.append(np.linalg.norm(q.pose_base_in_world[:3, 3] - p.pose_base_in_world[:3, 3]))
    inside = np.array(INSIDE)
    assert np.all(np.array(errors)[~inside] == 0)
    if kind == "odometry_drift":
        assert errors[1] == 0 and 0 < errors[2] < errors[3], "a drift grows from zero"
    else:
        assert errors[1] > 2.0 and errors[1] == pytest.approx(errors[3]), "a jump is sudden and held"


def test_faults_of_one_sensor_may_not_overlap_but_different_sensors_compose():
    with pytest.raises(ValueError, match="overlap"):
        FaultSchedule.from_specs([{"type": "mud", "start_s": 1, "end_s": 5}, {"type": "glare", "start_s": 4,
                                                                                 "end_s": 6}])
    FaultSchedule.from_specs([{"type": "mud", "start_s": 1, "end_s": 5}, {"type": "glare", "start_s": 4, "end_s": 6}],
                             allow_overlap=True)
    both = FaultSchedule.from_specs([{"type": "mud", "start_s": 1, "end_s": 5},
                                     {"type": "odometry_drift", "start_s": 1, "end_s": 5}])
    assert len(both.windows()) == 2
    with pytest.raises(ValueError, match="unknown fault type"):
        FaultSchedule.from_specs([{"type": "lens_flare_9000", "start_s": 1, "end_s": 2}])


def test_every_fault_type_is_registered_once_under_its_name_with_its_sensor():
    """The registry is what scenarios, the environment and the schema read: a name per class, the sensor from
    the base class, and a second registration of a name is refused."""
    from sim.faults.fault import fault_type
    from sim.faults.schedule import sensor_of

    assert len(FAULTS) == 14 and all(cls.name == name for name, cls in FAULTS.items())
    assert [sensor_of(k) for k in ("mud", "scan_delay", "odometry_jump")] == ["camera", "lidar", "odometry"]
    with pytest.raises(ValueError, match="registered twice"):
        fault_type("mud")(type("Other", (), {}))
