"""``alter-sim bench learn``: the learning side's speeds at the model's default input (the top half of
512x384) and, in the full run, the adaptation gain on each biome."""

from __future__ import annotations

import platform
import time
from copy import deepcopy as copy_module
from statistics import median

import numpy as np
import torch

from alter.learner import AlterLearner, LearnerConfig
from alter.model.device import default_device, resolve_precision
from alter.model.encoder import FrozenEncoder
from alter.model.ensemble import Head, Published
from alter.model.frame_cache import FrameCache, ModelInput
from alter.model.trainer import TrainConfig, evaluate, train_cycle
from scenarios.adaptation import adaptation_gain
from scenarios.adapters import to_image
from scenarios.bench.common import peak_rss_mb
from sim.drive import Drive, DriveSpec
from sim.world.route import RouteSpec, Segment
from sim.world.world import World, WorldSpec


def _frames(n: int) -> list[tuple]:
    """``n`` real camera frames (512x384) with their truth cost as a stand-in label (timing only)."""
    world = World(WorldSpec(route=RouteSpec(segments=(Segment("forest", 300.0),)), texture_px=64))
    drive = Drive(world, DriveSpec(camera_hz=2.0, lidar=None))
    out = []
    try:
        for m in drive.run(n / 2.0 + 0.5):
            if m.sensor == "camera":
                cost = m.truth.cost[: m.frame.image.shape[0] // 2].astype(np.float32)
                out.append((to_image(m.frame), np.where(m.truth.traversability[: len(cost)] < 3, cost, np.nan)))
    finally:
        drive.close()
    return out[:n]


def _ms(fn, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return median(times)


def _speeds(quick: bool) -> dict:
    frames = _frames(28)
    device = default_device()
    cache = FrameCache(FrozenEncoder().to(device), ModelInput())
    fresh = iter(range(10**6))

    def encode_new():
        im = frames[0][0]
        cache.encode(type(im)(1e6 + next(fresh), im.image, im.K, im.pose_camera_in_world))

    encoder_ms = _ms(encode_new)
    learner = AlterLearner(cache, LearnerConfig())
    cycles = []
    for im, cost in frames:
        t0 = time.perf_counter()
        if learner.add_label(im, cost, im.t + 5.0) is not None:
            learner.wait()
            cycles.append(time.perf_counter() - t0)
    head = learner.ensemble.heads[0]
    head.published = Published(head.decoder, head.bank, usable=True)  # serve it, whatever its loss
    first = frames[0][0]
    infer_ms = _ms(lambda: learner.predict(type(first)(2e6 + next(fresh), first.image, first.K,
                                                      first.pose_camera_in_world), 0.0, lambda: None))
    batch = [cache.labelled(im, cost) for im, cost in frames[:10]]
    steps = {}
    for precision in ("fp32", "bf16"):
        cfg = TrainConfig(steps_per_cycle=2 if quick else 5, precision=precision)
        train_cycle(head, batch, TrainConfig(steps_per_cycle=1, precision=precision))
        t0 = time.perf_counter()
        train_cycle(head, batch, cfg)
        steps[precision] = (time.perf_counter() - t0) * 1e3 / cfg.steps_per_cycle
    default = resolve_precision(TrainConfig().precision, device)
    held_out = [cache.labelled(im, cost) for im, cost in frames[14:]]
    val_loss = {}
    for precision in ("fp32", "bf16"):
        copy = Head(0, copy_module(head.decoder), None)
        copy.optimizer = torch.optim.Adam(copy.decoder.parameters(), lr=LearnerConfig().ensemble.lr)
        train_cycle(copy, batch, TrainConfig(steps_per_cycle=10 if quick else 30, precision=precision))
        val_loss[precision] = evaluate(copy, held_out, "fp32")
    return {"device": str(device), "precision": default, "input": "top half of 512x384 (512x192)",
            "encoder_ms_per_frame": round(encoder_ms, 1),
            "train_step_ms_batch10": round(steps[default], 1),
            "train_step_ms_batch10_fp32": round(steps["fp32"], 1),
            "train_step_ms_batch10_bf16": round(steps["bf16"], 1),
            "steps_per_cycle": TrainConfig().steps_per_cycle,
            "cycle_wall_s": round(cycles[-1], 2),
            "cycle_wall_s_first": round(cycles[0], 2),
            "cycle_note": "one whole cycle (the second: warm): selection, the default step budget, usability, "
                          "snapshot",
            "held_out_loss_fp32_training": round(val_loss["fp32"], 3),
            "held_out_loss_bf16_training": round(val_loss["bf16"], 3),
            "precision_note": "one head trained from the same weights in each precision, scored in fp32 on 14 "
                              "other frames",
            "infer_ms_per_frame": round(infer_ms, 1),
            "infer_note": "a new frame: encoder, head selection over the 10-frame window, decoder"}


def recipe_costs(precision: str, quick: bool = False) -> dict:
    """Per bundled training recipe, one learner's training arithmetic at 512x384: a step's GFLOP and seconds
    (``decoder_step``: the real shapes, on the training's threads) and what its steps cost per simulated second,
    against the paper's recipe."""
    from alter.learner import training_threads
    from scenarios.bench.limits import decoder_step
    from scenarios.schema import Training
    from scenarios.training_recipe import bundled_recipes

    model_in, threads, out = ModelInput(), training_threads(), {}
    for name in ["paper"] + [r for r in bundled_recipes() if r != "paper"]:
        t = Training.model_validate({"recipe": name})
        frames = min(t.batch_frames or 10, 10)
        step = decoder_step(model_in.width, model_in.rows, frames, precision, threads, repeats=2 if quick else 5,
                            widths=tuple(t.decoder_widths))
        per_sim_s = t.steps_per_cycle / 10.0
        out[name] = {"frames_per_step": frames, "decoder_widths": t.decoder_widths,
                     "steps_per_cycle": t.steps_per_cycle, "step_gflop": step["gflop"], "step_s": step["s"],
                     "gflop_per_sim_s": round(per_sim_s * step["gflop"], 1),
                     "train_s_per_sim_s": round(per_sim_s * step["s"], 3)}
    for r in out.values():
        r["arithmetic_vs_paper"] = round(r["gflop_per_sim_s"] / out["paper"]["gflop_per_sim_s"], 3)
        r["time_vs_paper"] = round(r["train_s_per_sim_s"] / out["paper"]["train_s_per_sim_s"], 3)
    return {"threads": threads, "precision": precision, "by_recipe": out,
            "note": "one learner, 10 s cycles; a step on random features of the real shapes (train_cycle)"}


def bench_learn(quick: bool = False) -> dict:
    """All figures of ``bench learn``; ``quick`` skips the adaptation drives."""
    torch.manual_seed(0)
    figures = {"machine": platform.machine(), "torch_threads": torch.get_num_threads()}
    figures.update(_speeds(quick))
    figures["recipes"] = recipe_costs(figures["precision"], quick)
    if not quick:
        figures["adaptation"] = [adaptation_gain("hill", "forest"), adaptation_gain("forest", "hill")]
        figures["adaptation_note"] = ("pretrained 35 s on the other biome, 60 s driven, scored from 45 s; "
                                      "256x192 images at 8 m/s (the test sizes)")
    figures["peak_rss_mb"] = round(peak_rss_mb(), 0)
    return figures
