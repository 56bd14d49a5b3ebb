"""``alter-sim bench sim``: LiDAR (Open3D vs MuJoCo), render, truth, physics and world-build speeds."""

from __future__ import annotations

import platform
import time
from pathlib import Path

import mujoco
import numpy as np

from scenarios.bench.common import peak_rss_mb, timed
from sim.drive import Drive, DriveSpec
from sim.mjscene import HIDDEN_GROUP, VISIBLE_GROUP
from sim.sensors.camera import Camera, CameraSpec
from sim.sensors.camera_profile import bundled_profiles, load_profile
from sim.truth import frame_truth
from sim.vehicle.atv import COLLISION_GROUP
from sim.world.route import RouteSpec, Segment
from sim.world.world import World, WorldSpec


def _mujoco_sweep_ms(drive: Drive) -> float:
    """The same VLP-32C sweep cast with mj_multiRay from the sensor's position (vehicle geoms excluded)."""
    sim, lidar = drive.sim, drive.lidar
    T = sim.lidar_pose()
    dirs = (lidar.dirs_local @ T[:3, :3].T).astype(np.float64)
    n = len(dirs)
    geomid = np.zeros(n, np.int32)
    dist = np.zeros(n, np.float64)
    groups = np.zeros(6, np.uint8)
    groups[[VISIBLE_GROUP, HIDDEN_GROUP, COLLISION_GROUP]] = 1  # world meshes and heightfields, no vehicle
    t0 = time.perf_counter()
    mujoco.mj_multiRay(sim.model, sim.data, T[:3, 3].copy(), dirs.ravel().copy(), groups, 1, -1, geomid, dist,
                       None, n, lidar.spec.max_range_m)
    return (time.perf_counter() - t0) * 1e3


def _physics_rtf(drive: Drive, sim_s: float) -> float:
    """Simulated seconds per wall second of physics and autopilot alone (no sensors)."""
    steps = int(sim_s / drive.sim.dt)
    t0 = time.perf_counter()
    for _ in range(steps):
        drive._control(None)
        drive.sim.step()
    return steps * drive.sim.dt / (time.perf_counter() - t0)


def _render_by_camera(drive: Drive, reps: int) -> dict[str, float]:
    """Median render ms of the drive's view through each bundled camera profile and variants of ``atv``."""
    import tempfile

    import yaml

    atv = load_profile("atv").model_dump(mode="json")
    variants = {f"atv shadow map {n}": {**atv, "shadows": {**atv["shadows"], "map_px": n}} for n in (1024, 4096)}
    variants["atv shadows only"] = {**atv, "exposure": None, "white_balance": None, "vignetting": 0.0,
                                    "lens_blur_px": 0.0, "shutter_s": 0.0, "read_noise": 0.0, "shot_noise": 0.0,
                                    "jpeg_quality": 0}
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        names = {p: p for p in bundled_profiles()}
        for label, doc in variants.items():
            path = Path(tmp) / f"{len(names)}.yaml"
            path.write_text(yaml.safe_dump(doc))
            names[label] = str(path)
        for label, profile in names.items():
            camera = Camera(drive.sim.camera_view(), CameraSpec(profile=profile))
            camera.render()
            out[label] = round(timed(camera.render, reps)[0], 1)
            camera.close()
    return out


def bench_sim(quick: bool = False) -> dict:
    """All figures of ``bench sim``; ``quick`` uses a 300 m route and fewer repeats."""
    route = RouteSpec(segments=(Segment("forest", 150.0), Segment("hill", 150.0))) if quick else RouteSpec()
    t0 = time.perf_counter()
    world = World(WorldSpec(route=route))
    _ = world.raycaster
    drive = Drive(world, DriveSpec(camera=CameraSpec()))
    build_s = time.perf_counter() - t0
    for _ in drive.run(2.0):
        pass
    reps = 3 if quick else 15
    times, poses = [], []
    for _ in range(drive.steps_per_sweep + 1):
        drive.sim.step()
        times.append(drive.sim.time)
        poses.append(drive.sim.lidar_pose())
    rng = np.random.default_rng(0)
    scan_ms, scan = timed(lambda: drive.lidar.scan(np.array(times), np.array(poses), times[0], rng), reps)
    origins = np.broadcast_to(poses[0][:3, 3], drive.lidar.dirs_local.shape)
    cast_ms, _ = timed(lambda: world.cast(origins, drive.lidar.dirs_local), reps)
    mj_ms = _mujoco_sweep_ms(drive)
    camera: Camera = drive.camera
    render_ms, frame = timed(camera.render, reps)
    direct = Camera(drive.sim.camera_view(), CameraSpec(native_width=512, native_height=384))
    direct_ms, _ = timed(direct.render, reps)
    direct.close()
    truth_ms, _ = timed(lambda: frame_truth(world, frame.K, frame.pose_camera_in_world, 512, 384,
                                             drive.sim.body_box()), reps)
    by_camera = _render_by_camera(drive, reps)
    rtf = _physics_rtf(drive, 5.0 if quick else 30.0)
    drive.close()
    return {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "world_route_m": route.length_m,
        "world_triangles": int(len(world.triangles.faces)),
        "world_build_s": round(build_s, 2),
        "lidar_ms_per_scan": round(scan_ms, 2),
        "lidar_rays_per_scan": drive.lidar.n_rays,
        "lidar_points_per_scan": int(len(scan.points_lidar)),
        "lidar_cast_ms": round(cast_ms, 2),
        "lidar_mrays_per_s": round(drive.lidar.n_rays / cast_ms / 1e3, 2),
        "mujoco_lidar_ms_per_scan": round(mj_ms, 1),
        "mujoco_over_open3d_ratio": round(mj_ms / scan_ms, 1),
        "render_ms_512x384": round(render_ms, 1),
        "render_note": "native 1024x750 render resized to 512x384; direct is a 512x384 render",
        "render_ms_direct_512x384": round(direct_ms, 1),
        "render_ms_by_camera": by_camera,
        "render_by_camera_note": "512x384 through each bundled camera profile and the atv profile with other shadow "
                                 "map sizes ('atv shadow map N'), and with its shadows alone ('atv shadows only')",
        "truth_ms_per_frame": round(truth_ms, 1),
        "physics_realtime_factor": round(rtf, 1),
        "peak_rss_mb": round(peak_rss_mb(), 0),
    }
