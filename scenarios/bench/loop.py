"""``alter-sim bench loop``: the whole closed loop (physics, camera, LiDAR, truth, labels, training,
inference, scoring) on a scenario with ALTER alone or the methods asked for, timed per stage, with process
memory sampled along the drive. The pretrained heads are built (or loaded) before the clock starts; setting
up the drive (compiling the MuJoCo model, the renderer) is timed on its own and left out of the real-time
factor."""

from __future__ import annotations

import contextlib
import os
import platform
import resource
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

import scenarios.runner as runner
import sim.drive
from alter.adaptive_svm import AdaptiveSvm
from alter.label_worker import LabelWorker
from alter.labels import NearToFarLabeler
from alter.learner import AlterLearner, training_threads
from alter.model.encoder import FrozenEncoder
from alter.model.frame_cache import FrameCache, ModelInput
from scenarios.bench.common import peak_rss_mb
from scenarios.bench.limits import stage_limits
from scenarios.closed_loop import FrameRecord
from scenarios.pretrained import pretrained_heads
from scenarios.schema import Scenario, load_scenario, validate_scenario
from scenarios.stage_clock import StageClock
from scenarios.world_setup import label_config_for
from sim.drive import Drive
from sim.output_dir import json_output
from sim.sensors.camera import Camera
from sim.sensors.lidar import Lidar
from sim.simulator import Simulator

DEFAULT_SCENARIO = "forest_seq1"
STAGES = ("physics", "render", "lidar", "truth", "labelling", "training", "encoder", "inference", "baselines",
          "scoring", "other")
DRIVE_STAGES = ("physics", "render", "lidar", "truth")
"""The stages the drive runs: on its own thread when it reads ahead of the loop (``closed_loop.READ_AHEAD_S``),
so their time is the drive thread's, beside the loop's own."""
STAGE_NOTES = {
    "physics": "MuJoCo steps and the autopilot",
    "render": "MuJoCo offscreen camera render (2x supersampled, resized)",
    "lidar": "VLP-32C sweep ray cast with Open3D, motion, noise",
    "truth": "per-pixel truth ray cast (class, range, cost)",
    "labelling": "sweep registration, voxel map, features, costs, near-to-far ray cast of labels (with a label "
                 "process: sending it the sweeps and images, and waiting for its labels)",
    "training": "buffers, head selection, decoder training, usability check",
    "encoder": "frozen EfficientNet-Lite0 encoding of each frame (cached, shared by inference and training)",
    "inference": "head selection and decoding of each frame; the LiDAR-only view on fallback",
    "baselines": "the Adaptive SVM's features, training and prediction",
    "scoring": "metrics against truth",
    "other": "the drive loop, sensor adapters, faults, progress; waiting for the drive thread's measurements",
}


def _targets() -> list[tuple[object, str, str]]:
    """Which method each stage runs in; nested calls are charged to the innermost stage."""
    return [(Simulator, "step", "physics"), (Drive, "_control", "physics"), (Camera, "render", "render"),
            (Lidar, "scan", "lidar"), (sim.drive, "frame_truth", "truth"),
            (NearToFarLabeler, "add_sweep", "labelling"), (NearToFarLabeler, "ready", "labelling"),
            (LabelWorker, "submit", "labelling"), (LabelWorker, "add_image", "labelling"),
            (LabelWorker, "result", "labelling"),
            (AlterLearner, "add_label", "training"), (AlterLearner, "predict", "inference"),
            (NearToFarLabeler, "lidar_only", "inference"), (FrameCache, "encode", "encoder"),
            (AdaptiveSvm, "add_label", "baselines"), (AdaptiveSvm, "predict", "baselines"),
            (AlterLearner, "_train", "training"),
            (runner.RunScoring, "on_frame", "scoring"), (runner.RunScoring, "on_labels", "scoring"),
            (runner, "run_drive", "other"), (Drive, "__init__", "setup")]


