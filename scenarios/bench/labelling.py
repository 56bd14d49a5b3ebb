"""``alter-sim bench labels``: labelling speeds per stage, label quality per biome, memory over a long drive."""

from __future__ import annotations

import platform
import time
from statistics import median

from scenarios.bench.common import peak_rss_mb, say, timed
from sim.drive import Drive, DriveSpec
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec


def _label_timings(quick: bool) -> dict:
    """Per-stage timings of the labelling pipeline on a short forest drive."""
    from alter.frames import feed
    from alter.labels import NearToFarLabeler
    from alter.registration import register
    from scenarios.adapters import lidar_extrinsic, to_frame

    seconds = 8.0 if quick else 15.0
    say(f"labels: stage timings on a {seconds:g} s forest drive")
    world = World(WorldSpec(route=RouteSpec(segments=(Segment("forest", 300.0),)), texture_px=64))
    drive = Drive(world, DriveSpec(camera_hz=1.0))
    lab = NearToFarLabeler(lidar_extrinsic(drive.sim))
    insert, images, sweep = [], [], None
    for m in drive.run(seconds):
        frame, t0 = to_frame(m), time.perf_counter()
        feed(lab, frame)
        if m.sensor == "lidar":
            insert.append((time.perf_counter() - t0) * 1e3)
            sweep = frame
        elif m.sensor == "camera":
            images.append(frame)
    drive.close()
    reg_ms = timed(lambda: register(sweep, lab.poses, lab.T_base_lidar, lab.config.map), 5)[0] if sweep else 0
    old = [im for im in images if im.t + 5.0 <= lab.map.time] or images
    features_ms, _ = timed(lambda: (setattr(lab, "_costs", None), lab.costs(old[-1])), 3)
    label_ms, _ = timed(lambda: (setattr(lab, "_costs", None), lab.label(old[-1])), 3)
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
        say(f"labels: label quality on a {seconds:g} s {biome} drive")
        world = World(WorldSpec(route=RouteSpec(segments=(Segment(biome, 500.0),)), texture_px=64, seed=3))
        r = label_drive(world, seconds, keep=0)
        out[biome] = {k: {"label_miou_vs_truth": round(r[k].miou(), 3),
                          "iou_low_medium_high": [round(x, 3) for x in r[k].iou()],
                          "label_coverage_by_range": {b: round(v, 3) for b, v in r[k].coverage().items()}}
                      for k in ("near_to_far", "lidar_only")}
    return out


def _long_drive_memory(quick: bool) -> dict:
    """Process and map memory while labelling a long drive (LiDAR and odometry; features every 10 s)."""
    from alter.frames import feed
    from alter.labels import NearToFarLabeler
    from scenarios.adapters import lidar_extrinsic, to_frame

    seconds = 60.0 if quick else 600.0
    say(f"labels: map memory over a {seconds:g} s LiDAR drive")
    route = RouteSpec(segments=(Segment("forest", seconds * 7), Segment("hill", seconds * 7)))
    world = World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=60.0), texture_px=32))
    drive = Drive(world, DriveSpec(camera=None, truth=False))
    lab = NearToFarLabeler(lidar_extrinsic(drive.sim))
    samples, next_features = [], 10.0
    for m in drive.run(seconds):
        feed(lab, to_frame(m))
        if m.sensor == "lidar" and m.t_end >= next_features:
            lab.costs()
            next_features += 10.0
            samples.append((round(m.t_end), round(peak_rss_mb()), round(lab.map.memory_mb(), 1), lab.map.active))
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
