"""The hardware's limits, measured on the machine the benchmark runs on, so each stage's cost can be set
against what the cores could do at best: matrix-multiply GFLOP/s (the ceiling of a convolution's arithmetic)
at the training's precision and thread count, a training step's FLOPs (counted by torch), and Open3D's ray
cast rate on a scene too simple to cost anything but the casting itself (the ceiling of the LiDAR's, the
truth's and the labels' ray casts)."""

from __future__ import annotations

import time

import numpy as np
import torch

from alter.learner import torch_threads
from alter.model.decoder import DEFAULT_WIDTHS, UNetDecoder
from alter.model.encoded import EncodedFrame
from alter.model.encoder import SKIP_CHANNELS
from alter.model.ensemble import Ensemble
from alter.model.trainer import TrainConfig, train_cycle

STRIDES = (2, 4, 8, 16, 32)
"""The encoder's skip strides, the shapes a decoder step trains on."""


def matmul_gflops(precision: str, threads: int, n: int = 1024, seconds: float = 0.5) -> float:
    """Sustained GFLOP/s of an n x n matrix product on ``threads`` torch threads ('fp32' or 'bf16')."""
    dtype = torch.bfloat16 if precision == "bf16" else torch.float32
    a, b = torch.randn(n, n).to(dtype), torch.randn(n, n).to(dtype)
    with torch_threads(threads):
        a @ b
        reps, t0 = 0, time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            a @ b
            reps += 1
        return 2 * n**3 * reps / (time.perf_counter() - t0) / 1e9


def decoder_step(width: int, rows: int, frames: int, precision: str, threads: int,
                 repeats: int = 3, widths: tuple[int, ...] = DEFAULT_WIDTHS) -> dict[str, float]:
    """One step of the product's training cycle (``train_cycle``) for a fresh head on ``frames`` encoded
    frames of a ``width`` x ``rows`` model input (random features, the real shapes): its FLOPs as torch
    counts them, its seconds, and the GFLOP/s that makes."""
    from torch.utils.flop_counter import FlopCounterMode

    torch.manual_seed(0)
    dtype = torch.bfloat16 if precision == "bf16" else torch.float32
    encoded = [EncodedFrame(float(i), [torch.randn(c, rows // s, width // s).to(dtype)
                                       for c, s in zip(SKIP_CHANNELS, STRIDES, strict=True)],
                            torch.zeros(SKIP_CHANNELS[-1]), torch.rand(rows, width) * 10) for i in range(frames)]
    head = Ensemble().add(UNetDecoder(widths))
    one = TrainConfig(steps_per_cycle=1, precision=precision)
    with torch_threads(threads):
        train_cycle(head, encoded, one)
        with FlopCounterMode(display=False) as counter:
            train_cycle(head, encoded, one)
        t0 = time.perf_counter()
        train_cycle(head, encoded, TrainConfig(steps_per_cycle=repeats, precision=precision))
        s = (time.perf_counter() - t0) / repeats
    gflop = counter.get_total_flops() / 1e9
    return {"gflop": round(gflop, 2), "s": round(s, 3), "gflop_per_s": round(gflop / s, 1)}


def ray_cast_rate(threads: int, rays: int = 200_000) -> float:
    """Rays per second Open3D casts on ``threads`` threads into one large square (two triangles), half of
    them hitting: the cost of casting alone, whatever the scene."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene(nthreads=threads)
    v = np.array([[-1e3, -1e3, 0], [1e3, -1e3, 0], [1e3, 1e3, 0], [-1e3, 1e3, 0]], np.float32)
    scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(np.array([[0, 1, 2], [0, 2, 3]], np.uint32)))
    rng = np.random.default_rng(0)
    d = rng.normal(size=(rays, 3)).astype(np.float32)
    o = np.tile(np.array([0, 0, 2], np.float32), (rays, 1))
    tensor = o3d.core.Tensor(np.concatenate([o, d], 1))
    scene.cast_rays(tensor, nthreads=threads)
    t0 = time.perf_counter()
    scene.cast_rays(tensor, nthreads=threads)
    return rays / (time.perf_counter() - t0)


def stage_limits(sc, measured: dict[str, float]) -> dict:
    """Per costly stage of a run of ``sc``: the core-seconds per simulated second it took (``measured``, by
    stage: training, lidar, truth, labelling) and what the hardware limit would make of the same work
    (training at the matmul probe's GFLOP/s, ray casts at the bare cast rate), so the report says how far
    each stage is from the limit of the cores."""
    from alter.learner import training_threads
    from alter.model.device import resolve_precision
    from alter.model.frame_cache import ModelInput
    from scenarios.methods import METHODS
    from scenarios.runner import learner_config
    from sim.sensors import vlp32c

    model_in = ModelInput(sc.camera.width, sc.camera.height)
    precision = resolve_precision(sc.training.precision, torch.device("cpu"))
    threads, buffers = training_threads(), learner_config(sc).buffers
    batch = min(sc.training.batch_frames or buffers.train_frames, buffers.train_frames)  # a step's frames
    step = decoder_step(model_in.width, model_in.rows, batch, precision, threads,
                        widths=tuple(sc.training.decoder_widths))
    peak = matmul_gflops(precision, threads)
    starts = max(1, len(sc.pretrained)) if sc.ablation_starts == "each" else 1  # at most a head per drive
    learners = sum(METHODS[m].trains_heads * (starts if METHODS[m].each_start else 1) for m in sc.methods)
    steps_per_s = learners * sc.training.steps_per_cycle / buffers.period_s
    out = {"training": {
        "precision": precision, "threads": threads, "learners_training": learners, "frames_per_step": batch,
        "step_gflop": step["gflop"], "gflop_per_sim_s": round(steps_per_s * step["gflop"], 1),
        "step_s_alone": step["s"], "step_gflop_per_s": step["gflop_per_s"],
        "matmul_gflop_per_s": round(peak, 1),
        "core_s_per_sim_s_measured": round(measured.get("training", 0.0), 3),
        "core_s_per_sim_s_at_step_speed": round(steps_per_s * step["s"] * threads, 3),
        "core_s_per_sim_s_at_matmul_peak": round(steps_per_s * step["gflop"] / peak * threads, 3)}}
    per_thread = ray_cast_rate(1)
    camera_rays = sc.camera.width * sc.camera.height * sc.camera.hz
    sweep_rays = vlp32c.N_LASERS * vlp32c.cycles_per_sweep(sc.lidar.rpm) * sc.lidar.rpm / 60.0
    rays = {"lidar": sweep_rays, "truth": camera_rays, "labelling": camera_rays * model_in.top_fraction}
    out["ray_cast_rays_per_s_per_thread_bare"] = round(per_thread)
    for stage, n in rays.items():
        out[stage] = {"rays_per_sim_s": round(n), "core_s_per_sim_s_measured": round(measured.get(stage, 0.0), 3),
                      "core_s_per_sim_s_casting_bare": round(n / per_thread, 3)}
    return out