def loop_scenario(name: str, seconds: float | None, speed_mps: float | None = None,
                  methods: tuple[str, ...] | None = ("alter",), recipe: str | None = None) -> Scenario:
    """The scenario with ``methods`` (None: the file's own); ``seconds`` longer than the file's stretches its
    evaluation windows and faults in proportion, and its route as far as the drive needs at ``speed_mps``
    (default the file's). A slower long drive keeps the world within MuJoCo's limit of 999 materials (one per
    25 m terrain tile), which a route of over about 2 km exceeds. ``recipe``: a training recipe over the file's."""
    sc = load_scenario(name, overrides=None if recipe is None else {"training": {"recipe": recipe}})
    raw = sc.model_dump(mode="json")
    if methods is not None:
        raw["methods"] = list(methods)
    if speed_mps is not None:
        raw["speed_mps"] = speed_mps
    if seconds is not None:
        k = max(seconds / sc.seconds, 1.0)
        raw["duration_s"] = seconds
        route_m = sum(seg["length_m"] for seg in raw["route"])
        stretch = max(seconds * raw["speed_mps"] / route_m, 1.0)
        for seg in raw["route"]:
            seg["length_m"] *= stretch
        for w in raw["evaluation"] + raw["faults"]:
            w["start_s"] *= k
            w["end_s"] *= k
    return validate_scenario(raw, f"{name} with --seconds {seconds} --speed {speed_mps}")


