"""The adaptation gain, measured: pretrain ALTER on one biome, drive another, and compare the adapted
learner with the same pretrained heads never trained (``alter_no_adapt``) on truth mIoU after the
adaptation period."""

from __future__ import annotations

from alter.frames import LIDAR
from alter.learner import AlterLearner, LearnerConfig
from alter.model.encoder import FrozenEncoder
from alter.model.frame_cache import FrameCache, ModelInput
from alter.pretrain import pretrain
from scenarios.closed_loop import run_drive
from scenarios.label_quality import LabelScore
from sim.drive import DriveSpec
from sim.sensors.camera import CameraSpec
from sim.vehicle.driver import DriverSpec
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec

SMALL_SPEC = DriveSpec(camera_hz=1.4, camera=CameraSpec(native_width=512, native_height=375, width=256, height=192),
                       driver=DriverSpec(target_speed_mps=8.0))
SMALL_INPUT = ModelInput(256, 192)


def _world(biome: str, seconds: float, speed: float, seed: int) -> World:
    route = RouteSpec(segments=(Segment(biome, seconds * speed + 60.0),))
    return World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=70.0), texture_px=64, seed=seed))


def adaptation_gain(target: str, source: str, seed: int = 0, spec: DriveSpec = SMALL_SPEC,
                    model_input: ModelInput = SMALL_INPUT, pretrain_s: float = 35.0, drive_s: float = 60.0,
                    eval_from_s: float = 45.0) -> dict:
    """mIoU (3 classes, whole top part) of adapted vs unadapted ALTER on ``target`` frames after
    ``eval_from_s``, both starting from heads pretrained on ``pretrain_s`` of ``source``."""
    cache = FrameCache(FrozenEncoder(), model_input)
    speed = spec.driver.target_speed_mps
    pre = run_drive(_world(source, pretrain_s, speed, seed + 101), pretrain_s, {}, spec)
    heads = pretrain([[(im, lab.cost) for im, lab in pre.labels]], cache)
    learners = {"alter": AlterLearner(cache, LearnerConfig(), heads),
                "alter_no_adapt": AlterLearner(cache, LearnerConfig(adapt=False), heads)}
    main = run_drive(_world(target, drive_s, speed, seed + 202), drive_s, learners, spec)
    late = [f for f in main.frames if f.image.t >= eval_from_s]
    out = {"target": target, "pretrained_on": source, "frames_scored": len(late),
           "alter_lidar_fraction": sum(f.predictions["alter"].source == LIDAR for f in late) / max(len(late), 1)}
    for name in learners:
        score = LabelScore(min_range_m=0.0)
        for f in late:
            score.update(f.predictions[name].cost, f.truth)
        out[f"miou_{name}"] = round(score.miou(), 3)
    out["gain"] = round(out["miou_alter"] - out["miou_alter_no_adapt"], 3)
    return out
