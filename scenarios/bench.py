"""``alter-sim bench``: measured speeds and memory, printed as JSON (never asserted in tests).

``bench sim`` times the world build, physics, one LiDAR sweep with Open3D against the same sweep with
MuJoCo's ``mj_multiRay`` on the same world in the same run, camera rendering and truth.
"""

from __future__ import annotations

import json
import platform
import resource
import sys
import time
from pathlib import Path
from statistics import median

import mujoco
import numpy as np

from sim.drive import Drive, DriveSpec, FrameWithTruth
from sim.mjscene import HIDDEN_GROUP, VISIBLE_GROUP
from sim.output_dir import json_output
from sim.sensors.camera import Camera, CameraSpec
from sim.sensors.lidar import LidarScan
from sim.sensors.odometry import OdometrySample
from sim.truth import frame_truth
from sim.vehicle.atv import COLLISION_GROUP
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec


def peak_rss_mb() -> float:
    """Peak resident memory of this process (MiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _say(text: str) -> None:
    """A progress line on stderr (stdout carries only the JSON)."""
    print(f"bench: {text}", file=sys.stderr, flush=True)


def _timed(fn, repeats: int) -> tuple[float, object]:
    """Median wall time (ms) of ``repeats`` calls and the last result."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return median(times), out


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
    scan_ms, scan = _timed(lambda: drive.lidar.scan(np.array(times), np.array(poses), times[0], rng), reps)
    origins = np.broadcast_to(poses[0][:3, 3], drive.lidar.dirs_local.shape)
    cast_ms, _ = _timed(lambda: world.cast(origins, drive.lidar.dirs_local), reps)
    mj_ms = _mujoco_sweep_ms(drive)
    camera: Camera = drive.camera
    render_ms, frame = _timed(camera.render, reps)
    direct = Camera(drive.sim, CameraSpec(native_width=512, native_height=384))
    direct_ms, _ = _timed(direct.render, reps)
    direct.close()
    truth_ms, _ = _timed(lambda: frame_truth(world, frame.K, frame.pose_camera_in_world, 512, 384,
                                             drive.sim.body_box()), reps)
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
        "truth_ms_per_frame": round(truth_ms, 1),
        "physics_realtime_factor": round(rtf, 1),
        "peak_rss_mb": round(peak_rss_mb(), 0),
    }


def _label_timings(quick: bool) -> dict:
    """Per-stage timings of the labelling pipeline on a short forest drive."""
    from alter.labels import NearToFarLabeler
    from alter.registration import register
    from scenarios.adapters import lidar_extrinsic, to_image, to_pose, to_sweep

    seconds = 8.0 if quick else 15.0
    _say(f"labels: stage timings on a {seconds:g} s forest drive")
    world = World(WorldSpec(route=RouteSpec(segments=(Segment("forest", 300.0),)), texture_px=64))
    drive = Drive(world, DriveSpec(camera_hz=1.0))
    lab = NearToFarLabeler(lidar_extrinsic(drive.sim))
    insert, images, sweep = [], [], None
    for m in drive.run(seconds):
        if isinstance(m, OdometrySample):
            lab.add_pose(to_pose(m))
        elif isinstance(m, LidarScan):
            sweep = to_sweep(m)
            t0 = time.perf_counter()
            lab.add_sweep(sweep)
            insert.append((time.perf_counter() - t0) * 1e3)
        elif isinstance(m, FrameWithTruth):
            images.append(to_image(m.frame))
    drive.close()
    reg_ms = _timed(lambda: register(sweep, lab.poses, lab.T_base_lidar, lab.config.map), 5)[0] if sweep else 0
    old = [im for im in images if im.t + 5.0 <= lab.map.time] or images
    features_ms, _ = _timed(lambda: (setattr(lab, "_costs", None), lab.costs(old[-1])), 3)
    label_ms, _ = _timed(lambda: (setattr(lab, "_costs", None), lab.label(old[-1])), 3)
    return {"map_insert_ms_per_scan": round(median(insert), 1),
            "map_insert_note": "register (de-skew) plus insert of one sweep", "register_ms_per_scan": round(reg_ms, 1),
            "features_ms": round(features_ms, 1), "raycast_ms": round(label_ms - features_ms, 1),
            "label_s_per_frame": round(label_ms / 1e3, 3),
            "label_note": "label_s_per_frame: one image labelled from scratch = features of the map at t + d "
                          "over its view plus the ray cast (raycast_ms = the difference)"}


