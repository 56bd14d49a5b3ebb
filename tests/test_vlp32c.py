"""The VLP-32C model against the manual: beam table, firing timing, geometry on flat ground, motion."""

from __future__ import annotations

import numpy as np

from sim.sensors import vlp32c
from sim.sensors.lidar import Lidar, LidarSpec
from sim.world.classes import Surface

# VLP-32C User Manual, table "Laser ID / Vertical Angle / Azimuth Offset" (degrees).
MANUAL_TABLE = [
    (0, -25.0, 1.4), (1, -1.0, -4.2), (2, -1.667, 1.4), (3, -15.639, -1.4), (4, -11.31, 1.4),
    (5, 0.0, -1.4), (6, -0.667, 4.2), (7, -8.843, -1.4), (8, -7.254, 1.4), (9, 0.333, -4.2),
    (10, -0.333, 1.4), (11, -6.148, -1.4), (12, -5.333, 4.2), (13, 1.333, -1.4), (14, 0.667, 4.2),
    (15, -4.0, -1.4), (16, -4.667, 1.4), (17, 1.667, -4.2), (18, 1.0, 1.4), (19, -3.667, -4.2),
    (20, -3.333, 4.2), (21, 3.333, -1.4), (22, 2.333, 1.4), (23, -2.667, -1.4), (24, -3.0, 1.4),
    (25, 7.0, -1.4), (26, 4.667, 1.4), (27, -2.333, -4.2), (28, -2.0, 4.2), (29, 15.0, -1.4),
    (30, 10.333, 1.4), (31, -1.333, -1.4),
]


def test_beam_table_matches_manual():
    ids, elev, az = (np.array(c) for c in zip(*MANUAL_TABLE, strict=True))
    assert np.array_equal(ids, np.arange(32))
    assert np.max(np.abs(vlp32c.ELEVATION_DEG - elev)) < 1e-3
    assert np.max(np.abs(vlp32c.AZIMUTH_OFFSET_DEG - az)) < 1e-3
    assert sorted(set(np.round(vlp32c.AZIMUTH_OFFSET_DEG, 3))) == [-4.2, -1.4, 1.4, 4.2]
    spacing = np.diff(np.sort(vlp32c.ELEVATION_DEG))
    near_horizon = np.sort(vlp32c.ELEVATION_DEG)
    mask = (near_horizon[1:] <= 1.667 + 1e-6) & (near_horizon[:-1] >= -4.0 - 1e-6)  # -4 .. +1.667 deg
    assert mask.sum() == 17 and np.allclose(spacing[mask], 1 / 3, atol=2e-3)


def test_firing_timing():
    assert vlp32c.cycles_per_sweep(600.0) == 1808
    lidar_offsets = vlp32c.firing_offset_s(np.arange(32))
    assert np.allclose(lidar_offsets[::2], lidar_offsets[1::2])  # pairs fire together
    assert np.allclose(np.diff(lidar_offsets[::2]), 2.304e-6)
    assert 16 * 2.304e-6 < vlp32c.CYCLE_S
    step_deg = 360.0 * 10 * vlp32c.CYCLE_S
    assert abs(step_deg - 0.199) < 0.001


def _static_pose(world, height: float) -> np.ndarray:
    x, y = world.trail.xy[world.trail.index_at(30.0)]
    T = np.eye(4)
    T[:3, 3] = [x, y, float(world.terrain.height_at(x, y)) + height]
    return T


def test_flat_ground_ring_distances(flat_world):
    h = 2.0
    T = _static_pose(flat_world, h)
    scan = Lidar(flat_world, LidarSpec(range_noise_m=0.0)).scan(np.array([0.0]), T[None], 0.0,
                                                                np.random.default_rng(0))
    horiz = np.hypot(scan.points_lidar[:, 0], scan.points_lidar[:, 1])
    checked = 0
    for laser in range(32):
        elev = vlp32c.ELEVATION_DEG[laser]
        expected = h / np.tan(np.radians(-elev)) if elev < 0 else None
        sel = scan.ring == laser
        if expected is None or expected > 120 or sel.sum() < 50:
            continue
        assert abs(np.median(horiz[sel]) / expected - 1) < 0.02, (laser, np.median(horiz[sel]), expected)
        checked += 1
    assert checked >= 15
    assert scan.points_lidar.shape[0] > 20_000


def test_sweep_motion_at_15_mps(flat_world):
    v = 15.0
    T0 = _static_pose(flat_world, 2.0)
    times = np.linspace(0.0, 0.1, 21)
    poses = np.repeat(T0[None], len(times), 0)
    poses[:, 0, 3] += v * times
    scan = Lidar(flat_world).scan(times, poses, 0.0, np.random.default_rng(1))
    span = scan.time_offset_s.max() - scan.time_offset_s.min()
    assert abs(span - 0.1) < 0.001
    travel = np.linalg.norm(scan.pose_end[:3, 3] - scan.pose_start[:3, 3])
    assert abs(travel - 1.5) < 0.02
    # each point was cast from where the sensor was at its firing time: placed with that pose it lies on
    # the ground, while placing all of them with the start pose smears the ground by the travel
    origin_x = T0[0, 3] + v * scan.time_offset_s
    world_pts = scan.points_lidar.astype(float) + np.column_stack([origin_x, np.full(len(origin_x), T0[1, 3]),
                                                                     np.full(len(origin_x), T0[2, 3])])
    ground = flat_world.terrain.height_at(world_pts[:, 0], world_pts[:, 1])
    hit_ground = scan.truth_surface != Surface.SKY
    assert np.median(np.abs(world_pts[hit_ground, 2] - ground[hit_ground])) < 0.05