def current_rss_mb(pid: str = "self") -> float:
    """Resident memory of a process now (MiB; this one by default); the peak where /proc is missing."""
    try:
        pages = int(Path(f"/proc/{pid}/statm").read_text().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except (OSError, ValueError, IndexError):
        return peak_rss_mb() if pid == "self" else 0.0


def children_rss_mb() -> float:
    """Resident memory (MiB) of this process's running children now: the label process (Linux; 0 elsewhere)."""
    pids = set()
    for children in Path("/proc/self/task").glob("*/children"):
        with contextlib.suppress(OSError):
            pids.update(children.read_text().split())
    return sum(current_rss_mb(p) for p in pids)


class MemoryTrace:
    """Memory (MiB) of this process and its children (a label process) against simulated time, sampled every
    ``every_s`` seconds of the drive; with ``partial``, the trace so far is rewritten there at every sample, so
    a long soak that is stopped early still leaves its memory curve."""

    def __init__(self, every_s: float = 5.0, partial: Path | None = None) -> None:
        self.every_s, self.t, self.mb, self.partial = every_s, [], [], partial
        self.children_mb: list[float] = []
        """The children's share of each sample (the label process), to tell whose memory grows."""

    @property
    def children_peak_mb(self) -> float:
        return max(self.children_mb, default=0.0)

    def __call__(self, f: FrameRecord) -> None:
        if not self.t or f.image.t >= self.t[-1] + self.every_s:
            children = children_rss_mb()
            self.t.append(round(f.image.t, 1))
            self.children_mb.append(round(children, 1))
            self.mb.append(round(current_rss_mb() + children, 1))
            if self.partial is not None:
                self.partial.write_text(json_output(self.figures()))

    def figures(self) -> dict:
        """Both processes together, and the growth of each (MiB per minute over the trace's second half)."""
        main = [m - c for m, c in zip(self.mb, self.children_mb, strict=True)]
        return {"rss_growth_mb_per_min": self.growth_mb_per_min(),
                "rss_growth_mb_per_min_loop_process": self.growth_mb_per_min(main),
                "rss_growth_mb_per_min_label_process": self.growth_mb_per_min(self.children_mb),
                "rss_mb_over_time": [{"t_s": t, "rss_mb": m, "label_process_rss_mb": c}
                                     for t, m, c in zip(self.t, self.mb, self.children_mb, strict=True)]}

    def growth_mb_per_min(self, mb: list[float] | None = None) -> float | None:
        """Slope of a line fitted to the second half of the trace (after the caches and buffers fill); of
        ``mb`` (one value per sample) instead of the total where given."""
        mb = self.mb if mb is None else mb
        half = len(self.t) // 2
        if len(self.t) - half < 3:
            return None
        slope = np.polyfit(np.array(self.t[half:]), np.array(mb[half:]), 1)[0]
        return round(float(slope) * 60.0, 2)


def children_cpu_s() -> float:
    """CPU seconds of this process's ended children (a label process counts once it is joined)."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def cpu_figures(cpu_s: float, main_cpu_s: float, wall_s: float, sim_s: float, label_cpu_s: float = 0.0) -> dict:
    """CPU seconds per simulated second (all threads of the process and of a label process; the loop's own
    thread; the label process) and the mean number of cores busy: a loop that needs more core-seconds per
    simulated second than the machine has cores cannot run in real time there, however its stages overlap."""
    cpu_s += label_cpu_s
    return {"cpu_core_s_per_sim_s": round(cpu_s / max(sim_s, 1e-9), 3),
            "main_thread_cpu_s_per_sim_s": round(main_cpu_s / max(sim_s, 1e-9), 3),
            "label_process_cpu_s_per_sim_s": round(label_cpu_s / max(sim_s, 1e-9), 3),
            "cores_busy": round(cpu_s / max(wall_s, 1e-9), 2),
            "realtime_factor_bound_by_cpu": round(sim_s * (os.cpu_count() or 1) / max(cpu_s, 1e-9), 3)}


def bench_loop(scenario: str = DEFAULT_SCENARIO, seconds: float | None = None, quick: bool = False,
               speed_mps: float | None = None, partial: Path | None = None, label_process: bool = True,
               methods: tuple[str, ...] | None = ("alter",), recipe: str | None = None) -> dict:
    """All figures of ``bench loop``; ``quick`` runs the smoke scenario (for tests); ``partial`` receives
    the memory trace as it grows (removed when the run completes); ``label_process`` labels beside the loop
    (the faster way on 2 cores) rather than in it."""
    sc = loop_scenario("smoke" if quick else scenario, seconds, speed_mps, methods, recipe)
    cache = FrameCache(FrozenEncoder(), ModelInput(sc.camera.width, sc.camera.height), precision=sc.training.precision)
    if sc.pretrained:
        pretrained_heads(sc.pretrained, cache, runner.pretrain_config(sc), print, True, label_config_for(sc))
    trace, clock = MemoryTrace(every_s=1.0 if quick else 5.0, partial=partial), StageClock()
    with tempfile.TemporaryDirectory() as tmp, clock.installed(_targets()):
        t0, cpu0, main0, child0 = time.perf_counter(), time.process_time(), time.thread_time(), children_cpu_s()
        metrics = runner.run_scenario(sc, Path(tmp) / "run", progress=not quick, observe=trace,
                                      label_process=label_process)
        total_s = time.perf_counter() - t0
        cpu_s, main_cpu_s = time.process_time() - cpu0, time.thread_time() - main0
        label_cpu_s = children_cpu_s() - child0
    setup_s = clock.seconds.pop("setup", 0.0)
    loop_s = sum(clock.seconds.values())
    shares = clock.shares(loop_s)
    sim_s = max(metrics["sim_s"], 1e-9)
    stage_ms = {k: round(1e3 * clock.seconds.get(k, 0.0) / sim_s, 1) for k in STAGES}
    drive_ms = {k: round(1e3 * clock.background.get(k, 0.0) / sim_s, 1) for k in DRIVE_STAGES}
    training_s = clock.background.get("training", 0.0) * training_threads() / sim_s
    label_s = label_cpu_s / sim_s if label_process else stage_ms["labelling"] / 1e3
    measured = {"training": training_s, "lidar": (stage_ms["lidar"] + drive_ms["lidar"]) / 1e3,
                "truth": (stage_ms["truth"] + drive_ms["truth"]) / 1e3, "labelling": label_s}
    return {
        "machine": f"{platform.machine()} {platform.processor() or ''} {os.cpu_count()} cpus".replace("  ", " "),
        "torch_threads": torch.get_num_threads(),
        "scenario": sc.name, "methods": list(sc.methods), "image": f"{sc.camera.width}x{sc.camera.height}",
        "camera_hz": sc.camera.hz,
        "speed_mps": sc.speed_mps, "route_m": round(sum(s.length_m for s in sc.route)),
        "recipe": sc.training.recipe, "steps_per_cycle": sc.training.steps_per_cycle,
        "batch_frames": sc.training.batch_frames, "decoder_widths": sc.training.decoder_widths,
        "sim_s": metrics["sim_s"],
        "realtime_factor": round(metrics["sim_s"] / loop_s, 3),
        "realtime_factor_with_setup": round(metrics["sim_s"] / (loop_s + setup_s), 3),
        "loop_wall_s": round(loop_s, 1), "setup_s": round(setup_s, 1), "run_wall_s": round(total_s, 1),
        "label_process": label_process,
        **cpu_figures(cpu_s, main_cpu_s, total_s, metrics["sim_s"], label_cpu_s),
        "stage_share": {k: shares.get(k, 0.0) for k in STAGES},
        "stage_ms_per_sim_s": stage_ms,
        "stage_calls": {k: clock.calls.get(k, 0) for k in STAGES},
        "training_thread_ms_per_sim_s": round(1e3 * clock.background.get("training", 0.0) / sim_s, 1),
        "drive_thread_ms_per_sim_s": drive_ms,
        "limits": stage_limits(sc, measured),
        "limiting_stage": next(iter(shares)),
        "stage_notes": STAGE_NOTES,
        "miou_h": {m: v["miou_h"] for m, v in metrics["methods"].items()},
        "peak_rss_mb": round(peak_rss_mb()),
        "label_process_rss_mb_max": round(trace.children_peak_mb) if label_process else None,
        **trace.figures(),
    }