def _label_quality(quick: bool) -> dict:
    """Label mIoU beyond 10 m and ground coverage by range, near-to-far vs LiDAR-only, per biome."""
    from scenarios.label_figure import label_drive

    out, seconds = {}, 12.0 if quick else 30.0
    for biome in ("forest", "hill"):
        _say(f"labels: label quality on a {seconds:g} s {biome} drive")
        world = World(WorldSpec(route=RouteSpec(segments=(Segment(biome, 500.0),)), texture_px=64, seed=3))
        r = label_drive(world, seconds, keep=0)
        out[biome] = {k: {"label_miou_vs_truth": round(r[k].miou(), 3),
                          "iou_low_medium_high": [round(x, 3) for x in r[k].iou()],
                          "label_coverage_by_range": {b: round(v, 3) for b, v in r[k].coverage().items()}}
                      for k in ("near_to_far", "lidar_only")}
    return out


def _long_drive_memory(quick: bool) -> dict:
    """Process and map memory while labelling a long drive (LiDAR and odometry; features every 10 s)."""
    from alter.labels import NearToFarLabeler
    from scenarios.adapters import lidar_extrinsic, to_pose, to_sweep

    seconds = 60.0 if quick else 600.0
    _say(f"labels: map memory over a {seconds:g} s LiDAR drive")
    route = RouteSpec(segments=(Segment("forest", seconds * 7), Segment("hill", seconds * 7)))
    world = World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=60.0), texture_px=32))
    drive = Drive(world, DriveSpec(camera=None, truth=False))
    lab = NearToFarLabeler(lidar_extrinsic(drive.sim))
    samples, next_features = [], 10.0
    for m in drive.run(seconds):
        if isinstance(m, OdometrySample):
            lab.add_pose(to_pose(m))
        elif isinstance(m, LidarScan):
            lab.add_sweep(to_sweep(m))
            if m.t_end >= next_features:
                lab.costs()
                next_features += 10.0
                samples.append((round(m.t_end), round(peak_rss_mb()), round(lab.map.memory_mb(), 1),
                                lab.map.active))
    drive.close()
    return {"drive_s": round(drive.sim.time, 1), "peak_rss_mb": round(peak_rss_mb()),
            "map_mb_at_end": samples[-1][2] if samples else None,
            "memory_over_time": [{"t_s": t, "peak_rss_mb": r, "map_mb": mm, "map_voxels": v}
                                 for t, r, mm, v in samples[:: max(len(samples) // 10, 1)]]}


def bench_labels(quick: bool = False) -> dict:
    """All figures of ``bench labels``."""
    figures = {"machine": platform.machine()}
    figures.update(_label_timings(quick))
    figures["quality"] = _label_quality(quick)
    figures["long_drive"] = _long_drive_memory(quick)
    figures["peak_rss_mb"] = figures["long_drive"]["peak_rss_mb"]
    return figures


def run_bench(what: str, json_path: Path | None, quick: bool = False, scenario: str = "forest_seq1",
              seconds: float | None = None, speed_mps: float | None = None, label_process: bool = True) -> int:
    """Run a benchmark, print its JSON and optionally write it to ``json_path``."""
    if what == "loop":
        from scenarios.bench_loop import bench_loop

        partial = None if json_path is None else json_path.with_name(json_path.stem + ".partial.json")
        if partial is not None:
            partial.parent.mkdir(parents=True, exist_ok=True)
        figures = bench_loop(scenario, seconds, quick=quick, speed_mps=speed_mps, partial=partial,
                             label_process=label_process)
        if partial is not None:
            partial.unlink(missing_ok=True)
    elif what == "learn":
        from scenarios.bench_learn import bench_learn

        figures = bench_learn(quick=quick)
    elif what == "gym":
        from scenarios.bench_gym import bench_gym

        figures = bench_gym(quick=quick)
    else:
        figures = {"sim": bench_sim, "labels": bench_labels}[what](quick=quick)
    text = json.dumps(figures, indent=2)
    print(text)
    if json_path is not None:
        json_path.parent.mkdir(parents=True, exist_ok=True)
        json_path.write_text(json_output(figures))
    return 0
