"""The ATV really drives the trail through MuJoCo physics, and drives are reproducible."""

from __future__ import annotations

import numpy as np

from sim.drive import Drive, DriveSpec
from sim.faults.schedule import FaultSchedule
from sim.world.route import RouteSpec, Segment
from sim.world.world import World, WorldSpec
from tests.conftest import SMALL_TERRAIN


def test_atv_covers_500_m_at_10_mps_on_the_trail():
    route = RouteSpec(segments=(Segment("forest", 300.0), Segment("hill", 300.0)))
    world = World(WorldSpec(route=route, terrain=SMALL_TERRAIN, texture_px=16, seed=5))
    drive = Drive(world, DriveSpec(camera=None, lidar=None, truth=False))
    start = drive.sim.chassis_pose()[:3, 3].copy()
    path = [m.pose_base_in_world[:3, 3] for m in drive.run(80.0) if m.sensor == "odometry"]
    drive.close()
    assert drive.route_position_m >= 500.0
    assert drive.route_position_m / drive.sim.time >= 10.0
    assert drive.max_cross_track_m < 1.5
    assert not drive.sim.is_rolled()
    travelled = np.sum(np.linalg.norm(np.diff(np.array([start] + path), axis=0), axis=1))
    assert travelled >= 500.0  # the chassis moved by physics, every step of the way
    speeds = np.linalg.norm(np.diff(np.array(path)[:, :2], axis=0), axis=1) / 0.01
    assert speeds.max() < 20.0  # no teleporting


def _drive_outputs(world: World, seconds: float):
    drive = Drive(world, DriveSpec(camera_hz=2.0, seed=11))
    out = {"camera": [], "lidar": [], "odometry": []}
    for m in drive.run(seconds):
        out[m.sensor].append(m)
    drive.close()
    return out["camera"], out["lidar"]


def test_same_seed_gives_identical_images_and_scans(small_world):
    f1, s1 = _drive_outputs(small_world, 1.0)
    f2, s2 = _drive_outputs(small_world, 1.0)
    assert len(f1) == len(f2) == 2 and len(s1) == len(s2) == 10
    for a, b in zip(f1, f2, strict=True):
        assert np.array_equal(a.frame.image, b.frame.image)
        assert np.array_equal(a.truth.cost, b.truth.cost, equal_nan=True)
    for a, b in zip(s1, s2, strict=True):
        assert np.array_equal(a.points_lidar, b.points_lidar)
    assert f1[0].frame.image.std() > 10  # a real picture, not a blank one


def test_a_drive_delivers_its_measurements_through_the_faults_once(small_world):
    """Faults act inside the drive: a dropped camera delivers black images while the clean render and the
    truth stay beside them; delayed sweeps come late, in order, with their own stamps; odometry jumps."""
    faults = FaultSchedule.from_specs([{"type": "camera_dropout", "start_s": 1.0, "end_s": 2.0},
                                       {"type": "scan_delay", "start_s": 0.45, "end_s": 1.45, "delay_s": 0.3},
                                       {"type": "odometry_jump", "start_s": 1.0, "end_s": 2.0}], seed=4)
    drive = Drive(small_world, DriveSpec(camera_hz=4.0, seed=2), faults)
    frames, sweeps, poses = [], [], []
    for m in drive.run(2.5):
        {"camera": frames, "lidar": sweeps, "odometry": poses}[m.sensor].append((drive.sim.time, m))
    drive.close()
    for _, f in frames:
        black = f.frame.image.max() == 0
        assert black == (1.0 <= f.frame.t < 2.0) and f.truth is not None and f.clean.image.max() > 0
        assert (f.rendered is not None) == black
    arrival = {round(s.t_end, 2): round(t - s.t_end, 3) for t, s in sweeps}
    assert arrival[0.4] == 0.0 and arrival[0.6] == 0.3 and arrival[1.4] == 0.3 and arrival[1.6] == 0.1
    assert [s.t_end for _, s in sweeps] == sorted(s.t_end for _, s in sweeps), "a late sweep is not overtaken"
    assert all(t == p.t for t, p in poses), "odometry is never late"
    xy = np.array([p.pose_base_in_world[:2, 3] for _, p in poses])
    steps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    inside = np.array([1.0 <= p.t < 2.0 for _, p in poses])
    assert inside.any() and np.array_equal(np.flatnonzero(steps > 2.0), np.flatnonzero(np.diff(inside)))
    assert np.sort(steps)[-3] < 0.5, "the pose jumps in as the window opens and back as it closes, only then"
